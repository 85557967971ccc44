<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: an emotion name that is not a name (bundle names are NCNames; the parser drops it). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad10">
  <vg:emotion id="e1" name=""/>
</bml>
