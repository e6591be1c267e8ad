"""The designed loop measured on the loop model as simulated: crossover, margins, sensitivity peak."""

from __future__ import annotations

__all__ = ["loop_check"]


def loop_check(design, stage, options, velocity: float | None = None) -> dict:
    """Margins (:func:`linmotor.analysis.margins`) of ``design`` on ``stage`` run with ``options``
    (a :class:`linmotor.SimOptions`), linearized at ``velocity`` (default: the analysis's), with
    ``crossover_error`` = crossover / requested bandwidth - 1 and ``model_of`` (the controller
    whose linear part was analysed: PADOB's is the DOB of its first phase)."""
    from ..analysis import margins
    from ..analysis.model import loop_model
    from ..analysis.operating import DEFAULT_VELOCITY

    v = DEFAULT_VELOCITY if velocity is None else velocity
    c = design.loop_controller()
    m = margins(loop_model(stage, c, options, velocity=v))
    keys = ("closed_loop_stable", "crossover_hz", "phase_margin_deg", "gain_margin_db", "gain_margin_hz",
            "sensitivity_peak_db", "modulus_margin")
    out = {k: m.get(k) for k in keys}
    cx = out["crossover_hz"]
    out["crossover_error"] = None if cx is None else cx / design.bandwidth_hz - 1.0
    out["operating_velocity"] = v
    out["model_of"] = c.name
    return out
