<?xml version="1.0" encoding="UTF-8"?>
<!-- speech: text with sync markers that other behaviours refer to. The synthesiser times it:
     w1 and w2 fall where the audio reaches those words, and the brows move with them.
     xml:lang picks the language; vg:voice and vg:rate (words per minute) are Vagus settings. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0"
     id="speech" characterId="vagus" xml:lang="en">
  <speech id="s1" start="0.5" vg:voice="en-us" vg:rate="160">
    <text>Hello <sync id="w1"/>there, my <sync id="w2"/>friend.</text>
    <description priority="1" type="application/ssml+xml">Hello there, my friend.</description>
  </speech>
  <speech id="s2" start="s1:end+0.3" xml:lang="fr">
    <text>Bonjour, mon ami.</text>
  </speech>
  <faceLexeme id="f1" lexeme="RAISE_BROWS" start="s1:w1" end="s1:w2+0.2"/>
</bml>
