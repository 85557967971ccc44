<?xml version="1.0" encoding="UTF-8"?>
<!-- gazeShift: change the resting gaze direction. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="gazeShift" characterId="vagus">
  <gazeShift id="gs1" target="camera" influence="EYES" start="0.5" end="1"/>
</bml>
