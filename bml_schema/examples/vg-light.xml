<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:light: scene luminance for the pupillary light reflex. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_light" characterId="vagus">
  <vg:light id="l1" luminance="2000" start="0" end="5"/>
</bml>
