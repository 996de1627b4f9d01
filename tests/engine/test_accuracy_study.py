"""The accuracy study's harness: a tiny sweep writes the CSV's columns and its error falls with spacing."""

import csv
import io

import numpy as np
import pytest

from bench import accuracy
from AppelWorkbench.engine.render import METHODS


def test_tiny_sweep_writes_columns_and_errors_fall_as_spacing_shrinks(tmp_path):
    if "points" not in METHODS:
        pytest.skip("no shading method has landed")
    out = tmp_path / "accuracy.csv"
    rows = accuracy.run(quick=True, out=io.StringIO(), studies=[accuracy.study_shadow_area], csv_path=str(out))
    with open(out) as fh:
        reader = csv.DictReader(fh)
        assert reader.fieldnames == accuracy.COLUMNS
        back = list(reader)
    assert len(back) == len(rows) > 0
    for method in accuracy.SHADING:
        sel = sorted((r for r in rows if r["method"] == method and r["scene"] == "box_on_plate"),
                     key=lambda r: -r["value"])
        err = np.array([r["error"] for r in sel])
        spacing = np.array([r["value"] for r in sel])
        assert len(err) >= 4
        # A monotone trend: the finest spacing beats the coarsest, and a log-log fit falls.
        assert err[-1] < err[0]
        slope = np.polyfit(np.log(spacing), np.log(np.maximum(err, 1e-12)), 1)[0]
        assert slope > 0.5, (method, err)
        if method == "cutting-planes":
            # Exact intervals along rows: the error falls at every halving of the row pitch.
            assert np.all(np.diff(err) < 0), err


def test_pareto_front_keeps_only_undominated_points():
    pts = [(1.0, 0.1), (2.0, 0.05), (3.0, 0.2), (0.5, 0.5), (2.0, 0.05)]
    front = accuracy.pareto(pts)
    assert 2 not in front and {0, 3} <= set(front)


def test_analytic_box_shadow_area_matches_hand_computation():
    scene, camera, lights, faces, exact = accuracy.box_on_plate_case()
    l = np.asarray(lights[0].direction)
    dx, dy = l[0] / l[2], l[1] / l[2]
    # The unit box's shadow hexagon minus its footprint: two parallelograms of the top edges' sweep.
    assert exact == pytest.approx(dx + dy, rel=1e-12)
