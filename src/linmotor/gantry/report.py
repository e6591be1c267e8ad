"""A report section of gantry runs: the table of contour and per-axis errors, the XY and contour figures."""

from __future__ import annotations

import pandas as pd

from ..report.base import Figure, Section, Table
from .figures import write_figures

#: the table's columns
COLUMNS = ("controller", "contour_max_um", "contour_rms_um", "contour_rms_steady_um", "contour_corner_max_um",
           "x_e_rms_um", "y_e_rms_um", "y1_e_rms_um", "y2_e_rms_um", "sync_max_um", "x_u_peak", "y_u_peak",
           "y1_u_peak", "y2_u_peak")


def section(label: str, text: str, results: list, records: list, out_dir, stem: str) -> Section:
    """The section of ``results`` (their ``records``): figures ``<stem>_xy`` and ``<stem>_contour`` in ``out_dir``."""
    xy, ce, factor = write_figures(results, out_dir, stem, label)
    cols = [c for c in COLUMNS if any(r.get(c) is not None for r in records)]
    frame = pd.DataFrame([{c: r.get(c) for c in cols} for r in records])
    return Section(title=label, text=text,
                   tables=[Table(f"{label}: contour error and per-axis errors [µm], peak inputs", frame)],
                   figures=[Figure(f"{label}: the tool's path, contour error magnified ×{factor}", xy),
                            Figure(f"{label}: contour error along the path", ce)])
