"""What limits p99 of L2[e] of a preset on the built-in sweep dcarc-case1-robust
(``linmotor.papers.dcarc_robust.limits_study``): the preset on the sweep's cases with one term of
the stage removed or fixed at a time (ideal encoder, no structural mode, no current loop, the mode
fixed at 800 Hz / 0.02, no cogging, the payload known to the feedforward); the term whose removal
lowers p99 most is the limit.

    python benchmarks/robust_limits.py --samples 64 --store lim.sqlite --workers 1
    python benchmarks/robust_limits.py --samples 4 --duration 0.2      # a quick check
    python benchmarks/robust_limits.py --case 105                      # one case of the sweep, each term

Prints the table as Markdown and the wall time with the load average (stderr).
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
    ap.add_argument("--preset", default="PID-robust")
    ap.add_argument("--store", default=":memory:")
    ap.add_argument("--workers", type=int, default=runner.default_workers())
    ap.add_argument("--duration", type=float, help="shorter runs (a quick check)")
    ap.add_argument("--samples", type=int, help="cases per term (a power of 2; default the sweep's 256)")
    ap.add_argument("--case", type=int, help="only this case of dcarc-case1-robust (its index), each term once")
    args = ap.parse_args(argv)

    t0, load0 = time.time(), os.getloadavg()[0]
    if args.case is not None:
        rows = dcarc_robust.case_limits(args.case, args.preset, args.duration)
        print(f"| {args.preset}, case {args.case}: the stage | L2[e] [µm] | change [µm] |")
        print("|---|---|---|")
        for label, e in rows:
            print(f"| {label} | {e:.3f} | {e - rows[0][1]:+.3f} |")
        print(f"# {time.time() - t0:.0f} s wall, load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} "
              "at the end", file=sys.stderr)
        return 0
    store = Store(args.store)
    rows = dcarc_robust.run(dcarc_robust.limits_study(args.preset, args.samples, args.duration), store,
                            workers=args.workers, margins=False)
    store.close()
    base = rows[0]["p99"]
    print(f"| {args.preset}: the stage | cases | L2[e] p50 [µm] | p90 | p99 | p99 change [µm] |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['controller']} | {r['cases']} | {r['p50']:.3g} | {r['p90']:.3g} | {r['p99']:.3g} | "
              f"{r['p99'] - base:+.2f} |")
    print(f"# {time.time() - t0:.0f} s wall, load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} "
          "at the end", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
