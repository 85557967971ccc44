<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: an offset without a number (the parser drops the gesture). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad3">
  <speech id="s1"><text>one <sync id="w1"/> two</text></speech>
  <gesture id="ge1" lexeme="BEAT" stroke="s1:w1+"/>
</bml>
