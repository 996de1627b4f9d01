"""Show which effects a render would simulate, and why: on/off, the reason and the estimated cost."""

from __future__ import annotations

import json

from .render import add_model_arguments, settings_from_args


def add_arguments(p):
    add_model_arguments(p)
    p.add_argument("--json", action="store_true", help="print the plan as JSON (docs/effects.md)")


def plan_for_args(args):
    """(Plan, Job): the plan of the render the same options would run (no ray is cast)."""
    from ..app.inputs import load_input
    from ..app.job import default_lights, job_from_settings, make_camera
    from ..engine.plan import plan_effects

    job = job_from_settings(settings_from_args(args))
    loaded = load_input(job.input, job.objects, job.tessellation)
    camera = make_camera(job, loaded.scene, loaded.camera)
    lights = job.lights or loaded.lights or default_lights(camera)
    return plan_effects(loaded.scene, camera, lights, job.settings), job


def main(args):
    plan, _ = plan_for_args(args)
    if args.json:
        print(json.dumps(plan.to_json(), indent=1))
    else:
        print("\n".join(plan.summary_lines()))
    return 0
