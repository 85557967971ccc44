<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:tearsShift: tears well up on the left eye and persist; a second shift with frequency 0
     stops them. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_tearsShift" characterId="vagus">
  <vg:tearsShift id="t1" frequency="0.4" side="LEFT" start="0" end="2"/>
  <vg:tearsShift id="t2" frequency="0" start="12" end="14"/>
</bml>
