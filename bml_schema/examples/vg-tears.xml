<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:tears: lacrimal activation on both eyes. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_tears" characterId="vagus">
  <vg:tears id="t1" frequency="0.3" side="BOTH" start="0" end="10"/>
</bml>
