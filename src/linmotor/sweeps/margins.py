"""Stability margins as constraints of a tuning: the loop model of ``linmotor analyze`` of one
trial's parameters on one case, and the margin constraints over a trial's cases.

Each case is built from the sweep's base text and the case's overrides exactly as
:func:`linmotor.sweeps.runner.execute` builds it for the simulation, then
:func:`linmotor.analysis.loop_model` and :func:`linmotor.analysis.margins` give its margins.

The model is the controller's linear part (``Controller.linear_model``): PID-FF as it is;
DCARC and ARC with their physical-parameter estimates frozen at theta(0), the disturbance
estimate's adaptation as an integral and the robust gain at the operating point (the PID of
eqs (40)-(41)). A law the analysis cannot linearize is constrained on the linear part it
reduces to at its nominal parameters (:func:`linear_stand_in`): PADOB on the DOB of its first
phase (law (14) with the same Mn, Bn, K0, lambda and Q-filter; the period memory (17)-(18) is
left out). A controller with neither (a plugin without ``linear_model``) has no margins:
``status`` ``no_linear_part``, and the tuning goes on without margin constraints.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

#: the margin fields reported for a trial (and for its start), as ``linmotor analyze`` names them
FIELDS = ("closed_loop_stable", "crossover_hz", "phase_margin_deg", "gain_margin_db", "sensitivity_peak_db",
          "modulus_margin", "max_closed_loop_pole")


@dataclass(frozen=True)
class Limits:
    """The margin constraints; None switches one off. Closed-loop stability is always required."""

    min_phase_margin: float | None = 30.0     # deg
    min_gain_margin: float | None = 6.0       # dB
    max_sensitivity_db: float | None = 6.0    # dB

    def describe(self) -> str:
        parts = ["closed-loop stable"]
        if self.min_phase_margin is not None:
            parts.append(f"phase margin >= {self.min_phase_margin:g} deg")
        if self.min_gain_margin is not None:
            parts.append(f"gain margin >= {self.min_gain_margin:g} dB")
        if self.max_sensitivity_db is not None:
            parts.append(f"peak |S| <= {self.max_sensitivity_db:g} dB")
        return ", ".join(parts)


def linear_stand_in(controller):
    """(the controller whose linear part constrains ``controller`` when it has none of its own,
    a note), or (None, None): for a DOB-based law (PADOB) the DOB of its first phase with the same
    nominal model, gains and Q-filter."""
    from ..control.dob import DOBController, DOBLaw

    if isinstance(controller, DOBLaw):
        kw = {f.name: getattr(controller, f.name) for f in dataclasses.fields(DOBLaw)}
        return (DOBController(**kw, KI=0.0, name=controller.name),
                f"{controller.name}: margins of the DOB of its first phase (law (14), the same Mn, Bn, K0, "
                "lambda and Q-filter); the period memory (17)-(18) is left out")
    return None, None


def case_margins(task: dict) -> dict:
    """Margins of one task (a :meth:`linmotor.sweeps.tune.Problem.tasks` dict). Never raises:
    ``status`` is ``ok`` (with the :data:`FIELDS`), ``no_linear_part`` or ``failed`` (with ``message``)."""
    from .. import scenarios
    from ..analysis import NoLinearPart, loop_model, margins
    from .runner import base_file

    try:
        s = scenarios.load(base_file(task["base_text"]), task["overrides"], task.get("plugin_dir"))
        c, note = s.controller(task["controller"]), None
        try:
            model = loop_model(s.stage, c, s.options)
        except NoLinearPart:
            c, note = linear_stand_in(c)
            if c is None:
                return {"status": "no_linear_part", "message": f"controller {task['controller']!r} "
                        f"({type(s.controller(task['controller'])).__name__}) has no linear model"}
            model = loop_model(s.stage, c, s.options)
        m = margins(model)
    except Exception as exc:  # noqa: BLE001 - a failure is a result of the trial
        return {"status": "failed", "message": f"{type(exc).__name__}: {' '.join(str(exc).split())}"}
    out = {"status": "ok", **{k: m.get(k) for k in FIELDS}}
    if note:
        out["note"] = note
    return out


def worst(rows: list) -> dict:
    """The worst of several cases' margins: the smallest phase and gain margins and modulus margin,
    the largest sensitivity peak and closed-loop pole, stable only if every case is, the lowest
    crossover; ``cases`` their number."""
    def pick(key, fn):
        xs = [r[key] for r in rows if r.get(key) is not None]
        return fn(xs) if xs else None

    stable = all(r.get("closed_loop_stable") for r in rows)
    out = {"closed_loop_stable": stable,
           "crossover_hz": pick("crossover_hz", min),
           "phase_margin_deg": pick("phase_margin_deg", min),
           "gain_margin_db": pick("gain_margin_db", min),
           "sensitivity_peak_db": pick("sensitivity_peak_db", max) if stable else None,
           "modulus_margin": pick("modulus_margin", min) if stable else None,
           "max_closed_loop_pole": pick("max_closed_loop_pole", max),
           "cases": len(rows)}
    return out


def constraints(m: dict, limits: Limits) -> dict:
    """Constraint values of (worst-case) margins ``m``: <= 0 is met. Each is normalized by its limit
    (a violation of 3 deg of a 30 deg phase margin is 0.1; a limit below 1 counts as 1); a margin that does not exist (no gain
    or phase crossover) is met."""
    pole = m.get("max_closed_loop_pole")
    pole = math.inf if pole is None else float(pole)
    out = {"stable": (pole - 1.0) if m.get("closed_loop_stable") else max(pole, 1.0)}
    if limits.min_phase_margin is not None:
        pm = m.get("phase_margin_deg")
        out["phase_margin"] = -1.0 if pm is None else (limits.min_phase_margin - pm) / max(abs(limits.min_phase_margin), 1.0)
    if limits.min_gain_margin is not None:
        gm = m.get("gain_margin_db")
        out["gain_margin"] = -1.0 if gm is None else (limits.min_gain_margin - gm) / max(abs(limits.min_gain_margin), 1.0)
    if limits.max_sensitivity_db is not None:
        sp = m.get("sensitivity_peak_db")
        out["sensitivity"] = (1.0 if sp is None else
                              (sp - limits.max_sensitivity_db) / max(abs(limits.max_sensitivity_db), 1.0))
    return {k: (v if math.isfinite(v) else 1e6) for k, v in out.items()}


def summary(m: dict | None) -> dict | None:
    """The margin fields the tune output carries (``crossover_hz`` ... ``modulus_margin``)."""
    if m is None:
        return None
    return {k: m.get(k) for k in ("closed_loop_stable", "crossover_hz", "phase_margin_deg", "gain_margin_db",
                                  "sensitivity_peak_db", "modulus_margin")}
