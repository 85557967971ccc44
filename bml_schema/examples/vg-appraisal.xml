<?xml version="1.0" encoding="UTF-8"?>
<!-- vg:appraisal: stimulus evaluation checks expanded in check order. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="vg_appraisal" characterId="vagus">
  <vg:appraisal id="ap1" novelty="0.9" pleasantness="-0.6" goalConduciveness="-0.8" copingPotential="-0.4" normCompatibility="0" start="0"/>
  <!-- The two coping dimensions apart, scaled, without autonomic tones. -->
  <vg:appraisal id="ap2" novelty="0.5" control="-0.6" power="0.3" amount="0.7" ans="none" start="ap1:end"/>
</bml>
