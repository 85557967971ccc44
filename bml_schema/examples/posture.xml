<?xml version="1.0" encoding="UTF-8"?>
<!-- posture: a stance and a pose for a while. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="posture" characterId="vagus">
  <posture id="p1" start="0" ready="1" relax="4" end="5">
    <stance type="STANDING"/>
    <pose part="ARMS" lexeme="ARMS_CROSSED"/>
  </posture>
</bml>
