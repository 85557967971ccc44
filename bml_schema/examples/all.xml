<?xml version="1.0" encoding="UTF-8"?>
<!-- A block with core, core extension and Vagus behaviours and cross references. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
     xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0"
     xmlns:vg="urn:vagus:bml:1.0"
     id="bml1" characterId="vagus" composition="REPLACE">
  <vg:target id="listener" position="0 0 0.8"/>
  <gaze id="g1" target="listener" start="0"/>
  <speech id="s1" start="g1:ready"><text>I am <sync id="w1"/>so sorry.</text></speech>
  <vg:emotion id="e1" name="sadness" amount="0.8" ans="consistent" start="s1:w1"/>
  <ext:faceFacs id="au1" au="1" amount="0.6" start="s1:w1" end="s1:end+1"/>
  <vg:tears id="t1" frequency="0.2" start="e1:attackPeak" end="e1:end"/>
  <required>
    <head id="h1" lexeme="SHAKE" repetition="2" stroke="s1:w1"/>
  </required>
</bml>
