"""Turns the accuracy study's rows into plots, presets and docs/accuracy.md (regenerated, never by hand)."""

from __future__ import annotations

import json
import os
from collections import defaultdict

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results")
DOC = os.path.join(ROOT, "docs", "accuracy.md")
PRESETS = os.path.join(ROOT, "resources", "presets.json")

# Stated error bounds for the presets: relative error of the visible shadow area on the study's
# box-on-plate sheet (a shadow about 24 mm across on paper).
PRESET_BOUNDS = {"draft": 0.02, "normal": 0.005, "fine": 0.001}
PRINT_SPACING_MM = 25.4 / 70.0     # Appel: at least seventy dots to the inch for tonal fusion
PLOTTER_PEN_MM = 0.3               # a typical fibre-tip plotter pen


def _plot(rows, study, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from bench.accuracy import pareto
    # Errors at rounding level (a spot lattice that happens to count an axis-aligned polygon exactly)
    # are left off the log plot; the table keeps them.
    sel = [r for r in rows if r["study"] == study and np.isfinite(float(r["error"])) and float(r["error"]) > 1e-12]
    if not sel:
        return False
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    groups = defaultdict(list)
    for r in sel:
        groups[(r["method"], r["scene"])].append(r)
    for (method, scene), rs in sorted(groups.items()):
        rs = sorted(rs, key=lambda r: float(r["time_s"]))
        t = [float(r["time_s"]) for r in rs]
        e = [float(r["error"]) for r in rs]
        ax.loglog(t, e, "o-", label=f"{method} / {scene}")
        for r, ti, ei in zip(rs, t, e):
            ax.annotate(f"{r['value']}", (ti, ei), fontsize=6, xytext=(2, 2), textcoords="offset points")
    pts = [(float(r["time_s"]), float(r["error"])) for r in sel]
    front = pareto(pts)
    fr = sorted(pts[i] for i in front)
    ax.loglog([p[0] for p in fr], [p[1] for p in fr], "k--", lw=0.8, label="Pareto front")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"error ({sel[0]['error_unit']})")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True


def _slope(x, y):
    x, y = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    if len(x) < 2:
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def presets(rows):
    """Per stated bound: the coarsest spacing at which EVERY shading method meets it on the box-on-plate
    sheet (so the preset is safe whichever method runs), and the fastest method there."""
    sel = [r for r in rows if r["study"] == "shadow_area" and r["scene"] == "box_on_plate"]
    by_spacing = defaultdict(list)
    for r in sel:
        by_spacing[float(r["value"])].append(r)
    out = {}
    for name, bound in PRESET_BOUNDS.items():
        ok = [sp for sp, rs in by_spacing.items() if all(float(r["error"]) <= bound for r in rs)]
        if not ok:
            continue
        sp = max(ok)
        best = min(by_spacing[sp], key=lambda r: float(r["time_s"]))
        worst = max(float(r["error"]) for r in by_spacing[sp])
        out[name] = {"method": best["method"], "spacing_mm": sp, "stated_error": bound,
                     "measured_error": worst, "time_s": float(best["time_s"])}
    if "normal" in out:
        out["plotter"] = dict(out["normal"], spacing_mm=round(max(out["normal"]["spacing_mm"], 6 * PLOTTER_PEN_MM), 4),
                              note=f"spacing at least 6 pen widths ({PLOTTER_PEN_MM} mm pen) so tone levels stay apart")
    if "fine" in out and out["fine"]["spacing_mm"] >= PRINT_SPACING_MM:
        # Finer than "fine": its bound holds a fortiori (errors measured at the fine spacing).
        out["print"] = dict(out["fine"], spacing_mm=round(PRINT_SPACING_MM, 4),
                            note="70 symbols per inch, Appel's figure for tonal fusion; finer than fine")
    return out


def sqrt_claim(rows):
    """Fit time ~ resolution^k for both methods on the same sheets; the paper says t_cp ~ sqrt(t_pp)."""
    sel = [r for r in rows if r["study"] == "shadow_area" and r["scene"] == "box_on_plate"]
    by = defaultdict(dict)
    for r in sel:
        by[r["method"]][float(r["value"])] = float(r["time_s"])
    if "points" not in by or "cutting-planes" not in by:
        return None
    common = sorted(set(by["points"]) & set(by["cutting-planes"]))
    if len(common) < 3:
        return None
    res = [1.0 / s for s in common]
    tp = [by["points"][s] for s in common]
    tc = [by["cutting-planes"][s] for s in common]
    return {"spacings_mm": common, "slope_points": _slope(res, tp), "slope_cutting_planes": _slope(res, tc),
            "exponent_cp_vs_pp": _slope(tp, tc), "t_points": tp, "t_cutting": tc}


def write_report(rows, quick=False):
    os.makedirs(RESULTS, exist_ok=True)
    from AppelWorkbench.output.atomic import atomic_write
    plots = []
    for study, title in (("shadow_area", "Shadow-area error against time (box on plate, Fig. 14 opening)"),
                         ("real_models", "Lit/shadow area error on real models (reference: fine cutting planes)"),
                         ("visible_lines", "Visible-line error against OpenCASCADE as the tessellation refines"),
                         ("shadow_outline", "Shadow-outline Hausdorff error against time (segment length)"),
                         ("tone", "Tone reproduction error against time"),
                         ("tessellation", "Tessellation area error against time (deflection)")):
        path = os.path.join(RESULTS, f"accuracy_{study}.png")
        if _plot(rows, study, path, title):
            plots.append((study, os.path.relpath(path, os.path.dirname(DOC))))
    pre = presets(rows)
    atomic_write(PRESETS, json.dumps(pre, indent=2, sort_keys=True) + "\n")
    claim = sqrt_claim(rows)
    atomic_write(os.path.join(RESULTS, "accuracy_summary.json"),
                 json.dumps({"quick": quick, "presets": pre, "sqrt_claim": claim}, indent=2) + "\n")
    lines = ["# Accuracy against time", "",
             "Generated by `bin/appel bench accuracy" + (" --quick`" if quick else "`") +
             " from `bench/results/accuracy.csv`; do not edit by hand.", "",
             "Each error is measured against a reference that does not depend on the parameter swept: the",
             "analytic shadow polygon of a unit box on a plate under a distant light, the analytic lit patch",
             "of light through an opening (Fig. 14), the exact shadow outline, the B-rep's exact area.",
             "Times are the method's own time in one process on a shared 2-core machine (noisy; compare",
             "within a table). Memory is the peak of Python/numpy allocations (tracemalloc); the C++ core's",
             "own allocations are not included.", ""]
    for study, rel in plots:
        lines += [f"![{study}]({rel})", ""]
    lines += ["## Results", "", "| study | scene | method | parameter | value | error | unit | time (s) | memory (MB) |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['study']} | {r['scene']} | {r['method']} | {r['parameter']} | {r['value']} | "
                     f"{float(r['error']):.3g} | {r['error_unit']} | {float(r['time_s']):.3g} | "
                     f"{float(r['memory_mb']):.1f} |")
    lines += ["", "## Presets", "",
              "Each preset is the coarsest spacing at which every shading method meets the stated error of the",
              "visible shadow area on the box-on-plate sheet (a shadow about 24 mm across on paper), with the",
              "fastest method there (`resources/presets.json`, read by `--preset` and by a ShadedView's Accuracy). Measured error: the worst",
              "method's at that spacing.", "",
              "| preset | method | spacing (mm) | stated error | measured error | time (s) | note |", "|---|---|---|---|---|---|---|"]
    for name, p in pre.items():
        lines.append(f"| {name} | {p['method']} | {p['spacing_mm']} | {p['stated_error']} | "
                     f"{p['measured_error']:.3g} | {p['time_s']:.3g} | {p.get('note', '')} |")
    lines += ["", "## The paper's square-root claim", ""]
    if claim is None:
        lines.append("Not measured: both point-by-point and cutting planes must be available in the same run.")
    else:
        k = claim["exponent_cp_vs_pp"]
        verdict = ("borne out" if k <= 0.6 else "not borne out") + f": t_cutting ~ t_points^{k:.2f}"
        lines += [
            "Appel: \"for comparable resolution the calculation time for shading by cutting planes is slightly",
            "less than the square root of the time for shading by point by point methods\".", "",
            f"- time against linear resolution: points slope {claim['slope_points']:.2f}, cutting planes slope "
            f"{claim['slope_cutting_planes']:.2f} (the claim implies about 2 and 1);",
            f"- fitted exponent of cutting-plane time against point-by-point time: {k:.2f} (the claim: about 0.5).", "",
            f"Verdict on these measurements: **{verdict}**. At small sizes fixed costs (setup, Python)",
            "dominate both methods and flatten the slopes; the full run's finer spacings weigh more."]
    atomic_write(DOC, "\n".join(lines) + "\n")
    return DOC
