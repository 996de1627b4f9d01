# FreeCAD runs this in the GUI for every folder in Mod/: registers the Appel workbench.
