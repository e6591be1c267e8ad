"""What single precision changes: a run of the float32 C module beside the double run."""

from __future__ import annotations

import numpy as np

from .. import metrics
from ..sim.engine import SimulationDiverged
from ..sim.run_info import input_unit
from .runtime import Runtime
from .sil import run_c

__all__ = ["FIELDS", "precision_change"]

#: the fields of :func:`precision_change` (lengths in um, inputs in the run's input unit)
FIELDS = ("controller", "L2_um", "L2_float32_um", "dL2_um", "eM_um", "eM_float32_um", "deM_um", "du_max",
          "du_rms", "du_replay_max", "u_unit", "status")


def precision_change(scenario, controller: str, duration: float | None = None, double=None,
                     float32=None) -> dict:
    """L2[e] and e_M of the double run (numba's, or ``double``, a Result of it) and of the float32
    C run (or ``float32``, a Result of it), their changes (float32 - double), the largest and the RMS change of the commanded input.
    ``du_replay_max``: the largest change of the input when the float32 step is fed the double run's
    own measured positions (the arithmetic's share alone: in closed loop a difference of one encoder
    count at one sample changes the trajectory from there on). A float32 run that diverges gives inf
    changes and its status."""
    d = duration or scenario.duration
    a = double if double is not None else scenario.run(controller, d)
    status = "ok"
    if float32 is not None:
        b = float32
        status = float32.info.status
    else:
        try:
            b = run_c(scenario, controller, d, "float32")
        except SimulationDiverged as exc:
            b, status = exc.result, str(exc)
    ea, eb = a.e, b.e
    n = min(ea.size, eb.size)
    du = b.u_cmd[:n] - a.u_cmd[:n]
    finite = status == "ok" and np.all(np.isfinite(du))
    out = {"controller": a.controller, "L2_um": metrics.l2(ea) * 1e6, "L2_float32_um": metrics.l2(eb) * 1e6,
           "eM_um": metrics.e_max(ea) * 1e6, "eM_float32_um": metrics.e_max(eb) * 1e6,
           "du_max": float(np.max(np.abs(du))) if finite else float("inf"),
           "du_rms": float(np.sqrt(np.mean(du * du))) if finite else float("inf"),
           "u_unit": input_unit(a.info.kf), "status": status}
    rt = Runtime(scenario, controller, d, "float32")
    ur = np.empty(a.y.size)
    for k in range(a.y.size):
        rt.step(float(a.y[k]), k * rt.Ts)
        ur[k] = rt.u_cmd
    out["du_replay_max"] = float(np.max(np.abs(ur - a.u_cmd)))
    out["dL2_um"] = out["L2_float32_um"] - out["L2_um"]
    out["deM_um"] = out["eM_float32_um"] - out["eM_um"]
    return {k: out[k] for k in FIELDS}
