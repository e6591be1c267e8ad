"""The tables of docs/deploy.md: per controller and paper case, the cost of the exported step
(ns per call, callgrind instructions, object and struct sizes) and what single precision changes
(L2[e], e_M, u) against the double run, over the scenario's whole duration.

    python benchmarks/deploy_table.py [--cost] [--float32] [--duration S]
"""

from __future__ import annotations

import argparse
import os
import sys

import linmotor as lm
from linmotor.deploy.bench import bench
from linmotor.deploy.precision import precision_change

CASES = {"dcarc-case1-set1": ("PID", "ARC", "DCARC1", "DCARC2", "DCARC1-fast"),
         "dcarc-case2": ("PID", "DCARC1", "DCARC2", "DCARC1-fast"),
         "padob-case1": ("DOB", "PI-DOB", "PADOB", "PADOB-paper"),
         "padob-case2": ("DOB", "PI-DOB", "PADOB", "PADOB-paper")}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cost", action="store_true")
    ap.add_argument("--float32", action="store_true")
    ap.add_argument("--duration", type=float)
    a = ap.parse_args()
    print(f"load: {os.getloadavg()[0]:.2f} (1 min)", file=sys.stderr)
    if a.cost:
        print("| controller | precision | ns per step | instructions per step | .text B | .rodata B | .data B "
              "| params B | state B |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
        for sc, names in (("dcarc-case1-set1", CASES["dcarc-case1-set1"]), ("padob-case1", CASES["padob-case1"])):
            s = lm.load_scenario(sc)
            for n in names:
                for prec in ("float64", "float32"):
                    r = bench(s, n, prec)
                    o = r["object"]
                    print(f"| {n} | {prec} | {r['ns_per_step']:.0f} | {r['instructions_per_step']:.0f} | {o['text']} "
                          f"| {o['rodata']} | {o['data']} | {r['params_bytes']} | {r['state_bytes']} |", flush=True)
    if a.float32:
        print("| scenario | controller | L2[e] um | float32 | change | e_M um | float32 | change | max abs du, closed loop "
              "| max abs du, same inputs |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        for sc, names in CASES.items():
            s = lm.load_scenario(sc)
            for n in names:
                r = precision_change(s, n, a.duration)
                print(f"| {sc} | {n} | {r['L2_um']:.4g} | {r['L2_float32_um']:.4g} | {r['dL2_um']:+.2g} | "
                      f"{r['eM_um']:.4g} | {r['eM_float32_um']:.4g} | {r['deM_um']:+.2g} | {r['du_max']:.2g} "
                      f"{r['u_unit']} | {r['du_replay_max']:.2g} {r['u_unit']} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
