<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: gaze without target (the parser drops it). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad8">
  <gaze id="g1"/>
</bml>
