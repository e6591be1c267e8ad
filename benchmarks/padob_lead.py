"""PADOB's phase lead, measured: the memory update ``lead = m`` samples back (docs/padob.md).

For both cases of the PADOB paper (scenarios padob-case1, padob-case2, 20 s = 10 periods) and
each lead m, prints the maximum |e| in period 10 and the RMS of e over the last period (true
error, µm), and the largest per-period contraction factor ``max_w |F(w)|`` of the learning
error predicted by the loop's linear model (``< 1``: the memory converges at every frequency).
With ``--long LEADS`` it also runs 200 s (100 periods) for those leads and prints the minimum
per-period max, the maximum over the last 10 periods and their ratio (criterion: <= 1.5).

    .venv/bin/python benchmarks/padob_lead.py [--leads 0-20] [--long 0,10,20] [--delay]

The linear model: ZOH plant ``1/(M s^2 + B s)``, the backward-difference velocity, law (16)
with (17)-(18) (the current-cycle term ``-(K1 + K2) S`` included), so that the memory input w
reaches S through ``T(z)``; one period multiplies the memory's error by
``F = Q(w) (1 - (K1 + K2) T z^m)`` with Q the zero-phase learning filter.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy import signal

from linmotor import scenarios
from linmotor.control import registry
from linmotor.control.padob import learning_filter
from linmotor.metrics import per_period_max

CASES = ("padob-case1", "padob-case2")


def _leads(text: str) -> list[int]:
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi) + 1) if hi else [int(lo)])
    return out


def contraction(case: str, lead: int, delay: int = 0) -> float:
    """max over frequency of |Q (1 - K T z^lead)|, the linear model of one period of learning."""
    sc = scenarios.load(case)
    c = sc.controller("PADOB")
    Ts = sc.options.Ts
    motor = sc.stage.plant.motor
    M, B = motor.mass + motor.payload, motor.viscous
    K = c.K1 + c.K2
    q = learning_filter(c.learning_cutoff, c.learning_taps, Ts)
    h = (q.size - 1) // 2
    f = np.linspace(0.1, 0.5 / Ts, 20000)
    z = np.exp(2j * np.pi * f * Ts)
    Q = np.real(np.exp(1j * np.outer(2 * np.pi * f * Ts, np.arange(-h, h + 1))) @ q)
    num, den, _ = signal.cont2discrete(([1.0], [M, B, 0.0]), Ts, method="zoh")
    P = np.polyval(np.squeeze(num), z) / np.polyval(den, z) * z ** (-delay)
    D = (1 - 1 / z) / Ts
    C = (c.K0 + K) * (D + c.lam) + c.Mn * c.lam * D - c.Bn * D
    T = (D + c.lam) * P / (1 + P * C)
    return float(np.max(np.abs(Q * (1 - K * T * z ** lead))))


def short_run(case: str, lead: int, overrides: dict | None = None) -> dict:
    sc = scenarios.load(case, {"controllers[PADOB].params.lead": lead, **(overrides or {})})
    m = sc.run("PADOB").metrics()
    return {"max10": m["e_max_per_period_um"][9], "rms_last": m["e_rms_per_period_um"][-1]}


def long_run(case: str, lead: int, duration: float = 200.0, overrides: dict | None = None) -> dict:
    sc = scenarios.load(case, {"controllers[PADOB].params.lead": lead, **(overrides or {})})
    r = sc.run("PADOB", duration)
    pm = np.array(per_period_max(r.t, r.e, r.period, r.duration)) * 1e6
    return {"min": float(pm.min()), "last10": float(pm[-10:].max()), "ratio": float(pm[-10:].max() / pm.min()),
            "u_peak": float(np.max(np.abs(r.u)))}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--leads", default="0-20", help="leads to measure, e.g. 0-20 or 0,10,20 (default 0-20)")
    ap.add_argument("--long", default="", help="leads to run for 200 s as well (e.g. 0,10,20)")
    ap.add_argument("--delay", action="store_true", help="also with a one-sample computation delay (sim.delay = 1)")
    a = ap.parse_args(argv)
    print(f"default lead of PADOB: {registry.make('PADOB').lead}")
    print("| lead m | C1 period-10 max | C1 last-period RMS | C2 period-10 max | C2 last-period RMS | "
          "max abs(F), C1 |")
    print("|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for m in _leads(a.leads):
        r1, r2 = (short_run(c, m) for c in CASES)
        print(f"| {m} | {r1['max10']:.3f} | {r1['rms_last']:.3f} | {r2['max10']:.3f} | {r2['rms_last']:.3f} | "
              f"{contraction(CASES[0], m):.3f} |", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s wall)")
    if a.delay:
        print("With sim.delay = 1 (Case 1): | lead | period-10 max | last-period RMS | max abs(F) |")
        for m in _leads(a.leads):
            r = short_run(CASES[0], m, {"sim.delay": 1})
            print(f"| {m} | {r['max10']:.3f} | {r['rms_last']:.3f} | {contraction(CASES[0], m, 1):.3f} |", flush=True)
    if a.long:
        print("200 s: | case | lead | min over 100 periods | max over the last 10 | ratio | peak abs(u) [N] |")
        for case in CASES:
            for m in _leads(a.long):
                d = long_run(case, m)
                print(f"| {case} | {m} | {d['min']:.3f} | {d['last10']:.3f} | {d['ratio']:.2f} | {d['u_peak']:.1f} |",
                      flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
