"""Regression tests of the DCARC paper's Section V in simulation (Case 1 full length, Cases 2/3 short)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from linmotor import scenarios
from linmotor.control import registry
from linmotor.metrics import l2
from linmotor.papers import dcarc as paper
from linmotor.sim import simulate

NAMES = ["dcarc-case1-set1", "dcarc-case1-set2", "dcarc-case2", "dcarc-case2-payload"] + [
    f"dcarc-case3-{v}{p}" for v in ("v0.02", "v0.002", "v0.0002") for p in ("", "-payload")]


@pytest.fixture(scope="module")
def case1():
    out = {}
    for setn in ("set1", "set2"):
        sc = scenarios.load(f"dcarc-case1-{setn}")
        out[setn] = {c.name: sc.run(c.name) for c in sc.controllers}
    return out


def L2(r):
    return l2(r.e) * 1e6


def test_builtin_scenarios_exist_and_load():
    names = scenarios.builtin_names()
    for n in NAMES:
        assert n in names
        sc = scenarios.load(n)
        assert sc.paper == "dcarc" and sc.options.Ts == 2e-4 and sc.stage.actuator.u_max == 10.0
        ctrl = {c.name for c in sc.controllers}
        assert ({"PID", "DCARC1", "DCARC2"} <= ctrl) if "case3" not in n else ("DCARC1" in ctrl)
        assert sc.stage.encoder.resolution == (2e-8 if "case3" in n else 0.5e-6)
    assert scenarios.load("dcarc-case1-set1").duration >= 8 * 2 * math.pi / 5 - 1e-9


def test_case1_set1_orderings(case1):
    r = case1["set1"]
    pid, d1, d2 = L2(r["PID"]), L2(r["DCARC1"]), L2(r["DCARC2"])
    assert 1.5 * d1 <= pid and 1.5 * d1 <= d2
    assert abs(d2 - pid) <= 0.3 * pid


def test_case1_set2_orderings(case1):
    pid1 = L2(case1["set1"]["PID"])
    r = case1["set2"]
    pid, d1, d2 = L2(r["PID"]), L2(r["DCARC1"]), L2(r["DCARC2"])
    assert pid > pid1
    assert d1 < d2 < pid


def test_case1_set1_cogging_estimates_within_10_percent(case1):
    r = case1["set1"]["DCARC1"]
    truth = paper.true_theta("dcarc-case1-set1")
    for k in ("Ar1s", "Ar1c", "Ar2s", "Ar2c", "Ar3s", "Ar3c"):
        assert abs(r.signals[k][-1] - truth[k]) <= 0.1 * abs(truth[k]), k


def test_theta_inside_bounds_every_sample(case1):
    for setn in ("set1", "set2"):
        for name in ("DCARC1", "DCARC2", "DCARC1-fast"):
            r, c = case1[setn][name], registry.make(name)
            th = np.column_stack([r.signals[k] for k in c.theta_names])
            assert np.all(th >= np.array(c.theta_min)) and np.all(th <= np.array(c.theta_max))


def test_last_period_l2_fast_variant(case1):
    """Beyond the paper: last-period L2 of DCARC1-fast <= 0.5 um (set 1) and <= 1.0 um (set 2)."""
    assert paper.last_period_l2_um(case1["set1"]["DCARC1-fast"]) <= 0.5
    assert paper.last_period_l2_um(case1["set2"]["DCARC1-fast"]) <= 1.0
    # the paper's DCARC1 (raw velocity, gamma_M = 1) does not reach it in set 2
    assert paper.last_period_l2_um(case1["set2"]["DCARC1"]) > 1.0


def test_velocity_timing_options_set1():
    """The raw backward difference (velocity at t - Ts/2) costs L2; the error difference and eq (37) fix it."""
    sc = scenarios.load("dcarc-case1-set1")
    out = {}
    for vel, ad in (("raw", "p"), ("error_difference", "p"), ("raw", "integration_by_parts")):
        c = registry.make("DCARC1", velocity=vel, adaptation=ad)
        r = simulate(sc.stage, c, sc.reference, 6.0, sc.options)
        out[(vel, ad)] = paper.last_period_l2_um(r)
    raw = out[("raw", "p")]
    assert out[("error_difference", "p")] < 0.6 * raw
    assert out[("raw", "integration_by_parts")] < 0.6 * raw
    assert out[("error_difference", "p")] <= 0.5


def test_case2_short_dcarc_beats_pid_with_payload():
    sc = scenarios.load("dcarc-case2-payload")
    res = {n: sc.run(n, duration=1.3) for n in ("PID", "DCARC1")}
    assert L2(res["DCARC1"]) < L2(res["PID"])
    assert "constant_speed" in res["PID"].windows


def test_case3_short_runs():
    sc = scenarios.load("dcarc-case3-v0.02")
    r = sc.run("DCARC1", duration=5.3)
    m = r.metrics()
    assert m["e_max_um"] < 10.0 and m["constant_speed_e_max_um"] < 3.0


def test_reproduce_quick(tmp_path):
    msgs = []
    rep = paper.reproduce(tmp_path, duration=0.3, progress=msgs.append)
    assert rep.paper == "dcarc" and len(rep.records) >= 20 and msgs
    t1 = rep.sections[0].tables[0].frame
    assert t1.loc["PID", "L2[e] paper [um]"] == 5.5050 and t1.loc["DCARC1", "e_M paper [um]"] == 7.5479
    for s in rep.sections:
        for f in s.figures:
            assert f.png.exists()
