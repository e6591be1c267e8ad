"""Long runs of PADOB (robust, default) vs PADOB-paper: 200 s = 100 periods, both cases
(and Case 1 with a one-sample computation delay).

Prints, for each run, the per-period max error every 10 periods, the minimum over all
periods, the maximum over the last 10, their ratio (criterion: <= 1.5 for the default
PADOB), and the peak input over the first and the last 10 periods.

    .venv/bin/python benchmarks/bench_padob_long.py [duration_s]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from linmotor import scenarios
from linmotor.metrics import per_period_max

#: the stated bound of the default PADOB's peak input over the whole run [N]
U_BOUND = 100.0


def long_run(case: int, controller: str, duration: float = 200.0, overrides: dict | None = None) -> dict:
    sc = scenarios.load(f"padob-case{case}", overrides)
    t0 = time.perf_counter()
    r = sc.run(controller, duration)
    wall = time.perf_counter() - t0
    P = r.period
    pm = np.array(per_period_max(r.t, r.e, P, r.duration)) * 1e6
    up = np.array([np.max(np.abs(r.u[(r.t >= i * P) & (r.t < (i + 1) * P)])) for i in range(pm.size)])
    return {
        "case": case, "controller": controller, "per_period_um": pm, "min_um": float(pm.min()),
        "last10_max_um": float(pm[-10:].max()), "ratio": float(pm[-10:].max() / pm.min()),
        "u_peak_first10": float(up[:10].max()), "u_peak_last10": float(up[-10:].max()),
        "u_peak": float(up.max()), "wall_s": wall,
    }


def main(duration: float = 200.0) -> list[dict]:
    out = []
    for case in (1, 2):
        for ctrl in ("PADOB", "PADOB-paper"):
            d = long_run(case, ctrl, duration)
            out.append(d)
            ok = ""
            if ctrl == "PADOB":
                ok = "PASS" if d["ratio"] <= 1.5 and d["u_peak"] <= U_BOUND else "FAIL"
            print(f"Case {case} {ctrl:12s} min {d['min_um']:7.3f} um  last-10 max {d['last10_max_um']:8.3f} um  "
                  f"ratio {d['ratio']:6.2f}  |u| peak first10 {d['u_peak_first10']:7.1f} N  last10 "
                  f"{d['u_peak_last10']:7.1f} N  ({d['wall_s']:.1f} s wall) {ok}")
            print("    every 10th period [um]:", np.array2string(d["per_period_um"][::10], precision=2))
    print("With a one-sample computation delay (sim.delay = 1), Case 1:")
    for ctrl in ("PADOB", "PADOB-paper"):
        d = long_run(1, ctrl, duration, {"sim.delay": 1})
        out.append(d)
        print(f"Case 1 {ctrl:12s} delay 1: min {d['min_um']:7.3f} um  last-10 max {d['last10_max_um']:8.3f} um  "
              f"ratio {d['ratio']:6.2f}  |u| peak last10 {d['u_peak_last10']:7.1f} N")
    return out


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 200.0)
