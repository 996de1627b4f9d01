"""Long work with a progress dialog and Cancel: the engine runs on a worker thread, the GUI stays live."""

import threading
import time

from PySide import QtCore, QtGui


class Cancelled(Exception):
    """The user pressed Cancel; the result (if it ever comes) is thrown away."""


def run_with_progress(title, label, fn, *args, show_after_s=0.4):
    """fn(*args) on a worker thread; a busy dialog with elapsed seconds and Cancel while it runs.

    The compiled core cannot be interrupted mid-call: Cancel returns at once and the worker's
    late result is discarded. Exceptions of fn are re-raised here.
    """
    box = {}

    def work():
        try:
            box["result"] = fn(*args)
        except BaseException as e:  # handed to the GUI thread below
            box["error"] = e

    th = threading.Thread(target=work, name="appel-render", daemon=True)
    t0 = time.monotonic()
    th.start()
    dlg = None
    try:
        while th.is_alive():
            th.join(0.03)
            waited = time.monotonic() - t0
            if dlg is None and waited > show_after_s:
                dlg = QtGui.QProgressDialog(label, "Cancel", 0, 0)
                dlg.setWindowTitle(title)
                dlg.setWindowModality(QtCore.Qt.ApplicationModal)
                dlg.setMinimumDuration(0)
                dlg.show()
            if dlg is not None:
                dlg.setLabelText(f"{label}  ({waited:.0f} s)")
                QtGui.QApplication.processEvents()
                if dlg.wasCanceled():
                    raise Cancelled(f"{title} cancelled")
    finally:
        if dlg is not None:
            dlg.close()
    if "error" in box:
        raise box["error"]
    return box["result"]


def run_lines_with_progress(title, fn):
    """fn(progress, cancelled) where progress(line) shows a line of text (used for the core build)."""
    dlg = QtGui.QProgressDialog(title, "Cancel", 0, 0)
    dlg.setWindowTitle(title)
    dlg.setMinimumDuration(0)
    dlg.show()

    def progress(line):
        dlg.setLabelText(f"{title}\n{line[:90]}")
        QtGui.QApplication.processEvents()

    try:
        return fn(progress, dlg.wasCanceled)
    finally:
        dlg.close()
