<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: a sympathetic tone above 100 (the parser clamps it and warns). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad4">
  <vg:ans id="a1" sympathetic="150"/>
</bml>
