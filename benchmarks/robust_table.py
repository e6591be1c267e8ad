"""The robust sweep's table: per controller the p50/p90/p99/max of L2[e] (measured error) over the
cases of a sweep, the saturated fraction, and the worst margins of the loop model over the same
cases (``linmotor.sweeps.margins``: the model of ``linmotor analyze`` on each case).

    python benchmarks/robust_table.py                      # dcarc-case1-robust, its controllers
    python benchmarks/robust_table.py --store rb.sqlite --workers 2 --extra PID-robust=PID-robust

``--extra NAME=PRESET`` adds a controller: the sweep's first controller with that preset (its
records are labelled NAME). Runs already in ``--store`` are not run again (the sweep store).
Prints one line per controller (``robust:`` lines) and the table as Markdown.
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def main(argv=None) -> int:
    import numpy as np

    from linmotor import sweeps
    from linmotor.sweeps import margins as M
    from linmotor.sweeps import runner
    from linmotor.sweeps.store import Store
    from linmotor.sweeps.tune import Evaluator, Problem

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", nargs="?", default="dcarc-case1-robust")
    ap.add_argument("--store", default=":memory:")
    ap.add_argument("--workers", type=int, default=runner.default_workers())
    ap.add_argument("--extra", action="append", default=[], metavar="NAME=PRESET")
    ap.add_argument("--duration", type=float, help="shorter runs (a quick check)")
    ap.add_argument("--samples", type=int, help="fewer cases (a quick check; sobol: a power of 2)")
    args = ap.parse_args(argv)

    t0 = time.time()
    load0 = os.getloadavg()[0]
    sw = sweeps.load(args.sweep)
    if args.duration or args.samples:
        sw = sweeps.Sweep(base=sw.config.base, controllers=list(sw.controllers), design=sw.config.design,
                          samples=args.samples or sw.config.samples, seed=sw.config.seed, name=sw.name,
                          set={**sw.fixed, **({"duration": args.duration} if args.duration else {})},
                          vary=[v.model_dump(exclude_none=True) for v in sw.config.vary])
    entries = [(c, sw, c) for c in sw.controllers]
    for e in args.extra:
        name, _, preset = e.partition("=")
        first = sw.controllers[0]
        extra_set = {**sw.fixed, f"controllers[{first}].preset": preset}
        ex = sweeps.Sweep(base=sw.config.base, controllers=[first], design=sw.config.design,
                          samples=len(sw.cases), seed=sw.config.seed, name=f"{sw.name}-{name}",
                          set=extra_set, vary=[v.model_dump(exclude_none=True) for v in sw.config.vary])
        entries.append((name, ex, first))
    store = Store(args.store)
    done = set()
    rows = []
    for label, s, ctrl in entries:
        if id(s) not in done:
            runner.run(s, store, workers=args.workers)
            done.add(id(s))
        recs = [r for r in runner.records(s, store) if r["controller"] == ctrl]
        prob = Problem(base_text=s.base_text, base_label=s.name, controller=ctrl, params=(), ranges={},
                       cases=[c.overrides for c in s.cases], start={}, plugin_dir=s.plugin_dir)
        ev = Evaluator(prob, args.workers)
        try:
            ms = ev.map(prob.tasks({}), M.case_margins)
        finally:
            ev.close()
        ok = [m for m in ms if m["status"] == "ok"]
        w = M.worst(ok) if ok else {}
        e = np.array([r["e_meas_rms_um"] for r in recs if r.get("status", "ok") == "ok"], float)
        sat = max((r["saturated_fraction"] for r in recs if r.get("status", "ok") == "ok"), default=float("nan"))
        bad = sum(1 for m in ok if not m["closed_loop_stable"] or (m["phase_margin_deg"] or 1e9) < 30
                  or (m["sensitivity_peak_db"] or 1e9) > 6)
        rows.append({"controller": label, "cases": len(recs), "failed": len(recs) - e.size,
                     "p50": np.percentile(e, 50), "p90": np.percentile(e, 90), "p99": np.percentile(e, 99),
                     "max": e.max(), "saturated_max": sat, "worst_pm": w.get("phase_margin_deg"),
                     "worst_gm": w.get("gain_margin_db"), "max_s_db": w.get("sensitivity_peak_db"),
                     "unstable": sum(1 for m in ok if not m["closed_loop_stable"]), "margin_misses": bad,
                     "no_model": len(ms) - len(ok)})
    store.close()

    def f(x, fmt=".3g"):
        return "-" if x is None else f"{x:{fmt}}"

    print("| controller | cases | L2[e] p50 [um] | p90 | p99 | max | saturated (max) | worst PM [deg] | "
          "worst GM [dB] | max \\|S\\| [dB] | cases PM < 30 or \\|S\\| > 6 dB (unstable) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['controller']} | {r['cases']} | {f(r['p50'])} | {f(r['p90'])} | {f(r['p99'])} | {f(r['max'])} | "
              f"{f(r['saturated_max'])} | {f(r['worst_pm'], '.1f')} | {f(r['worst_gm'], '.1f')} | "
              f"{f(r['max_s_db'], '.2f')} | {r['margin_misses']} ({r['unstable']}) |")
    for r in rows:
        print(f"robust: controller={r['controller']} cases={r['cases']} failed={r['failed']} p50={r['p50']:.4f} "
              f"p90={r['p90']:.4f} p99={r['p99']:.4f} max={r['max']:.4f} sat_max={r['saturated_max']:.3g} "
              f"worst_pm={f(r['worst_pm'], '.2f')} max_s_db={f(r['max_s_db'], '.2f')} misses={r['margin_misses']}")
    print(f"# {time.time() - t0:.0f} s wall, load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
