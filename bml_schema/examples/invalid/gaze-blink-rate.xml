<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: a blink rate above 120 per minute (the parser clamps it, with a warning). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad11">
  <gaze id="g1" target="camera" vg:blinkRate="500"/>
</bml>
