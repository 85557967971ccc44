<?xml version="1.0" encoding="UTF-8"?>
<!-- faceLexeme: one of the standard face lexemes, timed by sync points. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="faceLexeme" characterId="vagus">
  <faceLexeme id="f1" lexeme="RAISE_MOUTH_CORNERS" amount="0.6" start="0.5" attackPeak="0.8" relax="2" end="2.5"/>
  <faceLexeme id="f2" lexeme="WIDEN_EYES" start="f1:attackPeak" end="f1:relax"/>
  <!-- An expression bundle played as a lexeme: its Action Units only. -->
  <faceLexeme id="f3" lexeme="vg:surprise" amount="0.5" start="3"/>
</bml>
