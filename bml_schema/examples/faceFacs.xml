<?xml version="1.0" encoding="UTF-8"?>
<!-- faceFacs (core extensions): FACS Action Units by number, side and amount. -->
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0" id="faceFacs" characterId="vagus">
  <ext:faceFacs id="au6" au="6" amount="1" start="0" end="2"/>
  <ext:faceFacs id="au12" au="12" side="LEFT" amount="0.7" start="au6:start" attackPeak="au6:attackPeak" end="au6:end"/>
</bml>
