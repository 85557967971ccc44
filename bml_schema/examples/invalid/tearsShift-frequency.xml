<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: a tearsShift without its frequency (the parser skips it and warns). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad_tearsShift">
  <vg:tearsShift id="t1" side="LEFT" start="0" end="1"/>
</bml>
