<?xml version="1.0" encoding="UTF-8"?>
<!-- speech: text with sync markers that other behaviours refer to. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="speech" characterId="vagus">
  <speech id="s1" start="0.5">
    <text>Hello <sync id="w1"/>there, my <sync id="w2"/>friend.</text>
    <description priority="1" type="application/ssml+xml">Hello there, my friend.</description>
  </speech>
  <faceLexeme id="f1" lexeme="RAISE_BROWS" start="s1:w1" end="s1:w2+0.2"/>
</bml>
