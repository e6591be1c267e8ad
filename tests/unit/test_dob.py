"""DOB, PI-DOB: Q-filter design, discretization, estimation, bad input."""

import math

import numpy as np
import pytest
from scipy import signal

from linmotor.control import registry
from linmotor.control.base import ControlContext
from linmotor.control.dob import DOBController, QFilter, design_dob_filters, sensitivity
from linmotor.reference import Sinusoid

TS = 2e-4


def test_binomial_and_butterworth_design():
    num, den = QFilter("binomial", 3, 100.0).tf()
    w = 2 * math.pi * 100.0
    np.testing.assert_allclose(np.roots(den), [-w] * 3, rtol=1e-4)
    assert num[-1] / den[-1] == pytest.approx(1.0)
    num, den = QFilter("butterworth", 2, 50.0).tf()
    _, h = signal.freqs(num, den, [2 * math.pi * 50.0])
    assert abs(h[0]) == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    assert QFilter("butterworth", 4, 50.0).relative_degree == 4


def test_discrete_filters_unit_dc_gain_and_zero_dc_from_position():
    f = design_dob_filters(QFilter("binomial", 3, 100.0), 12.0, 72.68, TS)
    assert f["bu"][0] == 0.0  # ZOH of a strictly proper Q: no feedthrough (u_{k-1} aligned with y_k)
    assert np.sum(f["bu"]) / np.sum(f["au"]) == pytest.approx(1.0, rel=1e-9)
    assert abs(np.sum(f["bx"])) < 1e-6 * np.sum(np.abs(f["bx"]))  # Q (Mn s^2 + Bn s): zero at DC
    # the x path approximates Q(s)(Mn s^2 + Bn s) well below Nyquist
    w = 2 * math.pi * np.array([1.0, 10.0, 50.0])
    num, den = QFilter("binomial", 3, 100.0).tf()
    _, hc = signal.freqs(np.polymul(num, [12.0, 72.68, 0.0]), den, w)
    _, hd = signal.freqz(f["bx"], f["ax"], w * TS)
    np.testing.assert_allclose(np.abs(hd), np.abs(hc), rtol=0.02)


def test_dob_estimates_a_constant_force_exactly():
    """Nominal plant, no quantization, a constant 5 N resisting force: tau_hat -> 5 N."""
    from linmotor.plant import ExternalForce, Motor, Plant
    from linmotor.plant.sensors import Encoder
    from linmotor.sim import simulate
    from linmotor.plant.stage import Stage

    stage = Stage(plant=Plant(motor=Motor(mass=12.0, viscous=72.38), external=ExternalForce(bias=-5.0)),
                  encoder=Encoder(resolution=0.0))
    c = DOBController(Mn=12.0, Bn=72.38)
    r = simulate(stage, c, Sinusoid.cosine(0.1, math.pi, 0.1), 1.0)
    assert r.signals["tau_hat"][-1] == pytest.approx(5.0, rel=1e-3)
    assert np.max(np.abs(r.e[r.t > 0.5])) < 1e-6


def test_dob_beats_no_dob_on_case1(builtin_run):
    r = builtin_run("padob-case1", "DOB", 4.0)
    tau = r.signals["tau_hat"]
    assert np.all(np.isfinite(tau))
    assert 10.0 < np.max(np.abs(tau)) < 60.0  # friction 20 N + detent + inertia errors
    assert np.max(np.abs(r.e)) < 100e-6
    pi = builtin_run("padob-case1", "PI-DOB", 20.0)  # the run tests/unit/test_padob.py reads too
    assert np.max(np.abs(pi.e[pi.t > 2])) < 100e-6


def test_presets_registered_and_overridable():
    c = registry.make("PI-DOB", Mn=10.0, Bn=60.0, name="x")
    assert (c.Mn, c.Bn, c.name) == (10.0, 60.0, "x") and c.KI > 0
    assert registry.make("DOB").KI == 0.0


def test_sensitivity_nominal_is_one_minus_q():
    q = QFilter("binomial", 3, 100.0)
    w = 2 * math.pi * np.array([1.0, 100.0, 1000.0])
    S, T = sensitivity(12.0, 72.38, 12.0, 72.38, q, w)
    num, den = q.tf()
    _, h = signal.freqs(num, den, w)
    np.testing.assert_allclose(T, np.abs(h), rtol=1e-6)
    np.testing.assert_allclose(S, np.abs(1 - h), rtol=1e-6)


@pytest.mark.parametrize("kw, words", [
    (dict(Mn=0.0), ["Mn", "0.0", "> 0"]),
    (dict(Mn=-1.0), ["Mn", "-1.0"]),
    (dict(q_order=1), ["q_order", "1", ">= 2"]),
    (dict(q_kind="custom", q_num=(1.0, 1.0), q_den=(1.0, 2.0, 1.0)), ["relative degree", ">= 2"]),
    (dict(q_kind="chebyshev"), ["q_kind", "chebyshev"]),
    (dict(K0=-1.0), ["K0", "-1.0"]),
    (dict(q_bandwidth=0.0), ["q_bandwidth", "0.0"]),
])
def test_bad_parameters_raise(kw, words):
    with pytest.raises(ValueError) as exc:
        DOBController(**kw)
    for w in words:
        assert w in str(exc.value)


def test_bandwidth_at_nyquist_raises():
    ref = Sinusoid.cosine(0.1, math.pi, 0.1)
    ctx = ControlContext(Ts=TS, n_samples=10, reference=ref, y0=0.0)
    with pytest.raises(ValueError, match=r"q_bandwidth = 2500.0 Hz is invalid.*Nyquist frequency 2500"):
        DOBController(q_bandwidth=2500.0).compile(ctx)
    DOBController(q_bandwidth=2000.0).compile(ctx)  # below Nyquist: fine
