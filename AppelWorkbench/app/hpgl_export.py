"""HPGL from a ShadedView: File > Export type (registered in Init.py), Export HPGL and Send to plotter.

Wires FreeCAD objects to output/hpgl.py (pure text) and output/plotter.py (the serial port). While
those modules are not installed, every entry says so in one line instead of pretending.
"""

import importlib

from ..engine.errors import InputError
from ..output.atomic import atomic_write


def _module(name, what):
    try:
        return importlib.import_module(f"..output.{name}", __package__)
    except ModuleNotFoundError as e:
        if e.name and e.name.endswith(f"output.{name}"):
            raise InputError(f"{what} is not available yet in this version of the Appel workbench "
                             f"(AppelWorkbench/output/{name}.py is missing)") from None
        raise


def check_available():
    _module("hpgl", "HPGL export")
    _module("devices", "HPGL export")


def shaded_views_in(objects):
    """The ShadedViews among objects (a page or its views count for their ShadedView)."""
    from . import techdraw
    out = []
    for o in objects:
        cand = [o]
        if o.isDerivedFrom("TechDraw::DrawPage"):
            cand = [getattr(v, techdraw.VIEW_PROPERTY, None) for v in o.Views]
        elif hasattr(o, techdraw.VIEW_PROPERTY):
            cand = [getattr(o, techdraw.VIEW_PROPERTY)]
        for c in cand:
            if c is not None and type(getattr(c, "Proxy", None)).__name__ == "ShadedView" and c not in out:
                out.append(c)
    return out


def drawing_of(obj):
    """The view's current Drawing (re-rendered when this session has not rendered it yet)."""
    from . import features
    if getattr(obj.Proxy, "result", None) is None:
        obj.Proxy.result = features.render_view(obj)
    return obj.Proxy.result.drawing


def device_name():
    from . import preferences
    return preferences.defaults()["plotter_device"]


def hpgl_text(obj, device=None):
    hpgl = _module("hpgl", "HPGL export")
    devices = _module("devices", "HPGL export")
    dev = devices.load_device(device or device_name())
    return hpgl.drawing_to_hpgl(drawing_of(obj), dev, hpgl.HpglOptions()), dev


def write_hpgl(obj, path, device=None):
    res, dev = hpgl_text(obj, device)
    atomic_write(path, res.text)
    return f"{obj.Label}: HPGL for {dev.name} written to {path} ({len(res.text)} bytes)"


def export(objects, filename):
    """FreeCAD's File > Export entry (HPGL pen plotter): the first ShadedView among the selection."""
    import FreeCAD
    try:
        views = shaded_views_in(objects)
        if not views:
            raise InputError("select a shaded view (or its page) to export HPGL; use Shade selection first")
        FreeCAD.Console.PrintMessage(write_hpgl(views[0], filename) + "\n")
    except InputError as e:
        FreeCAD.Console.PrintError(f"Appel: {e}\n")
        if FreeCAD.GuiUp:
            from ..gui import messages
            messages.user_error(str(e))


def send_to_plotter(obj, port=None, progress=None):
    """Plot on the device and port of the preferences through output/plotter.py (when installed).

    Safe on a worker thread: reads only the view's last Drawing and the preferences.
    """
    plotter = _module("plotter", "Sending to a plotter")
    from . import preferences
    d = preferences.defaults()
    res, dev = hpgl_text(obj, d["plotter_device"])
    port = port or d["plotter_port"]
    settings = plotter.SendSettings(handshake=dev.handshake, baud=int(d["plotter_baud"] or dev.baud))
    stats = plotter.send_hpgl(res.text, dev, port, settings, progress=progress, source_name=obj.Label)
    return f"{obj.Label} plotted on {dev.name} at {port}" + (f" ({stats})" if stats else "")


__all__ = ["export", "write_hpgl", "send_to_plotter", "check_available", "shaded_views_in"]
