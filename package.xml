<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>Appel</name>
  <description>Shaded engineering line art after Arthur Appel (1968): plus-sign halftones in staggered rows, cast shadows outlined, hidden lines removed; TechDraw pages and pen-plotter output.</description>
  <version>0.1.0</version>
  <date>2026-12-12</date>
  <maintainer email="appel-workbench@example.org">Appel workbench developers</maintainer>
  <license>LGPL-2.1-or-later</license>
  <url type="repository" branch="main">https://example.org/appel-workbench</url>
  <icon>resources/icons/AppelWorkbench.svg</icon>
  <content>
    <workbench>
      <classname>AppelWorkbench</classname>
      <subdirectory>./</subdirectory>
      <freecadmin>0.20.0</freecadmin>
      <pythonmin>3.11.0</pythonmin>
      <tag>TechDraw</tag>
      <tag>shading</tag>
      <tag>plotter</tag>
      <tag>HPGL</tag>
    </workbench>
  </content>
</package>
