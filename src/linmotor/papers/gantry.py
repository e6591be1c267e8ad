"""The gantry of the DCARC paper's testbed (two axes, X on top of Y) in simulation: per-axis PID,
per-axis DCARC1 and DCARC1 inside a cross-coupled contour loop on a circle at 0.5 and 1 m/s and on a
square with sharp corners and with blended ones, and the dual-drive (H-frame) variant with its Y drives
synchronized.

``reproduce(out_dir)`` runs the built-in ``gantry-circle`` (at its 1 m/s and, with ``path.speed =
0.5``, at 0.5 m/s) and ``gantry-corner``, writes the XY and contour-error figures of each into
``out_dir`` and returns a :class:`~linmotor.report.base.PaperReport` with the table of contour and
per-axis errors and one metrics record per run.
"""

from __future__ import annotations

from pathlib import Path

from ..gantry import scenario as GS
from ..gantry.metrics import record
from ..gantry.report import section
from ..report.base import PaperReport

#: (label, built-in scenario, overrides) of the runs
CASES = (("gantry-circle at 1 m/s", "gantry-circle", {}, ""),
         ("gantry-circle at 0.5 m/s", "gantry-circle", {"path.speed": 0.5}, "path.speed = 0.5"),
         ("gantry-corner", "gantry-corner", {}, ""),
         ("gantry-corner blended", "gantry-corner",
          {"path.corners": "blended", "path.radius": 0.005, "duration": 2.1,
           "path.points": [[0.15, 0.15], [0.25, 0.15], [0.25, 0.25], [0.15, 0.25], [0.15, 0.16]]},
          "corners blended, radius 5 mm"),
         ("gantry-hframe", "gantry-hframe", {}, ""))


def reproduce(out_dir, duration=None, progress=None) -> PaperReport:
    """Run every case (``duration`` [s] overrides each scenario's); figures go to ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = PaperReport(paper="gantry", title="The DCARC testbed's X-Y gantry: contour error and cross-coupled control")
    for label, name, sets, variant in CASES:
        sc = GS.load(name, sets)
        scen = f"{name} ({variant})" if variant else name
        results = []
        for c in sc.controllers:
            if progress is not None:
                progress(f"{label}: {c.name}")
            results.append(sc.run(c.name, duration))
        recs = [record(r, scen) for r in results]
        report.records += recs
        stem = label.replace(" at ", "_").replace(" m/s", "mps").replace(".", "p").replace("-", "_")
        cmd = "linmotor run " + name + "".join(f" --set '{k}={v}'" for k, v in sets.items())
        text = (f"{sc.description} Contour error eps_c: the normal distance of the true tool position from the "
                f"path (exact). 'steady': once at constant speed. The same runs: `{cmd}`.")
        report.sections.append(section(label, text, results, recs, out_dir, stem))
    return report
