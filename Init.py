# FreeCAD runs this at start-up (GUI and freecadcmd) for every folder in Mod/.
# Keep it light: register file types and self-tests; import nothing heavy.
