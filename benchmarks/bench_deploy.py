"""The deployed DCARC1: its exported C step's time per call on this machine (median of 1e5 calls,
and callgrind's instruction count when valgrind is installed), the runtime's cost per call from
Python (median of 9 replays of a 2 s run, 10 000 calls each) and what single precision changes in
L2[e] over the 2 s (float32 C run against the double run). Prints one line:

    deploy: controller=DCARC1 c_ns_per_step=... runtime_us_per_call=... float32_dL2_um=...

Run: .venv/bin/python benchmarks/bench_deploy.py [--scenario NAME] [--controller NAME]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import linmotor as lm
from linmotor.deploy.bench import bench
from linmotor.deploy.precision import precision_change

DURATION = 2.0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="dcarc-case1-set1")
    ap.add_argument("--controller", default="DCARC1")
    a = ap.parse_args()
    s = lm.load_scenario(a.scenario)
    c = bench(s, a.controller)
    res = s.run(a.controller, DURATION)
    ctrl = lm.runtime(s, a.controller, duration=DURATION)
    ys = [float(y) for y in res.y]
    ts = [k * ctrl.Ts for k in range(len(ys))]
    step = ctrl.step
    per_call = []
    for _ in range(9):
        ctrl.reset()
        t0 = time.perf_counter()
        for y, t in zip(ys, ts):
            step(y, t)
        per_call.append((time.perf_counter() - t0) / len(ys))
    us = statistics.median(per_call) * 1e6
    ch = precision_change(s, a.controller, DURATION, double=res)
    ins = c["instructions_per_step"]
    print(f"bench_deploy: {a.scenario}, {a.controller}; load {os.getloadavg()[0]:.2f}; C step "
          f"{c['ns_per_step']:.1f} ns (median of {c['calls']} calls)"
          + (f", {ins:.0f} instructions (callgrind)" if ins is not None else "")
          + f"; object .text {c['object'].get('text', 0)} B; runtime {us:.2f} us per call from Python "
          f"(median of 9 x {len(ys)}); float32: L2[e] {ch['L2_um']:.5g} -> {ch['L2_float32_um']:.5g} um")
    print(f"deploy: controller={a.controller} c_ns_per_step={c['ns_per_step']:.1f} runtime_us_per_call={us:.2f} "
          f"float32_dL2_um={ch['dL2_um']:.2g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
