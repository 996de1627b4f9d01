"""The demo drawing (Fig. 1 console, shaded, at a coarse 4 mm spacing to stay quick) plotted through the
emulator on a pty with a 256-byte buffer: the pens draw exactly the Drawing's segments, no overflow."""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "output"))

from plotkit import EmulatorProcess, compare_strokes, fast_device  # noqa: E402

from AppelWorkbench.engine.render import METHODS, RenderSettings, render  # noqa: E402
from AppelWorkbench.output.hpgl import drawing_to_hpgl  # noqa: E402
from AppelWorkbench.output.plotter import Sender, SendSettings  # noqa: E402


def demo_drawing(spacing_mm=4.0):
    import FreeCAD

    from AppelWorkbench.app.examples import console_scene
    from AppelWorkbench.commands.demo import best_method

    doc = FreeCAD.newDocument("PlotDemo")
    try:
        _, scene, camera, lights = console_scene(doc)
    finally:
        FreeCAD.closeDocument(doc.Name)
    return render(scene, camera, lights, RenderSettings(method=best_method(METHODS), spacing_mm=spacing_mm)).drawing


def test_demo_drawing_round_trip_through_the_emulator(tmp_path):
    drawing = demo_drawing()
    device = fast_device()
    text = drawing_to_hpgl(drawing, device).text
    emu = EmulatorProcess("query", device)
    try:
        port = emu.start()
        Sender(text, device, port, SendSettings(handshake="query", baud=230400, timeout_s=5.0),
               str(tmp_path / "demo.journal")).run()
        assert emu.wait_idle(60)
        st = emu.state()
        assert st["error"] is None and st["max_fill"] <= 256
        missing, foreign, dup = compare_strokes(drawing, device, st["segments"])
        assert not missing and not foreign and dup == 0
        print(f"demo: {len(st['segments'])} segments plotted, {len(text)} bytes, fullest buffer {st['max_fill']}")
    finally:
        emu.stop()
