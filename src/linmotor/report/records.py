"""Metrics records: one per (scenario, controller), the fields of the JSON output."""

from __future__ import annotations

from ..sim import Result

#: the columns of the metrics tables (command line and reports)
TABLE_COLUMNS = ("scenario", "controller", "e_max_um", "e_rms_um", "e_final_um", "e_rms_final_um",
                 "e_meas_max_um", "e_meas_rms_um", "u_rms", "u_peak", "saturated_fraction", "duration_s")


def input_unit(kf: float) -> str:
    """The unit of the control input: N when the force constant is 1 (the input is the force
    itself, as in the PADOB paper's eq (2)), V otherwise (the amplifier command)."""
    return "N" if kf == 1.0 else "V"


def record(result: Result, scenario: str | None = None) -> dict:
    """A flat record of a run: scenario, controller, the standard metrics and windowed metrics.

    Fields: scenario, controller, e_max_um, e_rms_um, e_final_um, e_rms_final_um (true error
    x - y_d), e_meas_max_um, e_meas_rms_um, e_meas_final_um, e_meas_rms_final_um (measured
    error y - y_d), e_max_per_period_um and e_rms_per_period_um (and their e_meas_ twins) for
    periodic references, u_rms, u_peak, u_unit,
    saturated_fraction, chattering, duration_s, sim_wall_s, and ``<window>_e_max_um`` /
    ``<window>_e_rms_um`` / ``<window>_e_meas_max_um``.
    """
    m = result.metrics()
    rec = {"scenario": scenario or result.info.scenario, "controller": result.controller}
    rec.update(m)
    for key in ("e_max_per_period_um", "e_rms_per_period_um", "e_meas_max_per_period_um",
                "e_meas_rms_per_period_um"):
        rec.setdefault(key, [])
    rec["u_unit"] = input_unit(float(result.info.kf))
    rec["sim_wall_s"] = float(result.info.sim_wall_s)
    return rec
