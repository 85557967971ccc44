<?xml version="1.0" encoding="UTF-8"?>
<!-- postureShift: a new resting posture. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="postureShift" characterId="vagus">
  <postureShift id="ps1" start="0" end="1.5">
    <stance type="SITTING"/>
  </postureShift>
</bml>
