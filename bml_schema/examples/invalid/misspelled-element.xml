<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: an element that is not BML 1.0 in the core namespace (PARSING_FAILURE, skipped). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad7">
  <faceLexem id="f1" lexeme="RAISE_BROWS"/>
</bml>
