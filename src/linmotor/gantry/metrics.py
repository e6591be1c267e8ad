"""The measures of a gantry run: the contour error and each axis's own.

The contour error eps_c is the signed normal distance of the true tool position (x_X, x_Y) from the
desired path (:meth:`linmotor.gantry.path.Path.contour`: exact for circles and polylines), at every
sample instant. A record holds

* ``contour_max_um``, ``contour_rms_um``: max |eps_c| and its RMS over the run;
* ``contour_max_steady_um``, ``contour_rms_steady_um``: the same after the path's start ramp
  (``Path.steady_from``; the whole run of a path without one, such as sharp corners; None for a run that
  ends inside the ramp);
* ``contour_max_per_rev_um``, ``contour_rms_per_rev_um``: per full lap of a closed path, laps counted
  from the end of the start ramp;
* ``contour_corner_max_um``: max |eps_c| where the desired point is within ``CORNER_RADIUS`` of a
  sharp corner (paths with corners);
* ``sync_max_um``, ``sync_rms_um`` of a dual-drive gantry: max |y2 - y1| and its RMS (true positions);
* per axis ``x_e_max_um``, ``x_e_rms_um``, ``x_u_rms``, ``x_u_peak``, ``x_saturated_fraction`` (and
  ``y_...``, or ``y1_...`` and ``y2_...``): the axis's true tracking error x - y_d and its input, as a one-axis record has them;
* ``scenario``, ``controller``, ``duration_s``, ``sim_wall_s``, ``u_unit`` and ``warnings`` (each
  axis's, prefixed with its name).
"""

from __future__ import annotations

import numpy as np

from ..metrics import e_max, l2, peak, rms, saturated_fraction
from ..sim.run_info import input_unit

#: the desired point within this distance of a sharp corner counts as at the corner [m]
CORNER_RADIUS = 2e-3

#: the columns of the gantry's summary table
TABLE_COLUMNS = ("scenario", "controller", "contour_max_um", "contour_rms_um", "contour_max_steady_um",
                 "contour_rms_steady_um", "contour_corner_max_um", "x_e_max_um", "x_e_rms_um", "y_e_max_um",
                 "y_e_rms_um", "y1_e_rms_um", "y2_e_rms_um", "sync_max_um", "sync_rms_um", "x_u_peak", "y_u_peak",
                 "y1_u_peak", "y2_u_peak", "duration_s")


def laps(t: np.ndarray, t0: float, lap: float | None, t_end: float) -> list:
    """The full laps [t0 + i lap, t0 + (i + 1) lap] inside [t0, t_end]."""
    if lap is None:
        return []
    out, i = [], 0
    while t0 + (i + 1) * lap <= t_end + 1e-12:
        out.append((t0 + i * lap, t0 + (i + 1) * lap))
        i += 1
    return out


def record(res, scenario: str | None = None) -> dict:
    """The flat record of a :class:`~linmotor.gantry.sim.GantryResult` (fields: the module's text)."""
    t = res.t
    eps, _ = res.contour()
    path = res.path
    rec = {"scenario": scenario or res.scenario, "controller": res.controller,
           "contour_max_um": e_max(eps) * 1e6, "contour_rms_um": l2(eps) * 1e6}
    steady = t >= path.steady_from - 1e-12
    # a run that ends inside the start ramp has no steady part: null, as the corner maximum of a path without corners
    rec["contour_max_steady_um"] = e_max(eps[steady]) * 1e6 if np.any(steady) else None
    rec["contour_rms_steady_um"] = l2(eps[steady]) * 1e6 if np.any(steady) else None
    per = laps(t, path.steady_from, path.lap, float(t[-1]) + float(t[1] - t[0]))
    rec["contour_max_per_rev_um"] = [e_max(eps[(t >= a - 1e-12) & (t < b - 1e-12)]) * 1e6 for a, b in per]
    rec["contour_rms_per_rev_um"] = [l2(eps[(t >= a - 1e-12) & (t < b - 1e-12)]) * 1e6 for a, b in per]
    corners = path.corner_points()
    if len(corners):
        rx, ry = res.desired()
        near = np.zeros(t.shape, bool)
        for cx, cy in corners:
            near |= np.hypot(rx - cx, ry - cy) <= CORNER_RADIUS
        rec["contour_corner_max_um"] = e_max(eps[near]) * 1e6 if np.any(near) else None
    warnings = []
    for a, r in res.axes.items():
        k = a.lower()
        rec[f"{k}_e_max_um"] = e_max(r.e) * 1e6
        rec[f"{k}_e_rms_um"] = l2(r.e) * 1e6
        rec[f"{k}_u_rms"] = rms(r.u)
        rec[f"{k}_u_peak"] = peak(r.u_cmd)
        rec[f"{k}_saturated_fraction"] = saturated_fraction(r.u_cmd, r.info.u_max)
        warnings += [f"{a}: {w}" for w in r.info.warnings]
    if "Y1" in res.axes:  # a dual-drive gantry: the two Y drives' difference (the beam's yaw times L)
        d = res.axes["Y2"].x - res.axes["Y1"].x
        rec["sync_max_um"] = e_max(d) * 1e6
        rec["sync_rms_um"] = l2(d) * 1e6
    rec["duration_s"] = float(res.axes["X"].duration)
    rec["sim_wall_s"] = float(res.wall_s)
    rec["u_unit"] = input_unit(float(res.axes["X"].info.kf))
    rec["warnings"] = warnings
    return rec


def table_text(records: list) -> str:
    """The gantry records as a fixed-width table (the contour columns, then each axis's)."""
    import math

    if not records:
        return "(no runs)"
    cols = [c for c in TABLE_COLUMNS if any(r.get(c) is not None for r in records)]
    if any(r.get("status", "ok") != "ok" for r in records):
        cols.append("status")

    def cell(v):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "-"
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    rows = [[cell(r.get(c)) for c in cols] for r in records]
    w = [max(len(c), *(len(row[j]) for row in rows)) for j, c in enumerate(cols)]
    left = [c == "status" or isinstance(records[0].get(c), str) for c in cols]

    def line(cells):
        return "  ".join(f"{x:<{n}}" if lt else f"{x:>{n}}" for x, n, lt in zip(cells, w, left)).rstrip()

    notes = [f"warning: {r['scenario']} {r['controller']}: {x}" for r in records for x in r.get("warnings", [])]
    return "\n".join([line(cols), *(line(r) for r in rows), *notes])
