<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:ansShift: new resting autonomic tones. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_ansShift" characterId="vagus">
  <vg:ansShift id="a1" sympathetic="30" parasympathetic="60" start="0" end="3"/>
</bml>
