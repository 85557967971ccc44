<?xml version="1.0" encoding="UTF-8"?>
<!-- face: a BML 1.0 face expression by lexeme, with its four sync points. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="face" characterId="vagus">
  <face id="f1" lexeme="RAISE_BROWS" amount="0.8" start="0" attackPeak="0.3" relax="1.5" end="2"/>
</bml>
