"""The HPGL options shared by `render` and `demo`: file, device, paper, pen map, rotation, placement, speeds."""

from __future__ import annotations

KEYS = ("hpgl", "device", "paper", "pen", "rotate", "place", "pen_speed", "two_opt", "solid_hidden", "two_stroke_plus", "absolute")


def add_hpgl_arguments(p):
    g = p.add_argument_group("plotter (HPGL)")
    g.add_argument("--hpgl", metavar="FILE", help="also write HPGL for a pen plotter (optimized pen paths)")
    g.add_argument("--device", metavar="NAME", help="plotter profile name or .toml path (default hp7475a)")
    g.add_argument("--paper", help="paper of the profile (A4, A3, A, B; default: the profile's)")
    g.add_argument("--pen", action="append", metavar="LAYER=PEN",
                   help="pen of a layer (outline, hidden, hidden2, shadow_outline, tone, tone.N, or *); "
                        "repeatable; 0 leaves the layer out; default pen 1")
    g.add_argument("--pen-speed", action="append", metavar="PEN=CM_S", help="VS speed of a pen; repeatable")
    g.add_argument("--rotate", type=int, choices=(0, 90, 180, 270), help="turn the drawing on the paper (degrees)")
    g.add_argument("--place", choices=("center", "origin"), help="centre the page on the paper (default) or put "
                   "its corner on the plotter's origin")
    g.add_argument("--solid-hidden", action="store_true", default=None,
                   help="plot hidden lines solid (default: dashed as on the page; e.g. with their own --pen)")
    g.add_argument("--two-stroke-plus", action="store_true", default=None,
                   help="draw each plus sign as two strokes, a pen lift per arm (default: one stroke that goes "
                        "out and back along the vertical arm: half the lifts)")
    g.add_argument("--absolute", action="store_true", default=None,
                   help="absolute coordinates throughout (default: one absolute move per pen, then PR relative "
                        "moves: the demo sheet 45 %% fewer bytes on a slow serial line)")
    g.add_argument("--two-opt", type=int, metavar="PASSES", help="2-opt/Or-opt passes after nearest neighbour (default 1, skipped above 100,000 "
                   "strokes unless given)")
