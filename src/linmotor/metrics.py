"""Performance indexes (DCARC paper, Section V.B) and input measures.

All errors are computed in metres; the ``*_um`` keys of :func:`summary` are in micrometres.
The tracking error is ``e = x - y_d``: the true position of the mover against the desired
trajectory the controller tracks (what a reference interferometer would read). The measured
error ``e_meas = y - y_d`` is what the controller (and a user on a real machine, and the
papers' figures) sees: the ``e_meas_*`` keys.

A diverged run's last row holds the state the failing interval reached; its error may be
huge or non-finite, and a non-finite error makes e_max and L2 infinite (never NaN, never a
small number that hides the blow-up).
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
    """L2[e] = sqrt(1/T int e^2 dt): the RMS of the sampled error (inf if any sample is not finite)."""
    e = np.asarray(e, float)
    if not np.all(np.isfinite(e)):
        return math.inf
    with np.errstate(over="ignore"):
        return float(np.sqrt(np.mean(e * e)))


def e_max(e) -> float:
    """e_M = max |e| (inf if any sample is not finite)."""
    e = np.asarray(e, float)
    if not np.all(np.isfinite(e)):
        return math.inf
    return float(np.max(np.abs(e)))


def _finite(x) -> np.ndarray:
    """The finite samples of ``x`` (``x`` itself when all are: the same values, no copy)."""
    x = np.asarray(x, float)
    ok = np.isfinite(x)
    return x if ok.all() else x[ok]


def rms(x) -> float:
    """RMS of the finite samples (a diverged run's last row has no input)."""
    x = _finite(x)
    with np.errstate(over="ignore"):  # a diverged run's input may overflow its square: inf is the answer
        return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def peak(x) -> float:
    """max |x| over the finite samples."""
    x = _finite(x)
    return float(np.max(np.abs(x))) if x.size else 0.0


def saturated_fraction(u_cmd, u_max: float) -> float:
    """Fraction of samples whose commanded input exceeds the saturation level."""
    if math.isinf(u_max):
        return 0.0
    u = _finite(u_cmd)
    return float(np.mean(np.abs(u) > u_max)) if u.size else 0.0


def chattering_index(u) -> float:
    """RMS of the sample-to-sample input change over the RMS of the input.

    About ``omega * Ts`` for a smooth input of frequency omega (1e-3 for 5 rad/s at
    5 kHz); of order 1 for an input that switches from sample to sample.
    """
    u = _finite(u)
    if u.size < 2:
        return 0.0
    den = rms(u)
    return float(rms(np.diff(u)) / den) if den > 0 else 0.0


def _periods(t, period: float, t_end: float):
    n = int(math.floor(t_end / period + 1e-9))
    for i in range(n):
        m = (t >= i * period - 1e-12) & (t < (i + 1) * period - 1e-12)
        if np.any(m):
            yield m


def per_period_max(t, e, period: float, t_end: float) -> list[float]:
    """max |e| in each complete period [i P, (i+1) P) inside [0, t_end]."""
    return [e_max(e[m]) for m in _periods(t, period, t_end)]


def per_period_rms(t, e, period: float, t_end: float) -> list[float]:
    """L2[e] in each complete period [i P, (i+1) P) inside [0, t_end]."""
    return [l2(e[m]) for m in _periods(t, period, t_end)]


def window_metrics(t, e, u, t0: float, t1: float) -> dict:
    """e_max_um, e_rms_um and u_rms over [t0, t1]."""
    m = _in(t, t0, t1)
    return {"e_max_um": e_max(e[m]) * 1e6, "e_rms_um": l2(e[m]) * 1e6, "u_rms": rms(u[m])}


def _span(m):
    """A mask as the slice it selects when its samples are contiguous (the same elements, in the
    same order, without a copy), else the mask itself."""
    idx = np.flatnonzero(m)
    if idx.size and idx[-1] - idx[0] + 1 == idx.size:
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return m


def _selections(t, final_window, period, duration, windows) -> dict:
    """The samples each metric of :func:`summary` reads: the final window, each period, each
    named window (for one time grid, computed once per grid inside :func:`linmotor.shared.using`)."""
    f0, f1 = final_window
    out = {"final": _span(_in(t, f0, f1)), "periods": None, "windows": []}
    if period:
        out["periods"] = [_span(m) for m in _periods(t, period, duration)]
    for name, wins in windows:
        if not wins:
            continue
        m = np.zeros(t.shape, bool)
        for t0, t1 in wins:
            m |= (t >= t0) & (t <= t1)
        if np.any(m):
            out["windows"].append((name, _span(m)))
    return out


def summary(result) -> dict:
    """The standard metrics of a result (keys as in the command line's JSON records).

    ``e_*``: the true error x - y_d; ``e_meas_*``: the measured error y - y_d. ``u_peak`` is the
    peak commanded input.
    """
    from . import shared

    t = result.t
    u, uc = result.u, result.u_cmd
    duration = result.duration
    fw = tuple(float(x) for x in result.final_window)
    wins = tuple((name, tuple((float(a), float(b)) for a, b in w)) for name, w in result.windows.items())
    period = result.period
    # keyed by the grid's identity (kept alive in the value, so the identity is not reused meanwhile)
    sel = shared.get("metric-selections", (id(t), t.shape[0], fw, period, duration, wins),
                     lambda: (t, _selections(t, fw, period, duration, wins)))[1]
    errors = (("e", result.e), ("e_meas", result.e_meas))
    mf = sel["final"]
    out = {}
    for key, e in errors:
        out[f"{key}_max_um"] = e_max(e) * 1e6
        out[f"{key}_rms_um"] = l2(e) * 1e6
        out[f"{key}_final_um"] = e_max(e[mf]) * 1e6
        out[f"{key}_rms_final_um"] = l2(e[mf]) * 1e6
    out["u_rms"] = rms(u)
    out["u_peak"] = peak(uc)
    out["saturated_fraction"] = saturated_fraction(uc, result.info.u_max)
    out["chattering"] = chattering_index(u)
    out["duration_s"] = duration
    if period:
        for key, e in errors:
            out[f"{key}_max_per_period_um"] = [e_max(e[m]) * 1e6 for m in sel["periods"]]
            out[f"{key}_rms_per_period_um"] = [l2(e[m]) * 1e6 for m in sel["periods"]]
    e, em = errors[0][1], errors[1][1]
    for name, m in sel["windows"]:
        out[f"{name}_e_max_um"] = e_max(e[m]) * 1e6
        out[f"{name}_e_rms_um"] = l2(e[m]) * 1e6
        out[f"{name}_e_meas_max_um"] = e_max(em[m]) * 1e6
    return out
