<?xml version="1.0" encoding="UTF-8"?>
<!-- gesture: a beat gesture whose stroke lands on a word of the speech. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="gesture" characterId="vagus">
  <speech id="s1"><text>This is <sync id="tm1"/>important.</text></speech>
  <gesture id="ge1" lexeme="BEAT" mode="RIGHT_HAND" stroke="s1:tm1"/>
</bml>
