"""The user's defaults (Tools > Preferences > Appel), read from FreeCAD's parameter store; no Qt here."""

import FreeCAD

PARAM_PATH = "User parameter:BaseApp/Preferences/Mod/Appel"


def params():
    return FreeCAD.ParamGet(PARAM_PATH)


def defaults():
    """Defaults for a new ShadedView and for plotting; the preference page (resources/ui) writes them."""
    p = params()
    return {
        "method": p.GetString("Method", ""),
        "spacing": p.GetFloat("Spacing", 2.0),
        "contrast_h": p.GetFloat("ContrastH", 0.8),
        "sheet": p.GetString("Sheet", "A4") or "A4",
        "accuracy": p.GetString("Accuracy", "normal") or "normal",
        "hidden_lines": p.GetBool("HiddenLines", False),
        "plotter_device": p.GetString("PlotterDevice", "hpgl2") or "hpgl2",
        "plotter_port": p.GetString("PlotterPort", "/dev/ttyUSB0") or "/dev/ttyUSB0",
        "plotter_baud": p.GetInt("PlotterBaud", 9600) or 9600,
    }


def view_properties():
    """Property values for make_shaded_view(**props) from the defaults (only what the user set)."""
    d = defaults()
    props = {"Spacing": d["spacing"], "ContrastH": d["contrast_h"], "HiddenLines": d["hidden_lines"]}
    from ..engine.presets import NAMES
    if d["accuracy"] in NAMES:
        props["Accuracy"] = d["accuracy"]
    return props
