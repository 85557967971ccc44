<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:effector: one effector set directly, independently of the tones. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_effector" characterId="vagus">
  <vg:effector id="e1" name="sweat" value="0.8" start="0" attackPeak="2" relax="5" end="8"/>
  <vg:effector id="e2" name="pupil" value="0.9" start="e1:start" end="e1:end"/>
</bml>
