<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:emotion: an EMFACS prototype with consistent autonomic tones. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_emotion" characterId="vagus">
  <vg:emotion id="em1" name="fear" amount="0.75" ans="consistent" start="0" attackPeak="0.4" relax="3" end="4"/>
  <vg:emotion id="em2" name="happiness" amount="1" ans="inconsistent" start="em1:end"/>
  <!-- Aliases and user bundles are named the same way (joy is an alias of happiness). -->
  <vg:emotion id="em3" name="joy" amount="0.5" ans="none" start="em2:end"/>
</bml>
