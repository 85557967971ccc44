<?xml version="1.0" encoding="UTF-8"?>
<!-- pointing: point at a target with the left hand. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="pointing" characterId="vagus">
  <pointing id="pt1" target="door" mode="LEFT_HAND" start="0" stroke="0.6" end="1.5"/>
</bml>
