<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: value is neither a number 0..1 nor "release" (the parser skips the
     behaviour and warns). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad_effectorShift">
  <vg:effectorShift id="e1" name="pupil" value="relaxed" start="0" end="1"/>
</bml>
