"""The workbench's commands (Appel_Verb): icon, menu text, tooltip, one undo transaction each."""

import os

import FreeCAD
import FreeCADGui

from ..app import features, techdraw
from ..engine.errors import AppelError, InputError
from ..engine.scene import Camera
from . import messages
from .progress import Cancelled, run_with_progress

ICONS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     "resources", "icons")
TOOLBAR = ["Appel_ShadeSelection", "Appel_SetLightFromView", "Appel_EditLights", "Appel_ExportPage",
           "Appel_ExportHPGL", "Appel_SendToPlotter"]
MENU = TOOLBAR


# ---- what the user is looking at ------------------------------------------------------------------------
def camera_from_view(view=None):
    """The engine Camera of the active 3D view (Coin camera: looks along its -Z, up is its +Y)."""
    if view is None:
        gdoc = FreeCADGui.ActiveDocument
        view = getattr(gdoc, "ActiveView", None) if gdoc else None
        if gdoc is not None and not hasattr(view, "getCameraOrientation"):
            # A page (or other) window is in front: use the document's 3D view behind it.
            views = gdoc.mdiViewsOfType("Gui::View3DInventor")
            view = views[0] if views else None
    if view is None or not hasattr(view, "getCameraOrientation"):
        raise InputError("no 3D view is active; click into the 3D view of the model, then try again")
    rot = view.getCameraOrientation()
    toward_eye = rot.multVec(FreeCAD.Vector(0, 0, 1))
    up = rot.multVec(FreeCAD.Vector(0, 1, 0))
    vd, upv = (toward_eye.x, toward_eye.y, toward_eye.z), (up.x, up.y, up.z)
    if view.getCameraType() == "Perspective":
        cam = view.getCameraNode()
        eye = FreeCAD.Vector(*cam.position.getValue().getValue())
        target = eye - toward_eye * float(cam.focalDistance.getValue())
        return Camera.perspective((eye.x, eye.y, eye.z), (target.x, target.y, target.z), upv)
    return Camera.orthographic(vd, upv)


def check_eye_outside(camera, sources):
    if not camera.is_perspective:
        return
    eye = FreeCAD.Vector(*map(float, camera.eye))
    for o in sources:
        s = o.Shape
        if s.Solids and s.BoundBox.isInside(eye) and s.isInside(eye, 1e-6, True):
            raise InputError(f"the camera is inside {o.Label}; zoom out or move the view so the eye is outside")


def selected_sources():
    sel = FreeCADGui.Selection.getSelection()
    if not sel:
        raise InputError("nothing is selected: select one or more solids in the 3D view or the tree")
    out = []
    for o in sel:
        shape = getattr(o, "Shape", None)
        if shape is None or shape.isNull() or not shape.Faces:
            raise InputError(f"{o.Label} is not a solid or a surface (it has no faces); select solids to shade")
        out.append(o)
    return out


def selected_shaded_view():
    """The ShadedView the user means: selected (or its page view selected), else the only one."""
    doc = FreeCAD.ActiveDocument
    if doc is None:
        raise InputError("no document is open")
    for o in FreeCADGui.Selection.getSelection():
        if _is_shaded(o):
            return o
        sv = getattr(o, techdraw.VIEW_PROPERTY, None)
        if sv is not None:
            return sv
        if o.isDerivedFrom("TechDraw::DrawPage"):
            for v in o.Views:
                if getattr(v, techdraw.VIEW_PROPERTY, None) is not None:
                    return getattr(v, techdraw.VIEW_PROPERTY)
    views = [o for o in doc.Objects if _is_shaded(o)]
    if len(views) == 1:
        return views[0]
    if not views:
        raise InputError("there is no shaded view yet: select solids and use Shade selection first")
    raise InputError("there are several shaded views: select the one you mean in the tree")


def _is_shaded(o):
    return type(getattr(o, "Proxy", None)).__name__ == "ShadedView"


# ---- rendering with progress -----------------------------------------------------------------------------
def recompute_with_progress(obj):
    """Render on a worker thread with a Cancel button, then recompute the document with that result."""
    from ..engine.render import render
    args = features.prepare(obj)
    obj.Proxy.pending = run_with_progress("Appel", f"Shading {obj.Label} ({obj.Method})", render, *args)
    obj.touch()
    obj.Document.recompute()
    if obj.Status != "ok":
        raise InputError(obj.Status)


class _Command:
    """Common plumbing: resources, an undo transaction, user mistakes in a message box."""

    name, icon, menu, tip = "", "", "", ""

    def GetResources(self):
        return {"Pixmap": os.path.join(ICONS, self.icon), "MenuText": self.menu, "ToolTip": self.tip}

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None

    def Activated(self):
        doc = FreeCAD.ActiveDocument
        doc.openTransaction(self.menu.replace("&", ""))
        try:
            self.run(doc)
        except Cancelled as e:
            doc.abortTransaction()
            FreeCAD.Console.PrintMessage(f"Appel: {e}\n")
            return
        except AppelError as e:
            doc.abortTransaction()
            messages.user_error(str(e))
            return
        except Exception as e:  # a bug of ours: say it in one line, details in the report view
            doc.abortTransaction()
            import traceback
            FreeCAD.Console.PrintError(traceback.format_exc())
            messages.user_error(f"internal error in {self.name}: {type(e).__name__}: {e}".splitlines()[0])
            return
        doc.commitTransaction()

    def run(self, doc):
        raise NotImplementedError


class ShadeSelection(_Command):
    name, icon = "Appel_ShadeSelection", "ShadeSelection.svg"
    menu = "&Shade selection"
    tip = ("Create a shaded view (Appel 1968) of the selected solids on a new TechDraw page, "
           "seen as in the current 3D view")

    def run(self, doc):
        from ..app import preferences
        check_core()
        sources = selected_sources()
        camera = camera_from_view()
        check_eye_outside(camera, sources)
        d = preferences.defaults()
        method = d["method"] if d["method"] in features._methods() else None
        obj = features.make_shaded_view(sources, camera=camera, method=method, size=d["sheet"],
                                        title=doc.Label, recompute=False, **preferences.view_properties())
        recompute_with_progress(obj)
        page = features.page_of(obj)
        page.ViewObject.show()
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(obj)
        self.created = obj


class SetLightFromView(_Command):
    name, icon = "Appel_SetLightFromView", "SetLightFromView.svg"
    menu = "Set &light from view"
    tip = "Put the first light of the shaded view behind the viewer: light falls along the current 3D view"

    def run(self, doc):
        obj = selected_shaded_view()
        camera = camera_from_view()
        vecs = list(obj.LightVectors) or [FreeCAD.Vector()]
        kinds = list(obj.LightKinds) or ["distant"]
        vecs[0] = FreeCAD.Vector(*camera.view_dir)
        kinds[0] = "distant"
        obj.LightKinds, obj.LightVectors = kinds, vecs
        if not list(obj.LightIntensities):
            obj.LightIntensities = [1.0]
        recompute_with_progress(obj)


class EditLights(_Command):
    name, icon = "Appel_EditLights", "EditLights.svg"
    menu = "&Edit lights and settings..."
    tip = "Edit the lights (direction or position, intensity) and every setting of the shaded view, with a preview"

    def Activated(self):   # the task panel owns its own transaction (OK commits, Cancel aborts)
        try:
            obj = selected_shaded_view()
        except AppelError as e:
            messages.user_error(str(e))
            return
        from . import task_panel
        task_panel.open_panel(obj)


class ExportPage(_Command):
    name, icon = "Appel_ExportPage", "ExportPage.svg"
    menu = "Export &page..."
    tip = "Export the shaded view's TechDraw page to PDF or SVG"

    def run(self, doc):
        from PySide import QtGui

        from ..app import page_export
        page = features.page_of(selected_shaded_view())
        if page is None:
            raise InputError("this shaded view has no page; use Shade selection to make one")
        path, _ = QtGui.QFileDialog.getSaveFileName(FreeCADGui.getMainWindow(), "Export page",
                                                    os.path.join(os.path.expanduser("~"), page.Label + ".pdf"),
                                                    "PDF (*.pdf);;SVG (*.svg)")
        if not path:
            return
        export_page_to(page, path)
        FreeCAD.Console.PrintMessage(f"Appel: page written to {path}\n")


def export_page_to(page, path):
    from ..app import page_export
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".pdf", ".svg"):
        raise InputError(f"export the page as .pdf or .svg, not {ext or 'a name without extension'}")
    return page_export.export_page(page, **{ext[1:]: path})


class ExportHPGL(_Command):
    name, icon = "Appel_ExportHPGL", "ExportHPGL.svg"
    menu = "Export &HPGL..."
    tip = "Write the shaded view as HPGL for a pen plotter (device from the Appel preferences)"

    def run(self, doc):
        from PySide import QtGui

        from ..app import hpgl_export
        hpgl_export.check_available()
        obj = selected_shaded_view()
        path, _ = QtGui.QFileDialog.getSaveFileName(FreeCADGui.getMainWindow(), "Export HPGL",
                                                    os.path.join(os.path.expanduser("~"), obj.Label + ".hpgl"),
                                                    "HPGL (*.hpgl *.plt)")
        if path:
            info = hpgl_export.write_hpgl(obj, path)
            FreeCAD.Console.PrintMessage(f"Appel: {info}\n")


class SendToPlotter(_Command):
    name, icon = "Appel_SendToPlotter", "SendToPlotter.svg"
    menu = "Send to pl&otter"
    tip = "Plot the shaded view on the pen plotter set in the Appel preferences (port, device)"

    def run(self, doc):
        from ..app import hpgl_export
        hpgl_export.check_available()
        hpgl_export._module("plotter", "Sending to a plotter")
        obj = selected_shaded_view()
        hpgl_export.drawing_of(obj)   # render here (main thread) if this session has not yet
        info = run_with_progress("Appel", f"Plotting {obj.Label}", hpgl_export.send_to_plotter, obj)
        messages.info(info)


COMMANDS = [ShadeSelection, SetLightFromView, EditLights, ExportPage, ExportHPGL, SendToPlotter]


def register():
    for c in COMMANDS:
        FreeCADGui.addCommand(c.name, c())


# ---- the compiled core on first use --------------------------------------------------------------------
_core_checked = [False]


def check_core():
    """Build the C++ core on first use if a compiler is here (with progress); else one message, no import error."""
    from ..app import core_setup
    if core_setup.core_status() is None:
        return
    if not core_setup.can_build():
        raise InputError(core_setup.missing_message())
    from .progress import run_lines_with_progress
    ok, msg = run_lines_with_progress("Building the Appel core (first use)", core_setup.build_core)
    if not ok:
        raise InputError(msg)
    FreeCAD.Console.PrintMessage(f"Appel: {msg}\n")


def check_core_once():
    if _core_checked[0]:
        return
    _core_checked[0] = True
    from ..app import core_setup
    status = core_setup.core_status()
    if status is not None:
        hint = "it will be built on first use" if core_setup.can_build() else core_setup.missing_message()
        FreeCAD.Console.PrintWarning(f"Appel: {status.split(';')[0]}; {hint}\n")
