<?xml version="1.0" encoding="UTF-8"?>
<!-- head: a head nod repeated twice; its second stroke is referenced. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="head" characterId="vagus">
  <head id="h1" lexeme="NOD" repetition="2" amount="0.5" start="0" stroke="0.4" end="1.2"/>
  <faceLexeme id="f1" lexeme="RAISE_BROWS" start="h1:stroke:2" end="h1:end+0.5"/>
</bml>
