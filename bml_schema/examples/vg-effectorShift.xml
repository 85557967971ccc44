<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:effectorShift: an effector value that persists. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_effectorShift" characterId="vagus">
  <vg:effectorShift id="e1" name="skinTone" value="0.7" start="0" end="2"/>
  <vg:effectorShift id="e2" name="scleraRedness" value="0.5" start="0" end="2"/>
  <vg:effectorShift id="e3" name="tearLine" value="0.6" start="0" end="2"/>
</bml>
