<?xml version="1.0" encoding="UTF-8"?>
<!-- wait: an empty behaviour that holds the block open. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="wait" characterId="vagus">
  <wait id="w1" start="0" end="3"/>
</bml>
