"""Throughput of ``linmotor sweep`` (`make bench`): 1000 cases of dcarc-case1-set1 with DCARC1.

Each case is the full 10.1 s scenario (RK4 substeps as the scenario file says: "auto", chosen
per case before its run) with the
payload drawn uniformly in [0, 10] kg and the viscous coefficient B in +-30 % of its value
(design random, seed 1). Steps:

  1. the 1-vs-2-worker speed-up on the first ``--speedup-cases`` cases (default 200): the same
     cases on a 1-process and a 2-process pool, each into a fresh store (worker start-up and
     warm-up included in both);
  2. the whole sweep on ``--workers`` processes (default 2) into a fresh SQLite store: wall
     time from submitting to the last commit, runs per second;
  3. the per-case overhead outside the compiled loop, from the rows: inside the worker
     (scenario load, reference, metrics: the run's wall time minus the loop's), and overall
     (workers x wall / cases minus the mean loop time: also the transport and the commit).

The last line is machine-readable:
``sweep: cases=... workers=... wall_s=... runs_per_s=... overhead_ms=... speedup=... loop_ms=...
overhead_worker_ms=... overhead_total_ms=... speedup_2v1=... loop_ms_1w=... loop_ms_2w=... load1=...
target_wall_s=30 target_speedup=1.8``: ``overhead_ms`` is the per-case time in the worker outside
the compiled loop of the run (``overhead_worker_ms``; with ``substeps = "auto"`` it includes the
pilot run and the estimate), ``speedup`` the 2-worker speed-up (``speedup_2v1``). ``loop_ms_1w`` and ``loop_ms_2w`` (the mean loop time in the 1- and
2-worker runs) show whether other processes shared the cores while it ran.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

def timed_run(sweep, workers: int, tmp: Path, tag: str):
    from linmotor.sweeps import runner
    from linmotor.sweeps.store import Store

    store = Store(tmp / f"{tag}.sqlite")
    t0 = time.perf_counter()
    out = runner.run(sweep, store, workers=workers)
    wall = time.perf_counter() - t0
    rows = list(store.rows().values())
    store.close()
    assert out.ran == len(sweep.cases) and out.failed == 0, (out.ran, out.failed)
    return wall, rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--speedup-cases", type=int, default=200)
    ap.add_argument("--substeps", type=int, default=None,
                    help="RK4 substeps per sample instead of the scenario's 10 (information only)")
    args = ap.parse_args()

    from linmotor import sweeps
    from linmotor.papers.dcarc_studies import payload_friction_sweep

    fixed = {"sim.substeps": args.substeps} if args.substeps else None

    def text(samples):
        return payload_friction_sweep(["DCARC1"], samples, design="random", seed=1, fixed=fixed, name="bench",
                                      metrics=())

    print(f"bench_sweep: {os.cpu_count()} cores; dcarc-case1-set1, DCARC1, 10.1 s per case, "
          f"{args.substeps or 'auto'} RK4 substeps, payload U[0, 10] kg, B x U[0.7, 1.3]; load average "
          f"{os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as d:
        tmp = Path(d)
        small = sweeps.load_text(text(args.speedup_cases), "bench-small")
        w1, r1 = timed_run(small, 1, tmp, "one")
        w2, r2 = timed_run(small, 2, tmp, "two")
        speedup = w1 / w2
        l1 = statistics.fmean(r["loop_s"] for r in r1)
        l2 = statistics.fmean(r["loop_s"] for r in r2)
        print(f"  speed-up on {args.speedup_cases} cases: 1 worker {w1:.1f} s, 2 workers {w2:.1f} s "
              f"-> {speedup:.2f}x (worker start-up included)")
        print(f"  mean compiled-loop time per case: {l1 * 1e3:.1f} ms with 1 worker, {l2 * 1e3:.1f} ms with 2 "
              "(equal when the cores are free; larger when other processes take CPU time)")

        t0 = time.perf_counter()
        sweep = sweeps.load_text(text(args.cases), "bench")
        expand = time.perf_counter() - t0
        wall, rows = timed_run(sweep, args.workers, tmp, "full")
    loop = statistics.fmean(r["loop_s"] for r in rows)
    in_worker = statistics.fmean(r["wall_s"] - r["loop_s"] for r in rows)
    total = args.workers * wall / len(rows) - loop
    print(f"  {len(rows)} cases validated and expanded in {expand:.2f} s (before any runs)")
    print(f"  {len(rows)} cases on {args.workers} workers: {wall:.1f} s wall, {len(rows) / wall:.2f} runs/s")
    print(f"  per case: compiled loop {loop * 1e3:.1f} ms; outside it {in_worker * 1e3:.2f} ms in the worker "
          f"(scenario build, reference, metrics), {total * 1e3:.2f} ms overall (with start-up, transport, commit)")
    print(f"  load average (1, 5, 15 min) at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())} "
          "(other processes on the machine share the cores)")
    ok_wall = wall <= 30.0
    ok_speed = speedup >= 1.8
    print(f"  targets: wall <= 30 s {'met' if ok_wall else 'NOT met'}; speed-up >= 1.8 "
          f"{'met' if ok_speed else 'NOT met'}")
    print(f"sweep: cases={len(rows)} workers={args.workers} wall_s={wall:.2f} runs_per_s={len(rows) / wall:.2f} "
          f"overhead_ms={in_worker * 1e3:.2f} speedup={speedup:.2f} loop_ms={loop * 1e3:.2f} overhead_worker_ms={in_worker * 1e3:.2f} overhead_total_ms={total * 1e3:.2f} "
          f"speedup_2v1={speedup:.2f} loop_ms_1w={l1 * 1e3:.2f} loop_ms_2w={l2 * 1e3:.2f} "
          f"load1={os.getloadavg()[0]:.2f} target_wall_s=30 target_speedup=1.8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
