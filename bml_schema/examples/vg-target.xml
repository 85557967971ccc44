<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:target: register a named gaze target, then look at it. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_target" characterId="vagus">
  <vg:target id="cup" position="0.2 -0.3 0.5"/>
  <vg:target id="t2" name="door" position="-1.5 0 3" start="0"/>
  <gaze id="g1" target="cup" start="0.1" end="2"/>
</bml>
