"""View provider of the ShadedView: its icon, double-click opens the settings task panel."""

import os

ICONS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "resources", "icons")


class ViewProviderShadedView:
    """Do not move or rename: saved documents name this class."""

    def __init__(self, vobj):
        vobj.Proxy = self

    def attach(self, vobj):
        self.Object = vobj.Object

    def getIcon(self):
        return os.path.join(ICONS, "ShadedView.svg")

    def getDisplayModes(self, vobj):
        return ["Default"]

    def getDefaultDisplayMode(self):
        return "Default"

    def setDisplayMode(self, mode):
        return mode

    def claimChildren(self):
        return []

    def onDelete(self, vobj, subelements):
        """Deleting the view in the tree also removes its page views (and the page if left empty)."""
        from ..app import features
        features.remove_shaded_view(vobj.Object)
        return False   # already removed

    def doubleClicked(self, vobj):
        from . import task_panel
        task_panel.open_panel(vobj.Object)
        return True

    def setEdit(self, vobj, mode=0):
        from . import task_panel
        task_panel.open_panel(vobj.Object)
        return True

    def unsetEdit(self, vobj, mode=0):
        return False

    def __getstate__(self):
        return None

    def __setstate__(self, state):
        return None

    dumps, loads = __getstate__, __setstate__
