<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: two behaviours with one id (the parser drops the second). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad9">
  <gaze id="x" target="camera"/>
  <head id="x" lexeme="NOD"/>
</bml>
