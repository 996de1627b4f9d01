"""User-facing messages: one line in a message box and the report view, never a traceback."""

import FreeCAD
import FreeCADGui
from PySide import QtGui

TITLE = "Appel"
_open = []   # keep non-modal boxes alive (and visible to tests)


def _box(icon, text):
    FreeCAD.Console.PrintWarning(f"{TITLE}: {text}\n")
    box = QtGui.QMessageBox(icon, TITLE, text, QtGui.QMessageBox.Ok, FreeCADGui.getMainWindow())
    box.setModal(False)   # never blocks a script or a batch run of the GUI
    box.finished.connect(lambda *_: _open.remove(box) if box in _open else None)
    _open.append(box)
    box.show()
    return box


def user_error(text):
    return _box(QtGui.QMessageBox.Warning, str(text))


def info(text):
    FreeCAD.Console.PrintMessage(f"{TITLE}: {text}\n")
    return _box(QtGui.QMessageBox.Information, str(text))


def open_messages():
    return [b.text() for b in _open]
