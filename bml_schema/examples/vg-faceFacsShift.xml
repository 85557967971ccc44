<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:faceFacsShift: Action Units held at new values (faceShift by AU number); a later shift
     moves one again from where it is, amount 0 releases it. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_faceFacsShift" characterId="vagus">
  <vg:faceFacsShift id="smile" au="12" amount="0.6" start="0" end="0.5"/>
  <vg:faceFacsShift id="brow" au="2" side="LEFT" amount="0.4" start="smile:start" end="smile:end"/>
  <vg:faceFacsShift id="less" au="12" amount="0.2" start="smile:end+1" end="smile:end+1.5"/>
  <vg:faceFacsShift id="release" au="2" side="LEFT" amount="0" start="less:end"/>
</bml>
