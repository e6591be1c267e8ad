"""The sweep report: percentile tables, worst cases with the command that reproduces each,
and per metric a figure of the metric against every varied parameter, named with its unit (each
controller's runs as dots, their median and 10-90 % band over the bins of the parameter that hold
enough runs)."""

from __future__ import annotations

import math
import shlex
from pathlib import Path

import numpy as np

from . import set_line

PERCENTILES = (50, 90, 99)
BAND = (10, 90)
#: the fewest runs a bin of a sweep figure needs for its median and 10-90 % band (a 10th and a
#: 90th percentile of fewer are a few extreme runs)
BAND_RUNS = 20

_LABELS = {"e_max_um": "e_M [µm]", "e_rms_um": "L2[e] [µm]", "e_meas_rms_um": "L2[e] of the measured error [µm]",
           "e_meas_max_um": "e_M of the measured error [µm]", "e_final_um": "e_F [µm]",
           "e_rms_final_um": "L2[e] last period [µm]", "u_rms": "u rms [V]", "u_peak": "u peak [V]",
           "saturated_fraction": "saturated fraction", "chattering": "chattering index"}


def label(metric: str) -> str:
    return _LABELS.get(metric, metric)


def _ok(r) -> bool:
    return r.get("status", "ok") == "ok"


def runs_needed(p: float) -> int:
    """The fewest runs whose p-th percentile is not just the extreme run: 100 / min(p, 100 - p)
    (p99 and p1 need 100, p90 10, p50 2)."""
    return max(1, math.ceil(100.0 / min(p, 100.0 - p) - 1e-9))


def percentile_warning(n: int, ps=PERCENTILES) -> str:
    """'' when ``n`` runs are enough for every percentile ``ps``, else what each short one needs
    (``from 12 runs: p99 needs >= 100``)."""
    short = [p for p in ps if n < runs_needed(p)]
    if not short:
        return ""
    return f"from {n} run{'' if n == 1 else 's'}: " + ", ".join(
        (f"p{p} needs >= {runs_needed(p)}" if i == 0 else f"p{p} >= {runs_needed(p)}") for i, p in enumerate(short))


def percentiles(records: list, metrics) -> "object":
    """A DataFrame: per (controller, metric) the number of runs, failed ones, p50/p90/p99/max
    over the runs that finished (diverged or failed runs are counted, not included), and
    ``warnings``: the percentiles taken from fewer runs than they need (:func:`runs_needed`),
    '' for none."""
    import pandas as pd

    rows = []
    ctrls = list(dict.fromkeys(r["controller"] for r in records))
    for c in ctrls:
        mine = [r for r in records if r["controller"] == c]
        good = [r for r in mine if _ok(r)]
        for m in metrics:
            x = np.array([r[m] for r in good if isinstance(r.get(m), (int, float)) and r[m] is not None], float)
            x = x[np.isfinite(x)]
            row = {"controller": c, "metric": m, "runs": len(mine), "failed": len(mine) - len(good)}
            for p in PERCENTILES:
                row[f"p{p}"] = float(np.percentile(x, p)) if x.size else math.nan
            row["max"] = float(x.max()) if x.size else math.nan
            row["warnings"] = percentile_warning(int(x.size))
            rows.append(row)
    return pd.DataFrame(rows).set_index(["controller", "metric"]) if rows else pd.DataFrame()


def command(sweep, case, controller: str) -> str:
    """``linmotor run`` with the ``--set`` line that reproduces one run of a sweep."""
    return f"linmotor run {shlex.quote(sweep.base)} -c {shlex.quote(controller)} {set_line(case.overrides)}".strip()


def worst(sweep, records: list, metric: str, n: int = 5) -> list:
    """Per controller, the ``n`` runs with the largest ``metric``, then every failed run."""
    cases = {c.index: c for c in sweep.cases}
    out = []
    for c in dict.fromkeys(r["controller"] for r in records):
        mine = [r for r in records if r["controller"] == c]
        bad = [r for r in mine if not _ok(r)]
        good = sorted((r for r in mine if _ok(r) and r.get(metric) is not None), key=lambda r: -r[metric])
        for r in good[:n] + bad:
            out.append({"controller": c, "case": r["case"], metric: r.get(metric) if _ok(r) else None,
                        **{p: r.get(p) for p in sweep.paths},
                        "status": r.get("status", "ok"), "command": command(sweep, cases[r["case"]], c)})
    return out


def _numeric(vals) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)


def _unit_label(metric: str, records: list) -> str:
    """The metric's axis label in the runs' input unit (u rms [N] for a force input)."""
    units = {r.get("u_unit") for r in records if r.get("u_unit")}
    text = label(metric)
    return text.replace("[V]", f"[{units.pop()}]") if len(units) == 1 else text


def bins(x: np.ndarray, y: np.ndarray):
    """Bins of the parameter: each value of a grid-like parameter, else up to 12 quantile bins of
    :data:`BAND_RUNS` runs or more where there are enough; (centres, groups)."""
    ux = np.unique(x)
    if ux.size <= 12 and 2 * ux.size <= x.size:  # grid-like: each value is a group
        return ux, [y[x == u] for u in ux]
    nb = int(min(12, max(2, x.size // BAND_RUNS)))
    edges = np.quantile(x, np.linspace(0, 1, nb + 1))
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, nb - 1)
    keep = [b for b in range(nb) if np.any(idx == b)]
    return np.array([x[idx == b].mean() for b in keep]), [y[idx == b] for b in keep]


def metric_figure(sweep, records: list, metric: str):
    """One panel per varied parameter (its name and unit on the axis): the metric against it, every
    run a dot, and per controller the median and 10-90 % band over the bins that hold at least
    :data:`BAND_RUNS` runs (a bin with fewer shows its dots only)."""
    from ..report.figures import plt

    paths = list(sweep.paths)
    labels = getattr(sweep, "labels", None) or {}
    ncol = min(3, len(paths))
    nrow = -(-len(paths) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.3 * nrow + 0.6), squeeze=False, sharey=True)
    ctrls = list(dict.fromkeys(r["controller"] for r in records))
    banded = False
    for j, path in enumerate(paths):
        ax = axes[j // ncol, j % ncol]
        allx = [r.get(path) for r in records]
        numeric = _numeric(allx)
        cats = None if numeric else list(dict.fromkeys(map(str, allx)))
        for ci, c in enumerate(ctrls):
            good = [r for r in records if r["controller"] == c and _ok(r) and r.get(metric) is not None]
            if not good:
                continue
            x = np.array([r[path] if numeric else cats.index(str(r[path])) for r in good], float)
            y = np.array([r[metric] for r in good], float)
            color = f"C{ci}"
            ax.plot(x, y, ".", ms=4, alpha=0.45, color=color)
            centers, groups = bins(x, y)
            enough = np.array([g.size >= BAND_RUNS for g in groups])
            med = np.array([np.median(g) if ok else np.nan for g, ok in zip(groups, enough)])
            lo = np.array([np.percentile(g, BAND[0]) if ok else np.nan for g, ok in zip(groups, enough)])
            hi = np.array([np.percentile(g, BAND[1]) if ok else np.nan for g, ok in zip(groups, enough)])
            if enough.any():
                banded = True
                ax.fill_between(centers, lo, hi, where=enough, color=color, alpha=0.18, lw=0)
                ax.plot(centers, med, "-", color=color, lw=1.6, label=c)
                ax.plot(centers[enough], med[enough], "o", color=color, ms=3)
            else:
                ax.plot([], [], ".", color=color, ms=6, label=c)
        if cats is not None:
            ax.set_xticks(range(len(cats)), cats, rotation=30, fontsize=7)
        ax.set_xlabel(labels.get(path, path), fontsize=9)
        if j % ncol == 0:
            ax.set_ylabel(_unit_label(metric, records))
        ax.grid(True, alpha=0.3)
    for k in range(len(paths), nrow * ncol):
        axes[k // ncol, k % ncol].set_visible(False)
    axes[0, 0].legend(fontsize=7, loc="best")
    what = (f"median (line) and {BAND[0]}-{BAND[1]} % band over the bins of at least {BAND_RUNS} runs"
            if banded else f"no bin holds {BAND_RUNS} runs: no median or band")
    fig.suptitle(f"{sweep.name}: {_unit_label(metric, records)}, each run a dot; {what}", fontsize=9)
    fig.tight_layout()
    return fig


def section(sweep, records: list, out_dir, title: str | None = None, stem: str | None = None):
    """A report section (linmotor.report.base.Section): the table, worst cases, figures."""
    import pandas as pd

    from ..report.base import Figure, Section, Table
    from ..report.figures import save

    stem = stem or "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in sweep.name)
    n_cases, n_ctrl = len(sweep.cases), len(sweep.controllers)
    failed = sum(not _ok(r) for r in records)
    cfg = sweep.config
    varied = "; ".join(_describe(v) for v in cfg.vary)
    text = (f"Base scenario `{sweep.base}`, {n_cases} cases x {n_ctrl} controllers "
            f"({', '.join(sweep.controllers)}), design {cfg.design}"
            + (f" ({cfg.samples} samples, seed {cfg.seed})" if cfg.design != "grid" else "")
            + f". Varied: {varied}."
            + (f" Fixed: {set_line(sweep.fixed)}." if sweep.fixed else "")
            + f" {len(records)} runs recorded, {failed} diverged or failed"
            + (f", {n_cases * n_ctrl - len(records)} not run yet" if len(records) < n_cases * n_ctrl else "")
            + ". Percentiles are over the runs that finished; a p-th percentile needs at least 100/(100 − p) "
            "of them (p90: 10, p99: 100), and the column warnings names those taken from fewer; each worst case "
            "can be rerun with its command.")
    tables = [Table("Percentiles over the cases (50/90/99 % and max)", percentiles(records, sweep.metrics))]
    for m in sweep.metrics[:1]:
        w = worst(sweep, records, m)
        if w:
            tables.append(Table(f"Worst cases by {label(m)}, with the command that reproduces each",
                                pd.DataFrame(w)))
    figs = []
    if records:
        for m in sweep.metrics:
            vals = {r.get(m) for r in records if _ok(r)}
            if len(vals) <= 1:
                continue  # the same value in every run (e.g. never saturated): the table says it
            figs.append(Figure(f"{label(m)} against each varied parameter",
                               save(metric_figure(sweep, records, m), out_dir, f"{stem}_{m}")))
    return Section(title or f"Sweep {sweep.name}", text, tables, figs)


def _describe(v) -> str:
    from .schema import KINDS

    kind = next(k for k in KINDS if getattr(v, k) is not None)
    val = getattr(v, kind)
    rel = " (factors of the base value)" if v.relative else ""
    if kind in ("values", "choice") and len(val) > 6:
        val = f"{len(val)} values {val[0]!r} ... {val[-1]!r}"
    return f"{v.path} {kind} {val}{rel}"


def write(sweep, records: list, out_dir) -> Path:
    """The sweep report in ``out_dir``: report.html, figures (PNG, SVG), metrics.json/.csv,
    results.parquet, worst_cases.txt. Returns the report's path."""
    from ..files import atomic_write, write_csv, write_json
    from ..report import html
    from ..report.base import PaperReport

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sec = section(sweep, records, out)
    write_json(records, out / "metrics.json")
    write_csv(records, out / "metrics.csv")
    _parquet(records, out / "results.parquet")
    with atomic_write(out / "worst_cases.txt") as f:
        for m in sweep.metrics:
            for w in worst(sweep, records, m):
                v = w.get(m)
                f.write(f"# {w['controller']} case {w['case']}: {m} = "
                        f"{'-' if v is None else f'{v:.6g}'} ({w['status']})\n{w['command']}\n")
    rep = PaperReport(paper="sweep", title=f"sweep {sweep.name}", sections=[sec], records=records)
    return html.write_report([rep], out / "report.html", records=records, title=f"linmotor: sweep {sweep.name}")


def _parquet(records: list, path: Path) -> None:
    """Records as Parquet (lists kept as lists), written atomically."""
    import pandas as pd

    from ..files import atomic_write, json_safe

    df = pd.DataFrame([json_safe(r) for r in records])
    with atomic_write(path, "wb") as f:
        df.to_parquet(f, index=False)


def pareto_figure(names: tuple, front: list, feasible_values: list, start_values: list | None, title: str):
    """The first two objectives of a multi-objective tuning: every feasible trial a grey dot, the
    Pareto front (``front``: the entries of ``Outcome.pareto``) red and joined, the start a square."""
    from ..report.figures import plt

    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    fv = np.array(feasible_values, float).reshape(-1, len(names))
    if fv.size:
        ax.plot(fv[:, 0], fv[:, 1], ".", color="0.6", ms=5, label=f"feasible trials ({len(fv)})")
    pts = np.array([[p["objectives"][names[0]], p["objectives"][names[1]]] for p in front], float).reshape(-1, 2)
    if pts.size:
        order = np.argsort(pts[:, 0])
        ax.plot(pts[order, 0], pts[order, 1], "o-", color="C3", ms=5, lw=1.2, label=f"Pareto front ({len(pts)})")
    if start_values is not None:
        ax.plot([start_values[0]], [start_values[1]], "s", color="C0", ms=7, label="start")
    ax.set_xlabel(label(names[0]))
    ax.set_ylabel(label(names[1]))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig
