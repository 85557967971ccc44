<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: side is not LEFT, RIGHT or BOTH (the parser ignores it and warns). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad5">
  <ext:faceFacs id="au1" au="1" side="MIDDLE"/>
</bml>
