<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: a position of two numbers (the parser drops the target). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad6">
  <vg:target id="t1" position="1 2"/>
</bml>
