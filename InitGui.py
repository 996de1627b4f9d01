# FreeCAD runs this in the GUI for every folder in Mod/: registers the Appel workbench.
# (FreeCAD exec's this file without __file__; the folder is on sys.path, so the package imports.)
import FreeCADGui


class AppelWorkbench(FreeCADGui.Workbench):
    """Shaded engineering line art after Appel (1968) on TechDraw pages and pen plotters."""

    MenuText = "Appel"
    ToolTip = "Appel 1968 shading: plus-sign halftones, cast shadows, hidden lines, TechDraw pages, HPGL"

    def __init__(self):
        import os
        import AppelWorkbench
        self.__class__.Icon = os.path.join(os.path.dirname(os.path.dirname(AppelWorkbench.__file__)),
                                           "resources", "icons", "AppelWorkbench.svg")

    def Initialize(self):
        from AppelWorkbench.gui import commands
        commands.register()
        self.appendToolbar("Appel", commands.TOOLBAR)
        self.appendMenu("&Appel", commands.MENU)
        from AppelWorkbench.gui import preferences
        preferences.register()

    def Activated(self):
        from AppelWorkbench.gui import commands
        commands.check_core_once()

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(AppelWorkbench())
