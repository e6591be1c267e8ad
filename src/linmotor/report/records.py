"""Metrics records: one per (scenario, controller), the fields of the JSON output."""

from __future__ import annotations

from ..sim import Result

#: the columns of the metrics tables (command line and reports)
TABLE_COLUMNS = ("scenario", "controller", "e_max_um", "e_rms_um", "e_final_um", "e_rms_final_um",
                 "u_rms", "u_max", "saturated_fraction", "duration_s")


def record(result: Result, scenario: str | None = None) -> dict:
    """A flat record of a run: scenario, controller, the standard metrics and windowed metrics.

    Fields: scenario, controller, e_max_um, e_rms_um, e_final_um, e_rms_final_um,
    e_max_per_period_um (periodic references), u_rms, u_max, saturated_fraction,
    chattering, duration_s, sim_wall_s, and ``<window>_e_max_um`` / ``<window>_e_rms_um``.
    """
    m = result.metrics()
    rec = {"scenario": scenario or result.meta.get("scenario", ""), "controller": result.controller}
    rec.update(m)
    rec.setdefault("e_max_per_period_um", [])
    rec["sim_wall_s"] = float(result.meta.get("sim_wall_s", 0.0))
    return rec
