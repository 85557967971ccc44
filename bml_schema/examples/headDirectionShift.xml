<?xml version="1.0" encoding="UTF-8"?>
<!-- headDirectionShift: turn the head towards a target, or by angles, and keep it there. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="headDirectionShift" characterId="vagus">
  <headDirectionShift id="hd1" target="camera" start="0" end="0.8"/>
  <headDirectionShift id="hd2" yaw="30" pitch="-5" start="hd1:end+1" end="hd1:end+1.5"/>
</bml>
