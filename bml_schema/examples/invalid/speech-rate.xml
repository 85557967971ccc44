<?xml version="1.0" encoding="UTF-8"?>
<!-- INVALID on purpose: a speaking rate above 450 words per minute (the parser clamps it and warns). -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="bad12">
  <speech id="s1" vg:rate="1000"><text>Too fast to follow.</text></speech>
</bml>
