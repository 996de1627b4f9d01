"""The ShadedView task panel: every setting, the lights table, per-source tones, and a live preview.

OK applies the settings in one undo transaction and re-renders with progress; Cancel leaves the
view untouched. Mistakes (a zero light, an impossible camera) show in the panel's status line.
"""

import os

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from ..app import features
from ..engine.errors import AppelError
from ..engine.halftone import SYMBOLS
from ..output.svg import drawing_to_svg

UI = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                  "resources", "ui", "shaded_view.ui")

SPINS = {"spacing": "Spacing", "maxSymbol": "MaxSymbol", "contrastH": "ContrastH", "flight": "FLight",
         "ftone": "FTone", "scale": "Scale", "eyeDistance": "EyeDistance"}
CHECKS = {"hiddenLines": "HiddenLines", "tangentEdges": "TangentEdges", "perspective": "Perspective"}
COMBOS = {"method": ("Method", features._methods), "symbol": ("Symbol", lambda: list(SYMBOLS)),
          "shadowOutlines": ("ShadowOutlines", lambda: features.SHADOW_OUTLINES),
          "accuracy": ("Accuracy", lambda: list(features.ACCURACY)),
          "partView": ("PartView", lambda: features.PART_VIEW)}


class ShadedViewPanel:
    def __init__(self, obj):
        self.obj = obj
        self.form = FreeCADGui.PySideUic.loadUi(UI)
        self.form.setWindowTitle(f"Appel: {obj.Label}")
        self.camera = None   # a camera taken from the 3D view, applied on OK
        f = self.form
        for name, (prop, values) in COMBOS.items():
            getattr(f, name).addItems(values())
        self.load()
        f.accuracy.currentIndexChanged.connect(self.preset_chosen)
        f.addLight.clicked.connect(self.add_light)
        f.removeLight.clicked.connect(self.remove_light)
        f.lightFromView.clicked.connect(self.light_from_view)
        f.cameraFromView.clicked.connect(self.camera_from_view)
        f.updatePreview.clicked.connect(self.update_preview)

    # ---- properties <-> widgets ---------------------------------------------------------------------
    def load(self):
        f, o = self.form, self.obj
        for w, p in SPINS.items():
            v = getattr(o, p)
            getattr(f, w).setValue(float(getattr(v, "Value", v)))
        for w, p in CHECKS.items():
            getattr(f, w).setChecked(bool(getattr(o, p)))
        for w, (p, _) in COMBOS.items():
            box = getattr(f, w)
            box.setCurrentIndex(max(0, box.findText(str(getattr(o, p)))))
        t = f.lightsTable
        t.setRowCount(0)
        kinds, ints = list(o.LightKinds), list(o.LightIntensities)
        for i, v in enumerate(o.LightVectors):
            self._light_row(kinds[i] if i < len(kinds) else "distant", v, ints[i] if i < len(ints) else 1.0)
        tones = list(o.Tones)
        f.tonesTable.setRowCount(len(o.Sources))
        for i, s in enumerate(o.Sources):
            item = QtGui.QTableWidgetItem(s.Label)
            item.setFlags(item.flags() & ~QtCore.Qt.ItemIsEditable)
            f.tonesTable.setItem(i, 0, item)
            f.tonesTable.setItem(i, 1, QtGui.QTableWidgetItem(f"{tones[i] if i < len(tones) else 1.0:g}"))

    def _light_row(self, kind, v, s):
        t = self.form.lightsTable
        r = t.rowCount()
        t.insertRow(r)
        box = QtGui.QComboBox()
        box.addItems(list(features.LIGHT_KINDS))
        box.setCurrentIndex(max(0, box.findText(kind)))
        t.setCellWidget(r, 0, box)
        for c, val in enumerate((v.x, v.y, v.z, s), start=1):
            t.setItem(r, c, QtGui.QTableWidgetItem(f"{val:.6g}"))

    def values(self):
        """Property values from the widgets; AppelError with a one-line message on a bad entry."""
        from ..engine.errors import InputError
        f = self.form
        vals = {p: getattr(f, w).value() for w, p in SPINS.items()}
        vals.update({p: getattr(f, w).isChecked() for w, p in CHECKS.items()})
        vals.update({p: getattr(f, w).currentText() for w, (p, _) in COMBOS.items()})
        kinds, vecs, ints = [], [], []
        t = f.lightsTable
        for r in range(t.rowCount()):
            try:
                x, y, z, s = (float(t.item(r, c).text()) for c in range(1, 5))
            except (AttributeError, ValueError):
                raise InputError(f"light {r + 1}: X, Y, Z and intensity must be numbers") from None
            kinds.append(t.cellWidget(r, 0).currentText())
            vecs.append(FreeCAD.Vector(x, y, z))
            ints.append(s)
        vals.update(LightKinds=kinds, LightVectors=vecs, LightIntensities=ints)
        tones = []
        for r in range(f.tonesTable.rowCount()):
            try:
                tones.append(float(f.tonesTable.item(r, 1).text()))
            except (AttributeError, ValueError):
                raise InputError(f"tone of source {r + 1} must be a number (1 = full tone)") from None
        vals["Tones"] = tones
        return vals

    def apply(self, obj):
        # The widgets already show the chosen preset's spacing and method (preset_chosen): they win.
        vals = self.values()
        with obj.Proxy.quietly():
            for k, v in vals.items():
                setattr(obj, k, v)
        if self.camera is not None:
            cam = self.camera
            obj.ViewDirection, obj.UpVector = FreeCAD.Vector(*cam.view_dir), FreeCAD.Vector(*cam.up)
            obj.Perspective = cam.is_perspective
            if cam.is_perspective:
                obj.AutoTarget, obj.Target, obj.EyeDistance = False, FreeCAD.Vector(*cam.target), cam.distance

    # ---- buttons --------------------------------------------------------------------------------------
    def preset_chosen(self, _index=None):
        """A new accuracy preset fills Spacing and Method with the study's values (docs/accuracy.md)."""
        from ..engine.presets import preset
        f = self.form
        p = preset(f.accuracy.currentText())
        f.spacing.setValue(float(p["spacing_mm"]))
        i = f.method.findText(str(p.get("method", "")))
        if i >= 0:
            f.method.setCurrentIndex(i)
        self.status(f"preset {f.accuracy.currentText()}: spacing {p['spacing_mm']:g} mm, "
                    f"method {p.get('method', f.method.currentText())}; edit them if you like")

    def add_light(self):
        self._light_row("distant", FreeCAD.Vector(-1, -1, 1), 1.0)

    def remove_light(self):
        t = self.form.lightsTable
        rows = sorted({i.row() for i in t.selectedIndexes()}, reverse=True) or [t.rowCount() - 1]
        for r in rows:
            if r >= 0:
                t.removeRow(r)

    def light_from_view(self):
        from .commands import camera_from_view
        try:
            cam = camera_from_view()
        except AppelError as e:
            return self.status(str(e))
        t = self.form.lightsTable
        if t.rowCount() == 0:
            self.add_light()
        for c, val in enumerate(cam.view_dir, start=1):
            t.setItem(0, c, QtGui.QTableWidgetItem(f"{val:.6g}"))
        t.cellWidget(0, 0).setCurrentIndex(0)

    def camera_from_view(self):
        from .commands import camera_from_view
        try:
            self.camera = camera_from_view()
        except AppelError as e:
            return self.status(str(e))
        self.status("camera taken from the 3D view; it applies on OK")

    def status(self, text):
        self.form.statusLabel.setText(text)

    def update_preview(self):
        """Render the panel's settings on a scratch copy of the properties; the view is not changed."""
        from ..engine.render import render
        from .progress import Cancelled, run_with_progress
        obj, doc = self.obj, self.obj.Document
        doc.openTransaction("Appel preview")
        try:
            self.apply(obj)
            args = features.prepare(obj)
        except AppelError as e:
            doc.abortTransaction()
            return self.status(str(e))
        doc.abortTransaction()   # back to the saved settings; the preview renders from args alone
        try:
            result = run_with_progress("Appel", "Rendering the preview", render, *args)
        except Cancelled:
            return self.status("preview cancelled")
        except AppelError as e:
            return self.status(str(e))
        self.show_drawing(result.drawing)
        skipped = [d for d in result.plan.decisions if not d.enabled] if result.plan is not None else []
        self.status(f"{result.timings.get('total', 0):.2f} s, scale {result.transform.scale:g}; "
                    f"plan: {result.plan.method if result.plan is not None else '-'}, {len(skipped)} effects skipped "
                    f"(hover for why)")
        # The planner's summary (engine/plan.py): every effect on/off with its reason, as `bin/appel plan` prints.
        self.form.statusLabel.setToolTip("\n".join(result.plan.summary_lines()) if result.plan is not None else "")

    def show_drawing(self, drawing):
        from PySide import QtSvg
        r = QtSvg.QSvgRenderer(QtCore.QByteArray(drawing_to_svg(drawing).encode("utf-8")))
        label = self.form.preview
        w = max(label.width(), 260)
        h = max(int(w * drawing.height_mm / max(drawing.width_mm, 1e-9)), 1)
        pix = QtGui.QPixmap(w, h)
        pix.fill(QtCore.Qt.white)
        p = QtGui.QPainter(pix)
        r.render(p)
        p.end()
        label.setPixmap(pix)

    # ---- task dialog protocol -------------------------------------------------------------------------
    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self):
        from .commands import recompute_with_progress
        from .progress import Cancelled
        doc = self.obj.Document
        doc.openTransaction("Edit shaded view")
        try:
            self.apply(self.obj)
            recompute_with_progress(self.obj)
        except Cancelled:
            doc.abortTransaction()        # restores the properties and the page view alike
            return self.status("cancelled; nothing changed")
        except AppelError as e:
            doc.abortTransaction()
            return self.status(str(e))   # the panel stays open with the reason
        doc.commitTransaction()
        FreeCADGui.Control.closeDialog()
        return True

    def reject(self):
        FreeCADGui.Control.closeDialog()
        return True


current = None   # the open panel (for scripts and tests)


def open_panel(obj):
    global current
    if FreeCADGui.Control.activeDialog():
        FreeCADGui.Control.closeDialog()
    current = ShadedViewPanel(obj)
    FreeCADGui.Control.showDialog(current)
    return current
