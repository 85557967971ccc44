<?xml version="1.0" encoding="UTF-8"?>
<!-- locomotion: walk to a target. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="locomotion" characterId="vagus">
  <locomotion id="l1" target="door" manner="WALK" start="0" end="4"/>
</bml>
