"""The robust sweep's table (``linmotor.papers.dcarc_robust``): per controller the p50/p90/p99/max
of L2[e] (measured error) over the cases of the built-in sweep dcarc-case1-robust, the saturated
fraction, and the worst margins of the loop model over the same cases.

    python benchmarks/robust_table.py --store rb.sqlite --workers 2
    python benchmarks/robust_table.py --samples 4 --duration 0.2      # a quick check

Runs already in ``--store`` are not run again. Prints the table as Markdown, one ``robust:`` line
per controller, and the wall time with the load average (stderr).
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def main(argv=None) -> int:
    from linmotor.papers import dcarc_robust
    from linmotor.sweeps import runner
    from linmotor.sweeps.store import Store

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", default=":memory:")
    ap.add_argument("--workers", type=int, default=runner.default_workers())
    ap.add_argument("--duration", type=float, help="shorter runs (a quick check)")
    ap.add_argument("--samples", type=int, help="fewer cases (a quick check; a power of 2)")
    args = ap.parse_args(argv)

    t0, load0 = time.time(), os.getloadavg()[0]
    store = Store(args.store)
    rows = dcarc_robust.run(dcarc_robust.study(args.samples, args.duration), store, workers=args.workers)
    store.close()

    def f(x, fmt=".3g"):
        return "-" if x is None else f"{x:{fmt}}"

    print("| controller | cases | L2[e] p50 [µm] | p90 | p99 | max | saturated (max) | worst PM [°] | "
          "worst GM [dB] | max \\|S\\| [dB] | cases with PM < 30° or \\|S\\| > 6 dB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['controller']} | {r['cases']} | {f(r['p50'])} | {f(r['p90'])} | {f(r['p99'])} | {f(r['max'])} | "
              f"{f(r['saturated_max'])} | {f(r['worst_pm'], '.1f')} | {f(r['worst_gm'], '.1f')} | "
              f"{f(r['max_s_db'], '.2f')} | {r['margin_misses']} |")
    for r in rows:
        print(f"robust: controller={r['controller']} cases={r['cases']} failed={r['failed']} p50={f(r['p50'], '.4f')} "
              f"p90={f(r['p90'], '.4f')} p99={f(r['p99'], '.4f')} max={f(r['max'], '.4f')} "
              f"sat_max={f(r['saturated_max'])} worst_pm={f(r['worst_pm'], '.2f')} "
              f"max_s_db={f(r['max_s_db'], '.2f')} misses={r['margin_misses']} unstable={r['unstable']}")
    print(f"# {time.time() - t0:.0f} s wall, load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} "
          "at the end", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
