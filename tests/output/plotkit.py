"""Shared pieces of the plotter tests: a test drawing (wireframe + halftone), a fast device, stroke comparison."""

import dataclasses
import os
import sys

import numpy as np

from AppelWorkbench.engine.drawing import Drawing, LAYER_OUTLINE, LAYER_TONE
from AppelWorkbench.engine.halftone import roster, symbol_strokes
from AppelWorkbench.output.devices import load_device
from AppelWorkbench.output.emulator import PlotterEmulator
from AppelWorkbench.output.hpgl import HpglOptions, drawing_to_hpgl, plotted_strokes, plotter_from_page

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
APPEL = [sys.executable, os.path.join(ROOT, "bin", "appel")]
EMU_SPEED_MM_S = 4000.0


def wireframe_and_halftone(spacing=4.0, seed=7):
    """A box on a plate drawn as a wireframe (engine.render) with synthetic plus-sign halftone over it."""
    from AppelWorkbench.engine import primitives
    from AppelWorkbench.engine.render import RenderSettings, render
    from AppelWorkbench.engine.scene import Camera

    scene = primitives.box_on_plate()
    cam = Camera.orthographic((1.0, -0.8, 0.7), (0, 0, 1))
    d = render(scene, cam, [], RenderSettings(method="wireframe", fit_to_mm=(160.0, 110.0))).drawing
    rng = np.random.default_rng(seed)
    (x0, y0), (x1, y1) = d.bounds()
    sites, _ = roster((x0 + 2, y0 + 2), (x1 - 2, y1 - 2), spacing)
    for c in sites:
        for p in symbol_strokes(c, rng.uniform(0.2, 0.9) * spacing):
            d.layer(LAYER_TONE).add(p)
    return d


def fast_device(name="hp7475a"):
    """A profile whose speeds match the emulator's (so the 'none' throttle models it)."""
    v = EMU_SPEED_MM_S / 10.0
    return dataclasses.replace(load_device(name), pen_down_cm_s=v, pen_up_cm_s=v, pen_lift_s=0.0, vs_max_cm_s=None)


def emulator(handshake, device, **kw):
    return PlotterEmulator(256, handshake, device.units_per_mm, pen_down_mm_s=EMU_SPEED_MM_S,
                           pen_up_mm_s=EMU_SPEED_MM_S, **kw)


def canonical(seg):
    """Segments (x0, y0, x1, y1) as a sorted tuple of endpoints (direction does not matter)."""
    a, b = (int(round(seg[0])), int(round(seg[1]))), (int(round(seg[2])), int(round(seg[3])))
    return (a, b) if a <= b else (b, a)


def drawing_segments_units(drawing, device, options=HpglOptions()):
    """Every segment of the Drawing in plotter units (floats), through the same page->plotter map."""
    M, off, _, _ = plotter_from_page(drawing, device, options)
    out = []
    for layer in drawing.layers.values():
        for p in plotted_strokes(layer, options):
            q = np.asarray(p, float) @ M.T + off
            out += [tuple(np.r_[a, b]) for a, b in zip(q[:-1], q[1:])]
    return out


def compare_strokes(drawing, device, emu_segments):
    """(missing, foreign, duplicates): drawing segments not drawn, drawn segments not in the drawing, repeats."""
    want = {canonical(s) for s in drawing_segments_units(drawing, device)}
    got = [canonical(s[:4]) for s in emu_segments]
    # A segment shorter than a plotter unit is a dot; where a drawn line passes through it, it is drawn.
    ends = {p for g in got for p in g}
    missing = {w for w in want - set(got) if not (w[0] == w[1] and w[0] in ends)}
    foreign = set(got) - want
    return missing, foreign, len(got) - len(set(got))


class EmulatorProcess:
    """The emulator in its own process (a plotter is another machine: no shared interpreter lock), driven
    over a pipe: start, reconnect, wait_idle, state (segments, error, max_fill), stop."""

    def __init__(self, handshake, device, **kw):
        import multiprocessing as mp
        ctx = mp.get_context("fork")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_serve, args=(child, handshake, device.units_per_mm, kw), daemon=True)
        self.proc.start()

    def _call(self, *msg):
        self.conn.send(msg)
        if not self.conn.poll(120):
            raise RuntimeError(f"emulator process did not answer {msg[0]}")
        return self.conn.recv()

    def start(self):
        return self._call("start")

    def reconnect(self, drop_after=None):
        return self._call("reconnect", drop_after)

    def wait_idle(self, timeout=30.0):
        return self._call("wait_idle", timeout)

    def state(self):
        return self._call("state")

    def stop(self):
        try:
            self._call("stop")
        finally:
            self.proc.join(5)
            if self.proc.is_alive():
                self.proc.kill()


def _serve(conn, handshake, units_per_mm, kw):
    speed = kw.pop("speed", EMU_SPEED_MM_S)
    emu = PlotterEmulator(256, handshake, units_per_mm, pen_down_mm_s=speed, pen_up_mm_s=speed, **kw)
    while True:
        cmd, *args = conn.recv()
        if cmd == "start":
            conn.send(emu.start())
        elif cmd == "reconnect":
            conn.send(emu.reconnect(*args))
        elif cmd == "wait_idle":
            conn.send(emu.wait_idle(*args))
        elif cmd == "state":
            conn.send({"segments": list(emu.segments), "error": emu.error, "max_fill": emu.max_fill, "after_xoff": emu.most_after_xoff, "pen_down": emu.state.down,
                       "bytes": emu.bytes_received,
                       "received": bytes(emu.received) if emu.received is not None else None})
        elif cmd == "stop":
            emu.stop()
            conn.send(True)
            return
