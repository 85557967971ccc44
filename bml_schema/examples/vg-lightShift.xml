<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:lightShift: the scene grows bright over two seconds and stays bright; a transient
     vg:light (a camera flash) blends over it and the light returns to the shift's value. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_lightShift" characterId="vagus">
  <vg:lightShift id="l1" luminance="2000" start="0" end="2"/>
  <vg:light id="flash" luminance="20000" start="3" end="3.5"/>
</bml>
