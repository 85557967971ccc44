<?xml version="1.0" encoding="UTF-8"?>
<!-- faceShift: a face lexeme that persists after its end. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="faceShift" characterId="vagus">
  <faceShift id="fs1" lexeme="LOWER_BROWS" amount="0.4" start="0" end="1"/>
</bml>
