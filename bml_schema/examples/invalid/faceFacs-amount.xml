<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: faceFacs amount outside 0..1 (the parser clamps it to 1 and warns). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad1">
  <ext:faceFacs id="au12" au="12" amount="1.5"/>
</bml>
