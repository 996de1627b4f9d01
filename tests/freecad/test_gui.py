"""The real FreeCAD GUI (offscreen Qt): workbench, Shade selection through its command, a page screenshot."""

import os
import shutil

import numpy as np
import pytest

from AppelWorkbench.engine.presets import preset
from fc_run import run_job
from pdf_raster import read_pgm


def test_shade_selection_in_the_real_gui_puts_the_view_on_a_page(tmp_path, artifacts):
    shot, pgm, hpgl = str(tmp_path / "page.png"), str(tmp_path / "page.pgm"), str(tmp_path / "v.hpgl")
    import FreeCAD
    from AppelWorkbench.app import features
    hdoc = FreeCAD.newDocument("Headless")
    box = hdoc.addObject("Part::Box", "Box")
    hdoc.recompute()
    features.make_shaded_view([box])
    hdoc.saveAs(str(tmp_path / "headless.FCStd"))
    FreeCAD.closeDocument(hdoc.Name)
    rc, out, res = run_job("gui_shade", tmp_path, {"screenshot": shot, "screenshot_pgm": pgm, "hpgl": hpgl,
                                                         "pdf": str(tmp_path / "page.pdf"),
                                                         "headless_fcstd": str(tmp_path / "headless.FCStd")}, gui=True)
    assert rc == 0 and res.get("ok"), out[-3000:] + res.get("error", "")
    shutil.copy(shot, os.path.join(artifacts, "gui_shade_selection_page.png"))
    assert "AppelWorkbench" in res["workbenches"] and res["active"] == "AppelWorkbench"
    assert "During initialization the error" not in out and "Traceback" not in out, out[-3000:]
    assert set(res["commands"]) == {"Appel_ShadeSelection", "Appel_SetLightFromView", "Appel_EditLights",
                                    "Appel_ExportPage", "Appel_ExportHPGL", "Appel_SendToPlotter"}
    assert res["export_hpgl"] == "AppelWorkbench.app.hpgl_export"
    # The mistake (nothing selected) answered in a message box; nothing was created.
    assert res["mistake_messages"][0].startswith("nothing is selected") and res["mistake_added"] == 0
    # The command made one view of the two selected solids, from the isometric 3D view, undoably.
    assert res["shaded_views"] == 1 and res["status"] == "ok" and res["sources"] == ["Box", "Cyl"]
    assert np.allclose(res["view_dir"], np.ones(3) * [1, -1, 1] / np.sqrt(3), atol=1e-4)
    assert res["undo"][0] == "Shade selection" and res["after_undo"] == 0
    assert res["contrast_h"] == 0.7                           # the preference page's default was used
    assert {"prefSpacing", "prefDevice", "prefPort", "prefBaud"} <= set(res["pref_widgets"])
    # One graphics item for the whole shaded drawing, not one per symbol (TechDraw slows per item).
    assert res["symbol_sites"] > 300 and res["graphics_items"] < 100, (res["symbol_sites"], res["graphics_items"])
    # Set light from view (front view: toward the eye is -y), then the task panel's preview and OK.
    assert np.allclose(res["light_from_front"], [0, -1, 0], atol=1e-6) and res["light_svg_changed"]
    assert res["panel_open"] and res["preview"] and res["preview"][0] >= 200
    # The panel shows the effect plan: a count in the status line, every effect with its reason on hover.
    assert "effects skipped" in res["preview_status"], res["preview_status"]
    assert res["preview_plan_tip"].startswith("method:") and "cast_shadows" in res["preview_plan_tip"]
    assert res["spacing_before_ok"] == 2.0 and res["spacing_after_ok"] == 3.0 and res["panel_closed"]
    fine = preset("fine")
    assert tuple(res["preset_widgets"]) == (pytest.approx(fine["spacing_mm"], abs=0.01), fine["method"])
    assert tuple(res["accuracy_after_ok"]) == ("fine", fine["method"])
    assert res["panel_bad_entry"][0] is None and "must be numbers" in res["panel_bad_entry"][1]
    assert res["undo_names"][:3] == ["Edit shaded view", "Set light from view", "Shade selection"]
    assert res["pdf_size"] > 1000
    assert res["cancelled_after"] is not None and res["cancelled_after"] < 3.0
    msgs = res["messages_all"]
    assert any("Wire is not a solid" in m for m in msgs) and any("camera is inside Box" in m for m in msgs), msgs
    assert res["views_after_mistakes"] == 1
    assert res["headless_vp"] == "ViewProviderShadedView" and os.path.isfile(res["headless_icon"])
    # The screenshot: not blank, the paper where the page is, ink where the view is.
    img = read_pgm(open(pgm, "rb").read())
    assert img.std() > 10
    px0, py0, px1, py1 = (int(round(v)) for v in res["page_px"])
    paper = img[py0 + 5:py1 - 5, px0 + 5:px1 - 5]
    assert np.median(paper) > 240                             # white paper inside the page rectangle
    assert np.median(img[:, : max(px0 - 3, 1)]) < 200        # grey canvas outside it
    vx0, vy0, vx1, vy1 = (int(round(v)) for v in res["view_px"])
    view = img[vy0:vy1, vx0:vx1]
    ink = view < 128
    assert ink.mean() > 0.01, ink.mean()
    ys, xs = np.nonzero(ink)
    # The ink spans the view (its lines reach within a few percent of the symbol's bounds).
    assert xs.min() < 0.1 * view.shape[1] and xs.max() > 0.9 * view.shape[1]
    assert ys.min() < 0.15 * view.shape[0] and ys.max() > 0.85 * view.shape[0]
    # File > Export HPGL: written when output/hpgl.py is installed, else one plain message.
    if res["plot"] is not None:                                # Send to plotter, emulated on a pty
        assert res["plot"]["error"] is None and res["plot"]["segments"] >= res["plot"]["want"] > 8 \
            and res["plot"]["message"], res["plot"]
    if not res["hpgl_written"]:
        assert any("not available yet" in m for m in res["messages"]), res["messages"]
