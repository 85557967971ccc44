<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: vg:faceFacsShift has start and end only, relax is faceFacs's (the parser ignores it and warns). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad_shift" characterId="vagus">
  <vg:faceFacsShift id="s" au="12" amount="0.5" start="0" relax="0.4" end="0.5"/>
</bml>
