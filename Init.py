# FreeCAD runs this at start-up (GUI and freecadcmd) for every folder in Mod/.
# Keep it light: register file types and self-tests; import nothing heavy.
import FreeCAD

# File > Export offers HPGL for a selected shaded view (or its page): AppelWorkbench/app/hpgl_export.py.
FreeCAD.addExportType("HPGL pen plotter (*.hpgl *.plt)", "AppelWorkbench.app.hpgl_export")
# Self-tests for FreeCAD's test framework (Test workbench, or: freecadcmd -t TestAppelWorkbench).
FreeCAD.__unit_test__ += ["TestAppelWorkbench"]
