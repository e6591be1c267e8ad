"""The table of docs/timing.md: what ``substeps = 'auto'`` chooses on every built-in scenario.

For each scenario (its first controller, or ``--controller``), the whole run with
``substeps = 'auto'`` (tolerance 1 nm), then:

* ``estimate``: the estimate the choice rests on (RunInfo.substeps_auto.estimate_m);
* ``measured``: the position error per sample interval of the chosen count along the whole run,
  against 40 substeps (each recorded interval integrated again from its state under its input:
  linmotor.sim.accuracy.interval_error);
* ``closed loop``: the same run with 40 substeps: max |x_auto - x_40| over the run and the
  difference of the RMS tracking error (in closed loop with a quantizing encoder these are the
  loop's sensitivity to a sub-count difference, see docs/timing.md);
* the loop time of the run and of the pilot run plus the estimate (``choose_s``).

Run: ``python benchmarks/auto_substeps_table.py`` (prints a Markdown table and the load average).
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time

import numpy as np


def ext_grid(stage, n, opt):
    ext = stage.plant.external
    if not ext.time_varying:
        return lambda nsub: np.array([float(ext.bias)])
    return lambda nsub: ext.sample(np.arange(2 * nsub * n + 1) * (0.5 * opt.Ts / nsub))


def main() -> int:
    from linmotor import scenarios
    from linmotor.scenarios.builtin import builtin_names
    from linmotor.sim import accuracy, simulate

    print(f"load average at the start: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print("| scenario | controller | substeps | estimate [m] | measured vs 40 [m] | closed loop max abs(x - x_40) [um] "
          "| closed loop diff e_rms [um] | loop [s] | choose [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in builtin_names():
        sc = scenarios.load(name)
        c = sc.controllers[0]
        opt = dataclasses.replace(sc.options, substeps="auto")
        t0 = time.perf_counter()
        r = simulate(sc.stage, c, sc.reference, sc.duration, opt)
        total = time.perf_counter() - t0
        a = r.info.substeps_auto
        cp = sc.stage.plant.compile()
        meas = accuracy.interval_error(r.state, r.u, sc.stage.plant, cp, opt, ext_grid(sc.stage, len(r.u), opt),
                                       r.info.substeps, 40)
        r40 = simulate(sc.stage, c, sc.reference, sc.duration, dataclasses.replace(opt, substeps=40))
        dx = float(np.max(np.abs(r.x - r40.x)))
        drms = abs(r.metrics()["e_rms_um"] - r40.metrics()["e_rms_um"])
        print(f"| {name} | {c.name} | {r.info.substeps} | {a['estimate_m']:.2g} | {meas:.2g} | {dx * 1e6:.3g} "
              f"| {drms:.2g} | {r.info.sim_wall_s:.3f} | {total - r.info.sim_wall_s:.3f} |", flush=True)
    print(f"load average at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
