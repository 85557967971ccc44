<?xml version="1.0" encoding="UTF-8"?>
<!-- gaze: look at a target for a while, then return. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="gaze" characterId="vagus">
  <gaze id="g1" target="camera" influence="HEAD" offsetAngle="10" offsetDirection="UPLEFT" start="0" ready="0.3" relax="2" end="2.4"/>
  <!-- ready left open: placed at the predicted arrival of eyes and head. Oculomotor settings
       (vg: attributes) hold while the gaze runs: a conversational blink rate, 80 % of the
       time on the target, quicker saccades. -->
  <gaze id="g2" target="camera" start="3" vg:blinkRate="26" vg:fixation="0.8" vg:eyeSpeed="1.5"/>
</bml>
