# Real FreeCAD GUI (offscreen): activate the workbench, select solids, run Appel_ShadeSelection, screenshot the page.
import json
import os
import sys
import traceback

P = json.load(open(os.environ["APPEL_TEST_JOB"]))
out = {}
try:
    import FreeCAD
    import FreeCADGui
    FreeCADGui.showMainWindow()
    from PySide import QtCore, QtGui
    out["workbenches"] = sorted(FreeCADGui.listWorkbenches())
    FreeCADGui.activateWorkbench("AppelWorkbench")
    out["active"] = FreeCADGui.activeWorkbench().name()
    out["commands"] = [c for c in FreeCADGui.listCommands() if c.startswith("Appel_")]
    out["export_hpgl"] = FreeCAD.getExportType().get("hpgl")
    # The preference page's form loads with FreeCAD's Pref* widgets, and its values are the defaults.
    from AppelWorkbench.gui import preferences as gui_prefs
    from AppelWorkbench.app import preferences as app_prefs
    form = FreeCADGui.PySideUic.loadUi(gui_prefs.UI)
    out["pref_widgets"] = sorted(w.objectName() for w in form.findChildren(QtGui.QWidget)
                                 if w.objectName().startswith("pref"))
    app_prefs.params().SetFloat("ContrastH", 0.7)
    doc = FreeCAD.newDocument("GuiShade")
    FreeCADGui.updateGui()
    # A user mistake first: nothing selected -> a message box, no traceback, no new object.
    FreeCADGui.Selection.clearSelection()
    n0 = len(doc.Objects)
    FreeCADGui.runCommand("Appel_ShadeSelection")
    from AppelWorkbench.gui import messages
    out["mistake_messages"] = messages.open_messages()
    out["mistake_added"] = len(doc.Objects) - n0
    box = doc.addObject("Part::Box", "Box")
    box.Length, box.Width, box.Height = 40, 30, 25
    cyl = doc.addObject("Part::Cylinder", "Cyl")
    cyl.Radius, cyl.Height = 8, 35
    cyl.Placement.Base = FreeCAD.Vector(55, 15, 0)
    doc.recompute()
    view = FreeCADGui.ActiveDocument.ActiveView
    view.viewIsometric()
    FreeCADGui.updateGui()
    FreeCADGui.Selection.addSelection(box)
    FreeCADGui.Selection.addSelection(cyl)
    FreeCADGui.runCommand("Appel_ShadeSelection")
    for _ in range(20):
        FreeCADGui.updateGui()
    svs = [o for o in doc.Objects if type(getattr(o, "Proxy", None)).__name__ == "ShadedView"]
    out["shaded_views"] = len(svs)
    sv = svs[0]
    out["status"] = sv.Status
    out["contrast_h"] = sv.ContrastH
    out["sources"] = [s.Name for s in sv.Sources]
    out["view_dir"] = [sv.ViewDirection.x, sv.ViewDirection.y, sv.ViewDirection.z]
    out["undo"] = list(doc.UndoNames)
    from AppelWorkbench.app import features, techdraw
    page = features.page_of(sv)
    sym = features.symbol_view(sv)
    out["bounds"] = list(techdraw.view_bounds(sym))
    out["page_size"] = [page.Template.Width.Value, page.Template.Height.Value]
    # The page's MDI view: fit it and grab it as the user sees it.
    mw = FreeCADGui.getMainWindow()
    mdi = mw.findChild(QtGui.QMdiArea)
    sub = [w for w in mdi.subWindowList() if page.Label in w.windowTitle() or "Page" in w.windowTitle()]
    out["mdi_titles"] = [w.windowTitle() for w in mdi.subWindowList()]
    win = sub[-1]
    mdi.setActiveSubWindow(win)
    win.showMaximized()
    mw.resize(1400, 1000)
    FreeCADGui.updateGui()
    FreeCADGui.runCommand("TechDraw_ToggleFrame") if False else None
    gv = win.widget().findChild(QtGui.QGraphicsView)
    out["graphics_items"] = len(gv.scene().items())
    out["symbol_sites"] = sv.SymbolCount
    gv.fitInView(gv.scene().itemsBoundingRect(), QtCore.Qt.KeepAspectRatio)
    FreeCADGui.updateGui()

    def vp(x, y):   # page mm (y up) -> viewport pixels; TechDraw's scene is 0.1 mm units, y down
        p = gv.mapFromScene(QtCore.QPointF(x * 10.0, -y * 10.0))
        return [p.x(), p.y()]

    x0, y0, x1, y1 = out["bounds"]
    out["view_px"] = vp(x0, y1) + vp(x1, y0)
    out["page_px"] = vp(0, page.Template.Height.Value) + vp(page.Template.Width.Value, 0)
    pix = gv.viewport().grab()
    pix.save(P["screenshot"], "PNG")
    pix.toImage().convertToFormat(QtGui.QImage.Format_Grayscale8).save(P["screenshot_pgm"], "PGM")
    out["screenshot_size"] = [pix.width(), pix.height()]
    # File > Export with the registered HPGL type, as Std_Export does: module.export(selection, name).
    import importlib
    importlib.import_module(FreeCAD.getExportType("hpgl")[0]).export([sv], P["hpgl"])
    out["hpgl_written"] = os.path.exists(P["hpgl"])
    out["messages"] = messages.open_messages()
    # Send to plotter through the command, to an emulated plotter on a real pty (port from preferences).
    try:
        from AppelWorkbench.output.emulator import PlotterEmulator
        from AppelWorkbench.output.devices import load_device
    except ImportError:
        out["plot"] = None
    else:
        dev = load_device("hp7475a")
        emu = PlotterEmulator(1024, dev.handshake, dev.units_per_mm, pen_down_mm_s=4000.0)
        app_prefs.params().SetString("PlotterDevice", "hp7475a")
        app_prefs.params().SetString("PlotterPort", emu.start())
        app_prefs.params().SetInt("PlotterBaud", 115200)
        small = features.make_shaded_view([box], method="wireframe", scale=1.0, name="PlotMe")
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(small)
        FreeCADGui.runCommand("Appel_SendToPlotter")
        emu.stop()
        want = sum(len(p) - 1 for L in small.Proxy.result.drawing.layers.values() for p in L.polylines)
        features.remove_shaded_view(small)
        out["plot"] = {"segments": len(emu.segments), "error": emu.error,
                       "want": want,
                       "message": [m for m in messages.open_messages() if "plotted" in m]}
    # Set light from view: look from the front; the first light now falls along that view.
    view.viewFront()
    FreeCADGui.updateGui()
    svg0 = sym.Symbol
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(sv)
    FreeCADGui.runCommand("Appel_SetLightFromView")
    L = sv.LightVectors[0]
    out["light_from_front"] = [L.x, L.y, L.z]
    out["light_svg_changed"] = sym.Symbol != svg0
    # Edit lights: the task panel, a preview, then OK applies a new spacing in one transaction.
    FreeCADGui.runCommand("Appel_EditLights")
    from AppelWorkbench.gui import task_panel
    panel = task_panel.current
    out["panel_open"] = bool(FreeCADGui.Control.activeDialog()) and panel is not None
    # Choosing an accuracy preset fills the study's spacing and method; the user's later edit wins.
    fine = panel.form.accuracy.findText("fine")
    panel.form.accuracy.setCurrentIndex(fine)
    out["preset_widgets"] = (panel.form.spacing.value(), panel.form.method.currentText())
    panel.form.spacing.setValue(3.0)
    panel.update_preview()
    pm = panel.form.preview.pixmap()
    out["preview"] = [pm.width(), pm.height()] if pm is not None and not pm.isNull() else None
    out["preview_status"] = panel.form.statusLabel.text()
    out["preview_plan_tip"] = panel.form.statusLabel.toolTip()
    out["spacing_before_ok"] = sv.Spacing.Value          # the preview does not change the view
    panel.form.lightsTable.item(0, 1).setText("not a number")
    out["panel_bad_entry"] = (panel.accept(), panel.form.statusLabel.text())
    panel.form.lightsTable.item(0, 1).setText("0.3")
    panel.accept()
    out["spacing_after_ok"] = sv.Spacing.Value
    out["accuracy_after_ok"] = (sv.Accuracy, sv.Method)
    out["panel_closed"] = not FreeCADGui.Control.activeDialog()
    out["undo_names"] = list(doc.UndoNames)
    # Export page through the command's writer (the GUI route: TechDrawGui on the shown page).
    from AppelWorkbench.gui import commands
    commands.export_page_to(page, P["pdf"])
    out["pdf_size"] = os.path.getsize(P["pdf"])
    # Progress with Cancel: a slow job returns at once when Cancel is pressed.
    import time
    from AppelWorkbench.gui.progress import Cancelled, run_with_progress

    def press_cancel():
        for w in QtGui.QApplication.topLevelWidgets():
            if isinstance(w, QtGui.QProgressDialog) and w.isVisible():
                w.cancel()
    QtCore.QTimer.singleShot(900, press_cancel)
    t0 = time.monotonic()
    try:
        run_with_progress("Appel", "slow", time.sleep, 6.0)
        out["cancelled_after"] = None
    except Cancelled:
        out["cancelled_after"] = time.monotonic() - t0
    # More mistakes: a wire (no faces) selected; a perspective eye inside the box.
    wire = doc.addObject("Part::Feature", "Wire")
    import Part
    wire.Shape = Part.makeCircle(5)
    doc.recompute()
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(wire)
    FreeCADGui.runCommand("Appel_ShadeSelection")
    view.setCameraType("Perspective")
    view.viewIsometric()
    cam = view.getCameraNode()
    cam.position.setValue(20, 15, 12)
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(box)
    FreeCADGui.runCommand("Appel_ShadeSelection")
    out["messages_all"] = messages.open_messages()
    out["views_after_mistakes"] = len([o for o in doc.Objects if type(getattr(o, "Proxy", None)).__name__ == "ShadedView"])
    # Undo (x4: edit, light, ... shade) removes the shaded view again (one transaction each).
    for _ in range(len(doc.UndoNames)):
        doc.undo()
    out["after_undo"] = len([o for o in doc.Objects if type(getattr(o, "Proxy", None)).__name__ == "ShadedView"])
    # A document saved by freecadcmd (no view provider) opens with our view provider attached.
    hd = FreeCAD.openDocument(P["headless_fcstd"])
    hsv = [o for o in hd.Objects if type(getattr(o, "Proxy", None)).__name__ == "ShadedView"][0]
    out["headless_vp"] = type(hsv.ViewObject.Proxy).__name__
    out["headless_icon"] = hsv.ViewObject.Proxy.getIcon()
    out["ok"] = True
except Exception:
    out["error"] = traceback.format_exc()
with open(P["result"], "w") as fh:
    json.dump(out, fh)
sys.stdout.flush()
os._exit(0 if out.get("ok") else 1)
