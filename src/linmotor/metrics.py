"""Performance indexes (DCARC paper, Section V.B) and input measures.

All errors are computed in metres; the ``*_um`` keys of :func:`summary` are in micrometres.
The tracking error is ``e = x - y_d``: the true position of the mover against the desired
trajectory the controller tracks (what a reference interferometer would read).
"""

from __future__ import annotations

import math

import numpy as np


def _in(t, t0, t1):
    m = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    if not np.any(m):
        raise ValueError(f"window = ({t0!r}, {t1!r}) is invalid: accepted is a window containing samples")
    return m


def l2(e) -> float:
    """L2[e] = sqrt(1/T int e^2 dt): the RMS of the sampled error."""
    e = np.asarray(e, float)
    return float(np.sqrt(np.mean(e * e)))


def e_max(e) -> float:
    """e_M = max |e|."""
    return float(np.max(np.abs(e)))


def rms(x) -> float:
    return l2(x)


def saturated_fraction(u_cmd, u_max: float) -> float:
    """Fraction of samples whose commanded input exceeds the saturation level."""
    if math.isinf(u_max):
        return 0.0
    return float(np.mean(np.abs(np.asarray(u_cmd)) > u_max))


def chattering_index(u) -> float:
    """RMS of the sample-to-sample input change over the RMS of the input.

    About ``omega * Ts`` for a smooth input of frequency omega (1e-3 for 5 rad/s at
    5 kHz); of order 1 for an input that switches from sample to sample.
    """
    u = np.asarray(u, float)
    if u.size < 2:
        return 0.0
    den = rms(u)
    return float(rms(np.diff(u)) / den) if den > 0 else 0.0


def per_period_max(t, e, period: float, t_end: float) -> list[float]:
    """max |e| in each complete period [i P, (i+1) P) inside [0, t_end]."""
    out = []
    n = int(math.floor(t_end / period + 1e-9))
    for i in range(n):
        m = (t >= i * period - 1e-12) & (t < (i + 1) * period - 1e-12)
        if np.any(m):
            out.append(float(np.max(np.abs(e[m]))))
    return out


def window_metrics(t, e, u, t0: float, t1: float) -> dict:
    """e_max_um, e_rms_um and u_rms over [t0, t1]."""
    m = _in(t, t0, t1)
    return {"e_max_um": e_max(e[m]) * 1e6, "e_rms_um": l2(e[m]) * 1e6, "u_rms": rms(u[m])}


def summary(result) -> dict:
    """The standard metrics of a result (keys as in the command line's JSON records)."""
    t, e = result.t, result.e
    u, uc = result.u, result.u_cmd
    duration = result.duration
    f0, f1 = result.final_window
    mf = _in(t, f0, f1)
    out = {
        "e_max_um": e_max(e) * 1e6,
        "e_rms_um": l2(e) * 1e6,
        "e_final_um": e_max(e[mf]) * 1e6,
        "e_rms_final_um": l2(e[mf]) * 1e6,
        "u_rms": rms(u),
        "u_max": float(np.max(np.abs(uc))),
        "saturated_fraction": saturated_fraction(uc, result.meta.get("u_max", math.inf)),
        "chattering": chattering_index(u),
        "duration_s": duration,
    }
    if result.period:
        out["e_max_per_period_um"] = [x * 1e6 for x in per_period_max(t, e, result.period, duration)]
    for name, wins in result.windows.items():
        if not wins:
            continue
        m = np.zeros(t.shape, bool)
        for t0, t1 in wins:
            m |= (t >= t0) & (t <= t1)
        if np.any(m):
            out[f"{name}_e_max_um"] = e_max(e[m]) * 1e6
            out[f"{name}_e_rms_um"] = l2(e[m]) * 1e6
    return out
