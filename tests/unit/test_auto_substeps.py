"""``sim.substeps = 'auto'``: the count it picks on three built-in scenarios (the counts
docs/timing.md lists), and its step-doubling estimate against the integration error measured
along the whole run against 40 substeps (each recorded interval integrated again from its
state under its input, :func:`linmotor.sim.accuracy.interval_error`)."""

from __future__ import annotations

import numpy as np
import pytest

from linmotor import scenarios
from linmotor.sim import accuracy
from linmotor.sim.options import AUTO_SUBSTEPS, SimOptions

#: (scenario, controller, duration [s], the count docs/timing.md gives)
CASES = [
    ("dcarc-case1-set1", "DCARC1", 2.0, 16),
    ("padob-case1", "PADOB-paper", 2.5, 8),
    ("dcarc-case3-v0.0002", "PID", 2.0, 2),
]


def _ext_grid(stage, n, opt):
    ext = stage.plant.external
    if not ext.time_varying:
        return lambda nsub: np.array([float(ext.bias)])
    return lambda nsub: ext.sample(np.arange(2 * nsub * n + 1) * (0.5 * opt.Ts / nsub))


@pytest.mark.slow
@pytest.mark.parametrize("name, controller, duration, expected", CASES, ids=[c[0] for c in CASES])
def test_auto_picks_the_documented_count_and_its_estimate_bounds_the_error(name, controller, duration, expected):
    sc = scenarios.load(name)
    assert sc.options.auto
    r = sc.run(controller, duration)
    info = r.info.substeps_auto
    assert r.info.substeps == info["substeps"] == expected
    assert info["met"] and info["estimate_m"] <= info["tolerance_m"] == 1e-9
    assert list(info["estimates"]) == [str(n) for n in AUTO_SUBSTEPS]
    assert info["estimates"][str(expected)] == info["estimate_m"]
    # the error of the chosen count along the whole run, measured against 40 substeps
    opt = sc.options
    cp = sc.stage.plant.compile()
    measured = accuracy.interval_error(r.state, r.u, sc.stage.plant, cp, opt, _ext_grid(sc.stage, len(r.u), opt),
                                       expected, 40)
    assert 0.0 < measured <= info["estimate_m"], (measured, info["estimate_m"])
    # the next fewer candidate would not have met the tolerance (the choice is the fewest)
    if expected > 1:
        assert info["estimates"][str(expected // 2)] > 1e-9
    # the estimates fall as the step shrinks
    est = [info["estimates"][str(n)] for n in AUTO_SUBSTEPS]
    assert all(a >= b for a, b in zip(est, est[1:]))


def test_integer_substeps_keep_their_meaning():
    opt = SimOptions(substeps=3)
    assert not opt.auto and opt.substeps == 3 and opt.finest_substeps == 3
    assert SimOptions().auto and SimOptions().finest_substeps == AUTO_SUBSTEPS[-1]
    with pytest.raises(ValueError, match=r"^substeps = 'fast' is invalid: accepted is 'auto' or an integer >= 1"):
        SimOptions(substeps="fast")


def test_tolerance_moves_the_choice():
    """A looser tolerance never picks more substeps, a tighter one never fewer."""
    sc = scenarios.load("dcarc-case3-v0.0002")
    import dataclasses

    from linmotor.sim import simulate

    def count(tol):
        opt = dataclasses.replace(sc.options, tolerance=tol)
        return simulate(sc.stage, sc.controller("PID"), sc.reference, 0.3, opt).info.substeps

    assert count(1e-6) <= count(1e-9) <= count(1e-12)
    assert count(1e-12) > count(1e-6)


def test_doubling_errors_equal_each_pair_integrated_apart():
    """The chain integrates each step count once; its d(N) are, bit for bit, those of every pair
    (N, 2N) integrated interval by interval with ``rk4_interval`` from the recorded states."""
    from linmotor.plant.kernel import N_ANCHOR, N_WORK, rk4_interval

    sc = scenarios.load("dcarc-case1-set1")
    r = sc.run("DCARC1", 0.05)
    opt = sc.options
    cp = sc.stage.plant.compile()
    grid = _ext_grid(sc.stage, len(r.u), opt)
    counts = [1, 2, 4, 8]
    d = accuracy.doubling_errors(r.state, r.u, cp, opt, grid, counts)

    def end(k, n):
        s = np.array(r.state[k], dtype=float)
        work, anc = np.zeros((N_WORK, s.size)), np.zeros((max(cp.ti.shape[0], 1), N_ANCHOR))
        rk4_interval(s, float(r.u[k]), grid(n), 2 * n * k, n, opt.Ts / n, cp.ti, cp.pf, work, anc)
        return s[0]

    for n in counts:
        direct = max(abs(end(k, n) - end(k, 2 * n)) for k in range(len(r.u)))
        assert d[n] == direct, (n, d[n], direct)
        assert d[n] == accuracy.interval_error(r.state, r.u, sc.stage.plant, cp, opt, grid, n, 2 * n)
    assert d[1] > d[8] > 0.0
