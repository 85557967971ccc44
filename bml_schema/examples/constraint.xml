<?xml version="1.0" encoding="UTF-8"?>
<!-- constraint: synchronize, before and after groups of sync references. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="constraint" characterId="vagus">
  <gaze id="g1" target="camera"/>
  <head id="h1" lexeme="NOD"/>
  <speech id="s1"><text>Look <sync id="m1"/>here.</text></speech>
  <constraint id="c1">
    <synchronize ref="s1:m1">
      <sync ref="h1:stroke"/>
      <sync ref="g1:ready + 0.1"/>
    </synchronize>
    <before ref="s1:end">
      <sync ref="g1:end"/>
    </before>
    <after ref="s1:start">
      <sync ref="h1:start - 0.2"/>
    </after>
  </constraint>
</bml>
