"""A ShadedView reports the effect plan of its last render in its Notes (as bin/appel plan prints it)."""

import FreeCAD
import Part
import pytest
from FreeCAD import Vector as V

from AppelWorkbench.app import features
from AppelWorkbench.engine.render import METHODS
from AppelWorkbench.engine.scene import Camera, Light


@pytest.mark.skipif("points" not in METHODS, reason="needs the points method")
def test_shaded_view_notes_carry_the_plan_with_a_reason_per_effect():
    doc = FreeCAD.newDocument("PlanNotes")
    try:
        box = doc.addObject("Part::Feature", "Box")
        box.Shape = Part.makeBox(40, 30, 20)
        view = features.make_shaded_view([box], camera=Camera.orthographic((1, -1, 1)),
                                         lights=[Light(direction=(-0.4, -0.9, 1.4))], method="points")
        doc.recompute()
        notes = list(view.Notes)
        assert any(n.startswith("method: points") for n in notes), notes
        # A single convex box: no cast shadow can fall, and the plan says so with its reason.
        line = next(n for n in notes if "cast_shadows" in n)
        assert line.strip().startswith("off") and len(line.split("s  ", 1)[1]) > 10, line
    finally:
        FreeCAD.closeDocument(doc.Name)
