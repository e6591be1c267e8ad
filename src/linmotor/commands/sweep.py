"""``linmotor sweep FILE``: every case of a sweep file on all cores or a Dask cluster.

Exit codes: 0 when the sweep finished (diverged or failed cases are recorded, counted and
listed, they do not stop it), 1 when the executor broke (rerun to resume), 2 for bad
input. See docs/sweeps.md.
"""

from __future__ import annotations

import sys

from .common import check_json_dest, check_out_dir, check_outputs_apart, info, integer, scenario_inputs, show_progress


_workers = integer(1)

def register(sub) -> None:
    sp = sub.add_parser("sweep", help="run every case of a sweep file in parallel (resumable store, Dask)",
                        description="Run every (case, controller) of a sweep file on N local processes or a "
                        "Dask cluster; each finished run is committed to an SQLite store, so rerunning the "
                        "same command resumes. See docs/sweeps.md.")
    sp.add_argument("file", metavar="FILE|NAME", help="the sweep file (TOML), or a built-in sweep (dcarc-case1-robust)")
    sp.add_argument("--workers", "-j", type=_workers, metavar="N",
                    help="local worker processes (default: all cores); with --dask local, its workers")
    sp.add_argument("--dask", metavar="ADDRESS", help="run on a dask.distributed scheduler at ADDRESS "
                    "(host:port), or 'local' for a LocalCluster on this machine")
    sp.add_argument("--store", metavar="FILE.sqlite", help="SQLite store of finished runs; rerunning with "
                    "the same store skips them (default: DIR/store.sqlite with --out, else in memory)")
    sp.add_argument("--json", metavar="FILE", help="write one record per (case, controller) as JSON (- for stdout)")
    sp.add_argument("--out", metavar="DIR", help="write the sweep report: report.html, figures, metrics.json/.csv, "
                    "results.parquet, worst_cases.txt")
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress bar or notes on stderr")
    sp.set_defaults(func=cmd_sweep)


def cmd_sweep(args) -> int:
    from pathlib import Path

    from tqdm import tqdm

    from .. import sweeps
    from ..errors import RunFailed
    from ..files import write_json
    from ..sweeps import report, runner
    from ..sweeps.store import Store

    out = check_out_dir(args.out)
    check_json_dest(args.json)
    if args.dask is not None:
        runner.check_dask_address(args.dask)
    sweep = sweeps.load(args.file)
    store_path = args.store or (str(out / "store.sqlite") if out is not None else ":memory:")
    check_outputs_apart([("--json", args.json)],
                        [("sweep file", args.file), *scenario_inputs(sweep.base),
                         *([("store", store_path)] if store_path != ":memory:" else [])])
    if out is not None and args.store is None:
        out.mkdir(parents=True, exist_ok=True)
    store = Store(store_path)
    dask = None
    if args.dask is not None and runner.tasks(sweep, store.done()):
        dask = runner.DaskSession(args.dask, args.workers)  # a scheduler that does not answer: exit 2 now
    n_runs = len(sweep.cases) * len(sweep.controllers)
    info(f"sweep {sweep.name}: {len(sweep.cases)} cases x {len(sweep.controllers)} controllers = {n_runs} runs"
         + ("" if args.store or out is not None else " (no --store: nothing is kept for resuming)"), args.quiet)

    bar = tqdm(total=0, desc=f"sweep {sweep.name}", unit="run", file=sys.stderr, leave=False,
               disable=not show_progress(args.quiet), dynamic_ncols=True)
    failed = [0]

    def progress(row):
        if bar.total == 0:
            bar.total = outcome_total[0]
            bar.refresh()
        failed[0] += row["status"] != "ok"
        bar.update(1)
        bar.set_postfix(failed=failed[0], refresh=False)

    outcome_total = [len(runner.tasks(sweep, store.done()))]
    try:
        outcome = runner.run(sweep, store, workers=args.workers, dask=dask, progress=progress)
    except runner.SweepAborted as exc:
        bar.close()
        raise RunFailed(f"sweep {sweep.name}: {exc}") from None
    finally:
        bar.close()
    records = runner.records(sweep, store)
    store.close()

    where = (f"{outcome.workers} Dask workers ({args.dask})" if outcome.executor == "dask"
             else f"{outcome.workers} local process" + ("es" if outcome.workers != 1 else ""))
    rate = outcome.ran / outcome.wall_s if outcome.wall_s > 0 and outcome.ran else 0.0
    info(f"sweep {sweep.name}: {outcome.ran} runs done now ({outcome.failed} diverged or failed) on {where} "
         f"in {outcome.wall_s:.1f} s ({rate:.2f} runs/s), {outcome.skipped} already in the store"
         + (f" {store_path}" if store_path != ':memory:' else ""), args.quiet)
    dest = sys.stderr if args.json == "-" else sys.stdout
    table = report.percentiles(records, sweep.metrics)
    with __import__("pandas").option_context("display.width", 200, "display.max_columns", 20):
        print(table.to_string(float_format=lambda x: f"{x:.4g}") if len(table) else "(no runs)", file=dest)
    short = [] if not len(table) else [(c, m, w) for (c, m), w in table["warnings"].items() if w]
    for c, m, w in short:
        print(f"warning: {c} {m}: percentiles {w} runs", file=dest)
    warned = [r for r in records if r.get("warnings")]
    for r in warned[:10]:
        for w in r["warnings"]:
            print(f"warning: case {r['case']} {r['controller']}: {w}", file=dest)
    if len(warned) > 10:
        print(f"... and {len(warned) - 10} more runs with warnings (see --json or the report)", file=dest)
    bad = [r for r in records if r.get("status", "ok") != "ok"]
    for r in bad[:10]:
        print(f"case {r['case']} {r['controller']}: {r['status']}", file=dest)
    if len(bad) > 10:
        print(f"... and {len(bad) - 10} more failed runs (see --json or the store)", file=dest)
    if args.json:
        write_json(records, args.json)
    if out is not None:
        from ..files import OutputSet

        with OutputSet(out) as staged:  # the report set is published whole (the store stays beside it)
            path = report.write(sweep, records, staged.path)
            staged.publish()
        info(f"wrote {out}/: report.html, metrics.json, metrics.csv, results.parquet, worst_cases.txt, "
             f"figures ({Path(path).name})", args.quiet)
    return 0
