"""The Appel preference page (Tools > Preferences > Appel): defaults for new views and the plotter."""

import os

import FreeCADGui

UI = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                  "resources", "ui", "preferences.ui")


def register():
    FreeCADGui.addPreferencePage(UI, "Appel")
