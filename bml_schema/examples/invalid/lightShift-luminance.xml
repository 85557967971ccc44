<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: a negative luminance (the parser clamps it to 0 and warns). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad_lightShift">
  <vg:lightShift id="l1" luminance="-5" start="0" end="1"/>
</bml>
