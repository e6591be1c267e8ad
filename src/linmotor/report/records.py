"""Metrics records: one per (scenario, controller), the fields of the JSON output; their summary
table as text (the table ``linmotor run`` and ``reproduce`` print)."""

from __future__ import annotations

import math

from ..sim import Result
from ..sim.run_info import input_unit

#: the columns of the metrics tables (command line and reports)
TABLE_COLUMNS = ("scenario", "controller", "e_max_um", "e_rms_um", "e_final_um", "e_rms_final_um",
                 "e_meas_max_um", "e_meas_rms_um", "u_rms", "u_peak", "saturated_fraction", "duration_s")


def record(result: Result, scenario: str | None = None) -> dict:
    """A flat record of a run: scenario, controller, the standard metrics and windowed metrics.

    Fields: scenario, controller, e_max_um, e_rms_um, e_final_um, e_rms_final_um (true error
    x - y_d), e_meas_max_um, e_meas_rms_um, e_meas_final_um, e_meas_rms_final_um (measured
    error y - y_d), e_max_per_period_um and e_rms_per_period_um (and their e_meas_ twins) for
    periodic references, u_rms, u_peak, u_unit,
    saturated_fraction, chattering, duration_s, sim_wall_s, ``<window>_e_max_um`` /
    ``<window>_e_rms_um`` / ``<window>_e_meas_max_um``, and ``warnings``: where the numbers may
    mislead (``Result.info.warnings``, :mod:`linmotor.sim.run_warnings`; an empty list for none).
    """
    m = result.metrics()
    rec = {"scenario": scenario or result.info.scenario, "controller": result.controller}
    rec.update(m)
    for key in ("e_max_per_period_um", "e_rms_per_period_um", "e_meas_max_per_period_um",
                "e_meas_rms_per_period_um"):
        rec.setdefault(key, [])
    rec["u_unit"] = input_unit(float(result.info.kf))
    rec["sim_wall_s"] = float(result.info.sim_wall_s)
    rec["warnings"] = list(result.info.warnings)
    return rec


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def table_text(records: list) -> str:
    """The summary table of records as fixed-width text: the :data:`TABLE_COLUMNS`, then every
    windowed maximum (``<window>_e_max_um``), then ``status`` when a run did not end ``ok``, then
    ``warnings`` (their topics) when a run has any, each warning in full below the table
    (numbers right-aligned with 4 significant digits, text left-aligned, ``-`` for a missing value)."""
    from ..sim.run_warnings import topics

    if not records:
        return "(no runs)"
    cols = list(TABLE_COLUMNS)
    for r in records:  # windowed maxima (e.g. constant_speed_e_max_um) after the standard columns
        cols += [k for k in r if k.endswith("_e_max_um") and k not in cols]
    if any(r.get("status", "ok") != "ok" for r in records):
        cols.append("status")
    warned = [r for r in records if r.get("warnings")]
    if warned:
        cols.append("warnings")

    def value(r, c):
        if c == "warnings":
            return topics(r.get("warnings")) or "-"
        return r.get(c, "ok" if c == "status" else None)

    rows = [[_cell(value(r, c)) for c in cols] for r in records]
    widths = [max(len(c), *(len(row[j]) for row in rows)) for j, c in enumerate(cols)]
    left = [c in ("status", "warnings") or isinstance(records[0].get(c), str) for c in cols]  # text left

    def line(cells):
        return "  ".join(f"{x:<{w}}" if lt else f"{x:>{w}}" for x, w, lt in zip(cells, widths, left)).rstrip()

    notes = [f"warning: {r.get('scenario')} {r.get('controller')}: {w}" for r in warned for w in r["warnings"]]
    return "\n".join([line(cols), *(line(row) for row in rows), *notes])
