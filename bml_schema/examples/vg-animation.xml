<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:animation: play a stored keyframe clip. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_animation" characterId="vagus">
  <vg:animation id="an1" name="nod_smile" speed="1.5" amount="0.8" start="0"/>
  <!-- Played three times in a row; its end follows from the clip's length. -->
  <vg:animation id="an2" name="surprised_look" repeat="3" start="an1:end"/>
</bml>
