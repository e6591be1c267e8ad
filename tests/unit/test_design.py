"""Controllers designed from the plant (linmotor.design): the rules reproduce the papers' gains on
the papers' stages, scale with the bandwidth, and give the requested crossover on a stage that is
not a paper's (docs/examples/my-stage.toml: 2.4 kg, kf = 35 N/A, 10 kHz, one sample of delay)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from helpers import ROOT

import linmotor as lm
from linmotor import design as D
from linmotor.control import registry
from linmotor.control.arc import PAPER_GAMMA, PAPER_THETA_MAX, PAPER_THETA_MIN
from linmotor.design import pattern as PT

MY_STAGE = str(ROOT / "docs" / "examples" / "my-stage.toml")


@pytest.fixture(scope="module")
def paper():
    return lm.load_scenario("dcarc-case1-set1", controllers=())


@pytest.fixture(scope="module")
def mine():
    return lm.load_scenario(MY_STAGE, controllers=())


def test_the_pattern_is_the_papers_poles_and_gains():
    p = PT.poles(PT.W_PAPER)
    assert np.allclose(sorted(p.real), [-240.0, -240.0, -19.9], atol=0.1)
    assert np.allclose(sorted(np.abs(p.imag)), [0.0, 304.7, 304.7], atol=0.1)
    g = PT.arc_gains(0.1, 500.0)
    assert (g["k1"], g["ks"], g["gamma5"], g["kp"], g["ki"], g["kd"]) == pytest.approx(
        (300.0, 50.0, 1000.0, 16000.0, 300000.0, 50.0), rel=1e-12)
    # the continuous loop of the pattern crosses over at x_c w: |L(j x_c w)| = 1 at any w and M
    for s in PT.STRUCTURES:
        w = 123.0
        assert abs(PT.loop_response(s, 3.7, w, 1j * PT.crossover_ratio(s) * w)) == pytest.approx(1.0, rel=1e-9)


def test_pid_on_the_papers_stage_at_its_bandwidth_is_the_papers(paper):
    d = D.pid(paper)
    assert (d.params["kp"], d.params["ki"], d.params["kd"]) == pytest.approx((16000.0, 300000.0, 50.0), rel=5e-4)
    assert (d.params["mass_ff"], d.params["viscous_ff"], d.params["coulomb_ff"]) == pytest.approx((0.1, 0.2, 0.1))
    assert (d.pattern["k1"], d.pattern["ks"], d.pattern["gamma5"]) == pytest.approx((300.0, 50.0, 1000.0), rel=5e-4)
    # the paper's bandwidth, asked for explicitly, gives the same design
    again = D.pid(paper, bandwidth=d.bandwidth_hz)
    assert again.params["kp"] == pytest.approx(16000.0, rel=1e-9)
    assert d.build() == registry.make("PID")


@pytest.mark.parametrize("name", ["DCARC1", "DCARC2", "DCARC1-fast", "ARC"])
def test_adaptive_designs_on_the_papers_stage_are_the_presets(paper, name):
    d = D.design(name, paper)
    assert (d.params["k1"], d.params["ks1"], d.params["gamma"][-1]) == pytest.approx((300.0, 50.0, 1000.0), rel=5e-4)
    assert d.params["theta_min"] == pytest.approx(list(PAPER_THETA_MIN))
    assert d.params["theta_max"] == pytest.approx(list(PAPER_THETA_MAX))
    assert d.params["theta0"] == pytest.approx([0.1, 0.2, 0.1] + [0.0] * 7)
    assert (d.params["epsilon"], d.params["delta_d"]) == pytest.approx((2.0, 0.15))
    assert d.build() == registry.make(name)   # every parameter the preset's
    if name == "DCARC1":
        assert d.params["gamma"] == pytest.approx(list(PAPER_GAMMA))


@pytest.mark.parametrize("name", ["DOB", "PI-DOB", "PADOB"])
def test_dob_designs_on_the_padob_stage_are_the_presets(name):
    sc = lm.load_scenario("padob-case1", controllers=())
    d = D.design(name, sc)
    preset = registry.make(name, Mn=d.params["Mn"], Bn=d.params["Bn"])
    assert d.params["Mn"] == 12.0 and d.params["Bn"] == pytest.approx(72.38 + 1.0)   # motor B + the friction's b
    assert d.build() == preset


def test_the_gains_scale_with_the_bandwidth_and_the_mass(mine):
    a, b = D.pid(mine, 30.0), D.pid(mine, 60.0)
    assert b.rate == pytest.approx(2 * a.rate)
    assert b.params["kd"] == pytest.approx(2 * a.params["kd"])
    assert b.params["kp"] == pytest.approx(4 * a.params["kp"])
    assert b.params["ki"] == pytest.approx(8 * a.params["ki"])
    assert a.params["mass_ff"] == pytest.approx(2.4 / 35.0)
    assert a.params["kd"] == pytest.approx(2.4 / 35.0 * a.rate)   # ks = M w


@pytest.mark.parametrize("name", list(D.CONTROLLERS))
def test_each_design_crosses_over_at_the_requested_bandwidth_on_a_stage_of_its_own(mine, name):
    """2.4 kg, kf = 35 N/A, 10 kHz, delay 1: the loop model as simulated crosses over within 10 % of
    the requested bandwidth, with a phase margin of 30 degrees or more."""
    for bw in (30.0, 60.0):
        d = D.design(name, mine, bw)
        loop = D.loop_check(d, mine.stage, mine.options)
        assert loop["closed_loop_stable"], (name, bw, loop)
        assert abs(loop["crossover_hz"] / bw - 1) < 0.10, (name, bw, loop)
        assert loop["phase_margin_deg"] >= 30.0, (name, bw, loop)


def test_the_adaptive_bounds_follow_the_plant_and_harmonics(mine):
    d = D.dcarc1(mine, 40.0, harmonics=2)
    n = 4 + 2 * 2
    assert all(len(d.params[k]) == n for k in ("theta0", "theta_min", "theta_max", "gamma"))
    M = 2.4 / 35.0
    assert d.params["theta_min"][0] == pytest.approx(0.8 * M) and d.params["theta_max"][0] == pytest.approx(2 * M)
    amp = 1.6 / 35.0                                  # the largest cogging amplitude, in input units
    assert d.params["theta_max"][3] == pytest.approx(2.5 * amp)
    assert d.params["theta_max"][-1] == pytest.approx(0.05 * 8.0)   # 5 % of u_max
    assert d.params["pitch"] == 0.024
    assert d.params["gamma"][-1] == pytest.approx(d.pattern["gamma5"])
    assert d.params["gamma"][0] == pytest.approx(d.pattern["gamma5"] / 1000.0)
    d.build()


def test_a_plant_without_cogging_or_friction_gets_zero_harmonics_and_bounds_from_its_mass():
    stage = lm.Stage(lm.Plant(lm.Motor(2.0, kf=10.0)), lm.Encoder(1e-6))
    d = D.dcarc1(stage, 50.0)
    assert d.params["harmonics"] == 0 and "pitch" not in d.params
    assert any("harmonics = 0" in n for n in d.notes)
    M = 0.2
    assert d.params["theta_min"][1:3] == [0.0, 0.0]
    assert d.params["theta_max"][1:3] == pytest.approx([3.5 * M, 1.5 * M])
    assert d.params["theta_max"][-1] == pytest.approx(5.0 * M)   # no u_max: 0.5 per 0.1 of M
    d.build()
    with pytest.raises(ValueError, match="pitch = None is invalid with harmonics = 2"):
        D.dcarc1(stage, 50.0, harmonics=2)


def test_a_motion_estimate_is_the_nominal_plant(mine):
    rec = {"units": "N", "kf": 35.0, "mass": 2.5, "viscous": 7.0, "coulomb": -0.3, "bias": 0.5,
           "cogging": {"pitch": 0.024, "harmonics": [1], "amplitudes": [1.0], "phases": [0.0]}, "Ts": 1e-4}
    est = D.from_estimate(rec)
    assert est.M == pytest.approx(2.5 / 35.0) and est.Af == 0.0 and est.notes
    nom = D.with_estimate(D.from_stage(mine.stage, mine.options), est)
    assert (nom.M, nom.B, nom.cogging, nom.u_max, nom.delay) == pytest.approx(
        (2.5 / 35.0, 7.0 / 35.0, 1.0 / 35.0, 8.0, 1))
    # an SI estimate of a force input (kf 1) goes into the stage's input unit with the stage's kf
    si = D.with_estimate(D.from_stage(mine.stage), D.from_estimate({**rec, "kf": 1.0}))
    assert si.M == pytest.approx(2.5 / 35.0)
    # per volt already: taken as it is
    v = D.with_estimate(D.from_stage(mine.stage), D.from_estimate({**rec, "units": "V", "mass": 0.07}))
    assert v.M == 0.07
    assert D.pid(nom, 40.0).params["mass_ff"] == pytest.approx(2.5 / 35.0)
    for bad, words in (({**rec, "mass": -1.0}, "mass = -1.0 is invalid"), ({**rec, "units": "mm"}, "units = 'mm'"),
                       ({**rec, "cogging": {"amplitudes": [1.0]}}, "cogging = ")):
        with pytest.raises(ValueError, match=words):
            D.from_estimate(bad)


def test_bad_requests_name_the_value_and_what_is_accepted(mine):
    with pytest.raises(ValueError, match="bandwidth = -1.0 is invalid: accepted is a frequency > 0"):
        D.pid(mine, -1.0)
    with pytest.raises(ValueError, match="above the Nyquist frequency 5000 Hz; accepted is a bandwidth below"):
        D.dob(mine, 4000.0)
    with pytest.raises(ValueError, match="controller = 'LQR' is invalid: accepted is one of PID"):
        D.design("LQR", mine)
    with pytest.raises(ValueError, match="plant = str is invalid"):
        D.pid("my-stage")
    d = D.padob(mine, 150.0)   # its Q-filter at 232 Hz: less than 25 times below Nyquist, a note says so
    assert d.params["q_bandwidth"] > 5000.0 / 25 and any("25 times below the Nyquist" in n for n in d.notes)
    assert d.params["learning_taps"] % 2 == 1 and d.params["learning_cutoff"] < 5000.0
    assert not D.padob(mine, 60.0).notes
    assert math.isclose(d.params["K1"] + d.params["K2"], d.params["K0"])
