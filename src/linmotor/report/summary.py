"""A report of one scenario's runs, in the same form as a paper's reproduction.

``linmotor run SCENARIO --out DIR`` uses it to write DIR/report.html beside the figures.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from . import figures
from .base import Figure, PaperReport, Section, Table


def scenario_section(scenario, results: list, out_dir, records: list) -> Section:
    """A section for ``results`` of ``scenario``: a metrics table and the error figure."""
    import pandas as pd

    from ..cli import TABLE_COLUMNS

    out_dir = Path(out_dir)
    cols = [c for c in TABLE_COLUMNS if c != "scenario"]
    frame = pd.DataFrame([{c: r.get(c) for c in cols} for r in records]).set_index("controller")
    sec = Section(title=f"Scenario {scenario.name}", text=scenario.description)
    sec.tables.append(Table(caption=f"{scenario.name}: metrics (errors in µm, inputs in V)", frame=frame))
    ok = [r for r in results if len(r.t)]
    if ok:
        fig = figures.error_panels(ok, f"{scenario.name}: tracking error")
        png = save_figure(fig, out_dir, f"{_stem(scenario.name)}-error")
        sec.figures.append(Figure(caption=f"{scenario.name}: tracking error e = x − y_d [µm] against time, "
                                          "one panel per controller, shared axes", png=png))
    return sec


def scenario_report(scenario, results: list, out_dir, records: list) -> PaperReport:
    return PaperReport(paper=scenario.paper or "scenario", title=f"Scenario {scenario.name}",
                       sections=[scenario_section(scenario, results, out_dir, records)], records=list(records))


def _stem(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name)


@contextmanager
def atomic_write(path, mode: str = "w"):
    """Write ``path`` via a temporary file in the same directory, renamed when complete
    (a failure leaves no half-written file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, mode, encoding=None if "b" in mode else "utf-8") as f:
            yield f
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def save_figure(fig, out_dir, stem: str) -> Path:
    """``stem``.png and ``stem``.svg in out_dir (each written atomically); the PNG path."""
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    for ext, kw in (("png", {"dpi": 120}), ("svg", {})):
        with atomic_write(out_dir / f"{stem}.{ext}", "wb") as f:
            fig.savefig(f, format=ext, **kw)
    plt.close(fig)
    return out_dir / f"{stem}.png"
