"""Throughput of ``linmotor sweep`` (`make bench`): 1000 cases of dcarc-case1-set1 with DCARC1.

Each case is the full 10.1 s scenario at the default accuracy (``sim.substeps = "auto"``: the
substeps are chosen per case before its run, by a pilot run over the first period and a
step-doubling estimate; the memo of a worker shares a choice only between cases whose stage,
controller, reference and options are equal, which these are not) with the payload drawn
uniformly in [0, 10] kg and the viscous coefficient B in +-30 % of its value (design random,
seed 1). Steps:

  1. the 1-vs-2-worker speed-up on the first ``--speedup-cases`` cases (default 200): the same
     cases on a 1-process and a 2-process pool, each into a fresh store (worker start-up and
     warm-up included in both);
  2. the whole sweep on ``--workers`` processes (default 2) into a fresh SQLite store: wall
     time from submitting to the last commit, runs per second;
  3. from the rows (each row times its parts in its worker, ``linmotor.sweeps.runner.TIMES``):
     per case the compiled loop, the substep choice (its pilot loop and its estimate, both
     compiled) and what is left, the Python work of the case in the worker.

The last line is machine-readable:
``sweep: cases=... workers=... wall_s=... runs_per_s=... overhead_ms=... speedup=... ...``

* ``overhead_ms``: mean over the cases of ``wall_s - compiled_s`` in the worker, where
  ``wall_s`` is the case's time from receiving its task to its row being ready and
  ``compiled_s`` the wall time of its compiled parts (the run's loop, the pilot run's loop,
  the step-doubling estimate): the Python work per case (building the case's scenario and
  arrays, assembling the result, the metrics). ``overhead_cpu_ms`` is the same in CPU time of
  the worker's thread (``cpu_s - compiled_cpu_s``), which other processes on the machine do not
  inflate;
* ``overhead_total_ms``: ``workers x wall / cases - mean compiled_s``: everything per case that
  is not compiled work (also worker start-up, transport, the parent's commits, waiting);
* ``loop_ms``/``loop_cpu_ms``: the run's compiled loop; ``choose_ms``/``choose_cpu_ms``: the substep
  choice (pilot and estimate); ``compiled_cpu_ms``: all compiled work per case (CPU);
* ``floor_s``: ``cases x compiled_cpu / workers``, the least wall time of this sweep on idle cores
  with no overhead at all; ``loop_floor_s`` the same for the run loops alone;
* ``speedup``: wall time of the 1-worker pool over the 2-worker pool on the same cases;
  ``cpu_ms_1w``/``cpu_ms_2w`` the mean CPU time per case in their workers (equal when the split
  costs nothing: a speed-up short of 2 with equal CPU is the machine's other load or start-up);
* ``load1``/``load1_start``: the load average at the end and at the start.
"""

from __future__ import annotations

import argparse
import collections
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
    rows = []
    t0 = time.perf_counter()
    out = runner.run(sweep, store, workers=workers, progress=rows.append)
    wall = time.perf_counter() - t0
    store.close()
    assert out.ran == len(sweep.cases) and out.failed == 0, (out.ran, out.failed)
    return wall, rows


def mean(rows, key) -> float:
    return statistics.fmean(float(r[key] or 0.0) for r in rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--speedup-cases", type=int, default=200)
    ap.add_argument("--substeps", type=int, default=None,
                    help="RK4 substeps per sample instead of the scenario's 'auto' (information only)")
    args = ap.parse_args()

    from linmotor import sweeps
    from linmotor.papers.dcarc_studies import payload_friction_sweep

    fixed = {"sim.substeps": args.substeps} if args.substeps else None

    def text(samples):
        return payload_friction_sweep(["DCARC1"], samples, design="random", seed=1, fixed=fixed, name="bench",
                                      metrics=())

    load0 = os.getloadavg()[0]
    print(f"bench_sweep: {os.cpu_count()} cores; dcarc-case1-set1, DCARC1, 10.1 s per case, "
          f"{args.substeps or 'auto'} RK4 substeps, payload U[0, 10] kg, B x U[0.7, 1.3]; load average "
          f"{load0:.2f}")
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as d:
        tmp = Path(d)
        small = sweeps.load_text(text(args.speedup_cases), "bench-small")
        c1 = time.process_time()
        w1, r1 = timed_run(small, 1, tmp, "one")
        w2, r2 = timed_run(small, 2, tmp, "two")
        speedup = w1 / w2
        cpu1, cpu2 = mean(r1, "cpu_s"), mean(r2, "cpu_s")
        print(f"  speed-up on {args.speedup_cases} cases: 1 worker {w1:.1f} s, 2 workers {w2:.1f} s "
              f"-> {speedup:.2f}x (worker start-up included); CPU per case in the workers {cpu1 * 1e3:.1f} ms "
              f"and {cpu2 * 1e3:.1f} ms")

        t0 = time.perf_counter()
        sweep = sweeps.load_text(text(args.cases), "bench")
        expand = time.perf_counter() - t0
        wall, rows = timed_run(sweep, args.workers, tmp, "full")
        parent_cpu = time.process_time() - c1
    n = len(rows)
    loop, loop_cpu = mean(rows, "loop_s"), mean(rows, "loop_cpu_s")
    choose, choose_cpu = mean(rows, "choose_s"), mean(rows, "choose_cpu_s")
    compiled, compiled_cpu = mean(rows, "compiled_s"), mean(rows, "compiled_cpu_s")
    over = statistics.fmean(r["wall_s"] - r["compiled_s"] for r in rows)
    over_cpu = statistics.fmean(r["cpu_s"] - r["compiled_cpu_s"] for r in rows)
    total = args.workers * wall / n - compiled
    floor = n * compiled_cpu / args.workers
    loop_floor = n * loop_cpu / args.workers
    shared = sum(1 for r in rows if r.get("choice_shared"))
    counts = collections.Counter(r.get("substeps") for r in rows)
    load1 = os.getloadavg()[0]
    print(f"  {n} cases validated and expanded in {expand:.2f} s (before any runs)")
    print(f"  {n} cases on {args.workers} workers: {wall:.1f} s wall, {n / wall:.2f} runs/s")
    print(f"  per case, in the worker: compiled loop {loop * 1e3:.1f} ms wall / {loop_cpu * 1e3:.1f} ms CPU; "
          f"substep choice {choose * 1e3:.1f} ms wall / {choose_cpu * 1e3:.1f} ms CPU ({shared} of {n} choices "
          f"shared); Python work {over * 1e3:.2f} ms wall / {over_cpu * 1e3:.2f} ms CPU; "
          f"{total * 1e3:.2f} ms overall outside compiled code (start-up, transport, commit, waiting)")
    print(f"  substeps used: {', '.join(f'{k}: {v} cases' for k, v in sorted(counts.items()))}")
    print(f"  least wall time on {args.workers} idle cores with no overhead: {floor:.1f} s (the loops alone: "
          f"{loop_floor:.1f} s); the parent used {parent_cpu:.1f} s CPU for all three pools")
    print(f"  load average (1, 5, 15 min) at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())} "
          "(other processes on the machine share the cores)")
    print(f"sweep: cases={n} workers={args.workers} wall_s={wall:.2f} runs_per_s={n / wall:.2f} "
          f"overhead_ms={over * 1e3:.2f} speedup={speedup:.2f} overhead_cpu_ms={over_cpu * 1e3:.2f} "
          f"overhead_total_ms={total * 1e3:.2f} loop_ms={loop * 1e3:.2f} loop_cpu_ms={loop_cpu * 1e3:.2f} "
          f"choose_ms={choose * 1e3:.2f} choose_cpu_ms={choose_cpu * 1e3:.2f} compiled_cpu_ms={compiled_cpu * 1e3:.2f} "
          f"choices_shared={shared} floor_s={floor:.2f} loop_floor_s={loop_floor:.2f} "
          f"cpu_ms_1w={cpu1 * 1e3:.2f} cpu_ms_2w={cpu2 * 1e3:.2f} load1_start={load0:.2f} load1={load1:.2f} "
          "target_wall_s=30 target_speedup=1.8 target_overhead_ms=3")
    return 0


if __name__ == "__main__":
    sys.exit(main())
