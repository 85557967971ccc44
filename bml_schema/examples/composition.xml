<?xml version="1.0" encoding="UTF-8"?>
<!-- composition: an APPEND block whose timing refers to an earlier block. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="composition" characterId="vagus" composition="APPEND">
  <faceLexeme id="f1" lexeme="OPEN_LIPS" start="bml_previous:s1:end" end="f1:start+1"/>
</bml>
