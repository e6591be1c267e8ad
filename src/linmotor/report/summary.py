"""A report of one scenario's runs, in the same form as a paper's reproduction.

``linmotor run SCENARIO --out DIR`` uses it to write DIR/report.html beside the figures.
"""

from __future__ import annotations

from pathlib import Path

from . import figures
from .base import Figure, PaperReport, Section, Table
from .records import TABLE_COLUMNS, input_unit


def scenario_section(scenario, results: list, out_dir, records: list) -> Section:
    """A section for ``results`` of ``scenario``: a metrics table and the error figure."""
    import pandas as pd

    out_dir = Path(out_dir)
    cols = [c for c in TABLE_COLUMNS if c != "scenario"]
    frame = pd.DataFrame([{c: r.get(c) for c in cols} for r in records]).set_index("controller")
    sec = Section(title="Metrics and tracking error", text=scenario.description)
    unit = input_unit(scenario.stage.plant.motor.kf)
    sec.tables.append(Table(caption=f"{scenario.name}: metrics (errors in µm, inputs in {unit}; e = x − y_d the "
                                    "true error, e_meas = y − y_d the measured one)", frame=frame))
    ok = [r for r in results if len(r.t)]
    if ok:
        fig = figures.error_panels(ok, f"{scenario.name}: tracking error")
        png = figures.save(fig, out_dir, f"{scenario.name}_error")
        sec.figures.append(Figure(caption=f"{scenario.name}: tracking error e = x − y_d [µm] against time, "
                                          "one panel per controller, shared axes", png=png))
    return sec


def scenario_report(scenario, results: list, out_dir, records: list) -> PaperReport:
    return PaperReport(paper=scenario.paper or "scenario", title=f"Scenario {scenario.name}",
                       sections=[scenario_section(scenario, results, out_dir, records)], records=list(records))
