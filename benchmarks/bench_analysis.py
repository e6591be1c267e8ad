"""Loop analysis and the flexible plant: how long a model, its margins and a measured FRF take,
and what a two-mass mode and a current loop cost the compiled loop. Prints figures.

Run: .venv/bin/python benchmarks/bench_analysis.py
"""

from __future__ import annotations

import statistics
import time

from linmotor import scenarios
from linmotor.analysis import loop_model, margins
from linmotor.analysis.measure import compare, measure_frf
from linmotor.plant import CurrentLoop, FlexibleMode
from linmotor.sim import simulate
from linmotor.plant.stage import Stage


def timed(f, n=5):
    f()  # warm (compilation, caches)
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def main():
    sc = scenarios.load("dcarc-case1-set1")
    pid = sc.controller("PID")
    t_model, m = timed(lambda: margins(loop_model(sc.stage, pid, sc.options)))
    print(f"bench_analysis: loop_model + margins, Case 1 PID: median of 5 = {t_model * 1e3:.1f} ms "
          f"(PM {m['phase_margin_deg']:.2f} deg at {m['crossover_hz']:.2f} Hz)")
    t_meas, meas = timed(lambda: measure_frf(sc.stage, pid, sc.options), n=3)
    c = compare(meas)
    print(f"bench_analysis: measure_frf, Case 1 PID (9 s simulated, {c['lines']} lines): median of 3 = "
          f"{t_meas:.2f} s; max |L_meas/L_model| {c['L_max_abs_db']:.3f} dB, {c['L_max_abs_deg']:.2f} deg")
    plant = sc.stage.plant
    import dataclasses

    for label, p in (("rigid", plant),
                     ("flexible 200 Hz", dataclasses.replace(plant, flexible=FlexibleMode(200.0))),
                     ("flexible + current loop", dataclasses.replace(plant, flexible=FlexibleMode(200.0),
                                                                     amplifier=CurrentLoop(3000.0)))):
        st = Stage(p, sc.stage.encoder, sc.stage.actuator)
        t, _ = timed(lambda st=st: simulate(st, pid, sc.reference, 2.0, sc.options), n=3)
        print(f"bench_analysis: simulate 2 s of Case 1 PID, {label}: median of 3 = {t * 1e3:.1f} ms "
              f"({2.0 / sc.options.Ts / t:.3g} control steps/s)")


if __name__ == "__main__":
    main()
