"""The gantry of the DCARC paper's testbed (two axes, X on top of Y) in simulation: per-axis PID,
per-axis DCARC1 and DCARC1 inside a cross-coupled contour loop on a circle at 0.5 and 1 m/s and on a
square with sharp corners.

``reproduce(out_dir)`` runs the built-in ``gantry-circle`` (at its 1 m/s and, with ``path.speed =
0.5``, at 0.5 m/s) and ``gantry-corner``, writes the XY and contour-error figures of each into
``out_dir`` and returns a :class:`~linmotor.report.base.PaperReport` with the table of contour and
per-axis errors and one metrics record per run.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..gantry import scenario as GS
from ..gantry.figures import write_figures
from ..gantry.metrics import record
from ..report.base import Figure, PaperReport, Section, Table

#: (label, built-in scenario, overrides) of the runs
CASES = (("gantry-circle at 1 m/s", "gantry-circle", {}),
         ("gantry-circle at 0.5 m/s", "gantry-circle", {"path.speed": 0.5}),
         ("gantry-corner", "gantry-corner", {}))

COLUMNS = ("controller", "contour_max_um", "contour_rms_um", "contour_rms_steady_um", "contour_corner_max_um",
           "x_e_rms_um", "y_e_rms_um", "x_u_peak", "y_u_peak")


def reproduce(out_dir, duration=None, progress=None) -> PaperReport:
    """Run every case (``duration`` [s] overrides each scenario's); figures go to ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = PaperReport(paper="gantry", title="The DCARC testbed's X-Y gantry: contour error and cross-coupled control")
    for label, name, sets in CASES:
        sc = GS.load(name, sets)
        scen = name if not sets else f"{name} (" + ", ".join(f"{k} = {v}" for k, v in sets.items()) + ")"
        results = []
        for c in sc.controllers:
            if progress is not None:
                progress(f"{label}: {c.name}")
            results.append(sc.run(c.name, duration))
        recs = [record(r, scen) for r in results]
        report.records += recs
        stem = label.replace(" at ", "_").replace(" m/s", "mps").replace(".", "p").replace("-", "_")
        xy, ce, factor = write_figures(results, out_dir, stem, label)
        frame = pd.DataFrame([{c: r.get(c) for c in COLUMNS} for r in recs])
        cmd = "linmotor run " + name + "".join(f" --set {k}={v}" for k, v in sets.items())
        report.sections.append(Section(
            title=label,
            text=(f"{sc.description} Contour error eps_c: the normal distance of the true tool position from the "
                  f"path (exact). 'steady': once at constant speed. The same runs: `{cmd}`."),
            tables=[Table(f"{label}: contour error and per-axis errors [µm], peak inputs [V]", frame)],
            figures=[Figure(f"{label}: the tool's path, contour error magnified ×{factor}", xy),
                     Figure(f"{label}: contour error along the path", ce)]))
    return report
