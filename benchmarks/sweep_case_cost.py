"""What one case of a sweep costs in a worker, part by part, in CPU time of the thread.

The cases of the `make bench` sweep (dcarc-case1-set1, DCARC1, 10.1 s, payload U[0, 10] kg,
B x U[0.7, 1.3], random design seed 1), run one after the other in this process through the
worker's memo (``linmotor.sweeps.runner.MEMO``), after a warm-up as a worker makes; each part
timed with ``time.thread_time`` (CPU time, which other processes on the machine do not add to):

* ``load``: the case's scenario from the base file and the case's overrides (parse, validate,
  build, check);
* ``prepare``: the prepared run; with ``substeps = "auto"`` it holds the substep choice: its
  compiled parts (the pilot run's loop, the step-doubling estimate) are given apart, and
  ``prepare python`` is the rest;
* ``run``: the loop (``loop``, compiled) and the rest (``run python``: the loop's inputs and the
  result assembled);
* ``metrics``: the run's record (``linmotor.report.records.record``).

The first ``--skip`` cases (default 2) are left out of the medians: they fill the memo.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=14)
    ap.add_argument("--skip", type=int, default=2)
    ap.add_argument("--substeps", type=int, default=None, help="fixed RK4 substeps instead of 'auto'")
    args = ap.parse_args()

    from linmotor import scenarios, shared, sweeps
    from linmotor.papers.dcarc_studies import payload_friction_sweep
    from linmotor.report.records import record
    from linmotor.sweeps import runner

    fixed = {"sim.substeps": args.substeps} if args.substeps else None
    sw = sweeps.load_text(payload_friction_sweep(["DCARC1"], args.cases, design="random", seed=1, name="cost",
                                                 metrics=(), fixed=fixed), "cost")
    todo = runner.tasks(sw, set())
    load0 = os.getloadavg()[0]
    runner.warm(sw.base_text, sw.fixed, sw.controllers)
    parts: dict = {}

    def timed(name, fn):
        c = time.thread_time()
        out = fn()
        parts.setdefault(name, []).append(time.thread_time() - c)
        return out

    with shared.using(runner.MEMO):
        for t in todo:
            c0 = time.thread_time()
            s = timed("load", lambda: scenarios.load(runner.base_file(t["base_text"]), t["overrides"], None,
                                                     controllers=[t["controller"]]))
            p = timed("prepare", lambda: s.prepare(t["controller"]))
            pilot, est = p.timing.get("pilot_loop_cpu_s", 0.0), p.timing.get("estimate_cpu_s", 0.0)
            parts.setdefault("  pilot loop", []).append(pilot)
            parts.setdefault("  estimate", []).append(est)
            parts.setdefault("  prepare python", []).append(parts["prepare"][-1] - pilot - est)
            r = timed("run", lambda: s.run_prepared(p, copy_signals=False))
            parts.setdefault("  loop", []).append(p.timing["loop_cpu_s"])
            parts.setdefault("  run python", []).append(parts["run"][-1] - p.timing["loop_cpu_s"])
            timed("metrics", lambda: record(r, s.name))
            total = time.thread_time() - c0
            parts.setdefault("total", []).append(total)
            parts.setdefault("python (total - compiled)", []).append(total - pilot - est - p.timing["loop_cpu_s"])
            parts.setdefault("substeps", []).append(p.options.substeps)
    print(f"sweep_case_cost: {len(todo)} cases, {args.substeps or 'auto'} substeps, medians of cases "
          f"{args.skip}..{len(todo) - 1}, CPU time [ms]; load average {load0:.2f} at the start, "
          f"{os.getloadavg()[0]:.2f} at the end")
    for name, xs in parts.items():
        xs = xs[args.skip:]
        if name == "substeps":
            print(f"  {name:28s} {sorted(set(xs))}")
        else:
            print(f"  {name:28s} {statistics.median(xs) * 1e3:9.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
