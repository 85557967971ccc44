<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:ans: the sympathetic and parasympathetic tones for a while. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_ans" characterId="vagus">
  <vg:ans id="a1" sympathetic="90" parasympathetic="10" start="0" attackPeak="1" relax="4" end="6"/>
</bml>
