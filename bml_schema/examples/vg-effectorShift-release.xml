<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:effectorShift value="release": the skin is held flushed, then handed back to the tones
     (the synergy model) over two seconds, without a jump. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_effectorShift_release" characterId="vagus">
  <vg:effectorShift id="hold" name="skinTone" value="0.8" start="0" end="1"/>
  <vg:effectorShift id="release" name="skinTone" value="release" start="5" end="7"/>
</bml>
