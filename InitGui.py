# FreeCAD runs this in the GUI for every folder in Mod/: registers the Appel workbench.
# (FreeCAD exec's this file without __file__; the folder is on sys.path, so the package imports.)
import FreeCADGui


class AppelWorkbench(FreeCADGui.Workbench):
    """Shaded engineering line art after Appel (1968) on TechDraw pages and pen plotters."""

    MenuText = "Appel"
    ToolTip = "Appel 1968 shading: plus-sign halftones, cast shadows, hidden lines, TechDraw pages, HPGL"

    # No Icon here: FreeCAD 0.20 takes it from package.xml, and a class Icon trips its loader
    # (GeneratePackageIcon logs through an undefined Log and the main window fails to open).

    def Initialize(self):
        from AppelWorkbench.gui import commands
        commands.register()
        self.appendToolbar("Appel", commands.TOOLBAR)
        self.appendMenu("&Appel", commands.MENU)

    def Activated(self):
        from AppelWorkbench.gui import commands
        commands.check_core_once()

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(AppelWorkbench())


def _register_preferences():
    # Tools > Preferences > Appel is there from the start, before the workbench is first activated.
    from AppelWorkbench.gui import preferences
    preferences.register()


_register_preferences()
