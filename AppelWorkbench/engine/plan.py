"""The effect planner: decides, per scene and per light, which effects to simulate, and says why.

`plan_effects(scene, camera, lights, settings) -> Plan` runs every row of the table in
engine/effects.py on the scene's cheap facts (engine/facts.py), before any ray is cast, then applies
the user's overrides (RenderSettings.force / .skip: "name" for every light or "name:i" for light i).
Methods ask `ctx.effect_on(name, light)`, which asks `Plan.enabled(name, light)`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from .effects import BY_NAME, EFFECT_NAMES, EFFECTS, METHOD_CANDIDATES, method_cost
from .errors import InputError
from .facts import SceneFacts

AUTO = "auto"   # RenderSettings.method: let the planner choose the shading method


@dataclass(frozen=True)
class Decision:
    name: str
    light: int | None
    enabled: bool
    reason: str
    cost_s: float
    override: str | None = None     # "force" or "skip" when the user overrode the planner
    planned: bool = True            # what the planner alone decided

    def to_json(self):
        return {"name": self.name, "light": self.light, "enabled": self.enabled, "reason": self.reason,
                "cost_s": round(float(self.cost_s), 6)}


@dataclass
class Plan:
    """The decisions of one render: one per effect (and per light for per-light effects)."""

    decisions: list
    method: str
    method_reason: str
    method_costs: dict
    notes: list = field(default_factory=list)
    facts: object = None
    time_s: float = 0.0

    def decision(self, name, light=None):
        if name not in BY_NAME:
            raise KeyError(f"unknown effect {name!r}; the effects are {', '.join(EFFECT_NAMES)}")
        rows = [d for d in self.decisions if d.name == name]
        if not BY_NAME[name].per_light or light is None:
            return rows
        return [d for d in rows if d.light == light]

    def enabled(self, name, light=None):
        """True when the effect is simulated (for light `light`; for a per-light effect asked without a
        light: when it is on for any light). An effect the table does not know is on (methods may ask
        about effects newer than this planner)."""
        if name not in BY_NAME:
            return True
        rows = self.decision(name, light)
        if not rows:
            return True     # a light index beyond the planned lights: nothing was decided, so simulate
        return any(d.enabled for d in rows)

    @property
    def dropped_lights(self):
        return sorted(d.light for d in self.decisions if d.name == "extra_lights" and not d.enabled)

    def skipped(self):
        return [d for d in self.decisions if not d.enabled]

    def estimated_saving_s(self):
        return sum(d.cost_s for d in self.decisions if not d.enabled)

    def to_json(self):
        """The stable JSON form (docs/effects.md)."""
        return {
            "effects": [d.to_json() for d in self.decisions],
            "method": self.method,
            "method_reason": self.method_reason,
            "method_cost_s": {k: round(float(v), 6) for k, v in self.method_costs.items()},
            "notes": list(self.notes),
        }

    def summary_lines(self):
        """Human-readable lines: the method, then one line per decision (on/off, cost, reason)."""
        out = [f"method: {self.method} ({self.method_reason})"]
        for d in self.decisions:
            who = d.name if d.light is None else f"{d.name}[{d.light}]"
            state = "on " if d.enabled else "off"
            tag = f" [{d.override}]" if d.override else ""
            out.append(f"  {state} {who:<20} {d.cost_s:9.4f} s  {d.reason}{tag}")
        saved = self.estimated_saving_s()
        out.append(f"  estimated saving from skips: {saved:.4f} s")
        out.extend(f"  note: {n}" for n in self.notes)
        return out


def parse_overrides(items, flag):
    """["cast_shadows", "falloff:1"] -> {(name, light or None)}; InputError naming the bad item."""
    out = set()
    for item in items or ():
        name, _, idx = str(item).partition(":")
        name = name.strip().replace("-", "_")
        if name not in BY_NAME:
            raise InputError(f"unknown effect {item!r} in {flag}; use one of: {', '.join(EFFECT_NAMES)}")
        light = None
        if idx:
            if not BY_NAME[name].per_light:
                raise InputError(f"{flag} {item}: {name} is not a per-light effect; give it without ':N'")
            try:
                light = int(idx)
            except ValueError:
                raise InputError(f"{flag} {item}: the light index after ':' must be an integer") from None
        out.add((name, light))
    return out


def _matches(overrides, name, light):
    return (name, None) in overrides or (name, light) in overrides


def choose_method(facts: SceneFacts, requested):
    """(method, reason, {candidate: cost_s}): the requested method, or with "auto" the cheaper shading
    method by the cost model among those installed."""
    from .render import METHODS
    costs = {m: method_cost(facts, m) for m in METHOD_CANDIDATES}
    if requested != AUTO:
        return requested, "requested", costs
    available = {m: c for m, c in costs.items() if m in METHODS}
    if not available:
        return "wireframe", "no shading method is installed", costs
    best = min(available, key=available.get)
    others = ", ".join(f"{m} {c:.3g} s" for m, c in available.items() if m != best)
    return best, f"cheapest by the cost model: {available[best]:.3g} s" + (f" against {others}" if others else ""), costs


def plan_effects(scene, camera, lights, settings) -> Plan:
    """Decide every effect of the table for this scene, camera, lights and settings (no ray cast)."""
    t0 = time.perf_counter()
    lights = list(lights)
    force = parse_overrides(settings.force, "--force")
    skip = parse_overrides(settings.skip, "--skip")
    both = sorted({n for n, _ in force} & {n for n, _ in skip})
    if both:
        raise InputError(f"{both[0]} is both forced and skipped; give it to only one of --force and --skip")
    for name, light in force | skip:
        if light is not None and not (0 <= light < len(lights)):
            raise InputError(f"{name}:{light}: there is no light {light} (lights are 0..{len(lights) - 1})")
    probe = SceneFacts(scene, camera, lights, settings, method=settings.method)
    method, method_reason, costs = choose_method(probe, settings.method)
    facts = probe if method == settings.method else SceneFacts(scene, camera, lights, settings, method)
    notes = []

    def decide(eff, light):
        v = eff.need(facts, light)
        cost = float(eff.cost(facts, light)) if v.applicable else 0.0
        enabled, override, reason = v.needed, None, v.reason
        if _matches(skip, eff.name, light):
            override, enabled = "skip", False
            if v.needed:
                reason = f"skipped by --skip (the planner would keep it: {v.reason})"
        elif _matches(force, eff.name, light) and not v.needed:
            if v.applicable:
                override, enabled = "force", True
                reason = f"forced by --force (the planner would skip it: {v.reason})"
            else:
                notes.append(f"--force {eff.name} has no effect: {v.reason}")
        return Decision(eff.name, light, enabled, reason, cost, override, v.needed), v

    # Lights first: every other per-light row of a dropped light is off, and the shares of eq. 3-4
    # (hence the falloff bounds) are over the kept lights.
    light_rows, off = {}, set()
    for light in range(len(lights)):
        d, v = decide(BY_NAME["extra_lights"], light)
        light_rows[light] = d
        if not d.enabled and v.applicable:
            off.add(light)
            notes.append(f"light {light} dropped: {d.reason}")
    if lights and len(off) == len(lights):
        raise InputError("every light would be dropped; keep at least one (remove a --skip extra_lights)")
    facts.off_lights = frozenset(off)
    decisions = []
    for eff in EFFECTS:
        for light in (range(len(lights)) if eff.per_light else [None]):
            decisions.append(light_rows[light] if eff.name == "extra_lights" else decide(eff, light)[0])
    return Plan(decisions, method, method_reason, costs, notes, facts, time.perf_counter() - t0)
