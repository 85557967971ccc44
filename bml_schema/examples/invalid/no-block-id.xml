<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: a block without id (the parser answers PARSING_FAILURE, no block). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" >
  <gaze id="g1" target="camera"/>
</bml>
