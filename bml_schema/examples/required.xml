<?xml version="1.0" encoding="UTF-8"?>
<!-- required: if any of these cannot be realized, the whole block fails. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="required" characterId="vagus">
  <gaze id="g1" target="camera" start="0" end="2"/>
  <required>
    <head id="h1" lexeme="SHAKE" start="g1:start" end="g1:end"/>
    <constraint id="c1">
      <synchronize>
        <sync ref="h1:stroke"/>
        <sync ref="g1:ready"/>
      </synchronize>
    </constraint>
  </required>
</bml>
