"""Unit tests of linmotor.control.arc and linmotor.control.projection (DCARC paper)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from linmotor.control import registry
from linmotor.control.arc import (ARC, DCARC, PAPER_GAMMA, PAPER_THETA_MAX, PAPER_THETA_MIN, SIGNALS, arc_step,
                                  condition_32, dcarc_gains_from_pid, pid_gains_from_dcarc, theta_names)
from linmotor.control.base import ControlContext
from linmotor.control.projection import check_bounds, proj, projected_update
from linmotor.reference import Sinusoid


def _ctx():
    return ControlContext(Ts=2e-4, n_samples=10, reference=Sinusoid(0.1, 5.0), y0=0.0)


def test_gain_mapping_eqs_40_41():
    g = pid_gains_from_dcarc(300.0, 50.0, 1000.0)
    assert g == {"kp": 16000.0, "ki": 300000.0, "kd": 50.0}
    back = dcarc_gains_from_pid(16000.0, 300000.0, 50.0)
    assert back["k1"] == pytest.approx(300.0) and back["ks"] == 50.0 and back["gamma5"] == pytest.approx(1000.0)
    assert dcarc_gains_from_pid(16000.0, 300000.0, 50.0, root="smaller")["k1"] == pytest.approx(20.0)
    # the PID preset uses exactly these gains
    pid = registry.make("PID")
    assert (pid.kp, pid.ki, pid.kd) == (g["kp"], g["ki"], g["kd"])


def test_condition_32():
    truth = [0.1, 0.2, 0.1, 0.0191, 0.0059, 0.0216, 0.0337, -0.0125, 0.0273, 0.02]
    ok = condition_32(50.0, 300.0, 10.0, truth)
    assert ok.holds and 30.0 < ok.ks1_required < 50.0
    # over the paper's whole box theta1max k1 = 60 > 50: (32) fails for ks1 = 50
    box = condition_32(50.0, 300.0, 10.0, PAPER_THETA_MIN, PAPER_THETA_MAX)
    assert not box.holds and box.ks1_required > 60.0
    assert condition_32(box.ks1_required + 1e-9, 300.0, 10.0, PAPER_THETA_MIN, PAPER_THETA_MAX).holds
    assert "does NOT hold" in str(box)


def test_presets_and_names():
    names = registry.presets()
    for n in ("PID", "ARC", "DCARC1", "DCARC2", "DCARC1-fast"):
        assert n in names
    d1, d2 = registry.make("DCARC1"), registry.make("DCARC2")
    assert d1.gamma == PAPER_GAMMA and d2.gamma[3:9] == (0.0,) * 6 and d2.gamma[9] == 1000.0
    assert registry.make("DCARC1", name="X", k1=200.0).name == "X"
    assert isinstance(registry.make("ARC"), ARC)
    cc = DCARC(harmonics=1, gamma=[1] * 6, theta0=[0.1, 0.2, 0.1, 0, 0, 0],
               theta_min=[0, 0, 0, -1, -1, -1], theta_max=[1, 1, 1, 1, 1, 1]).compile(_ctx())
    assert cc.signal_names == ("p", "u_a", "u_s", "u_s2", "de", "M", "B", "Af", "Ar1s", "Ar1c", "dn")
    assert theta_names(0) == ("M", "B", "Af", "dn")


@pytest.mark.parametrize("kw, words", [
    (dict(theta_min=[0.3] + list(PAPER_THETA_MIN[1:])), ["theta_min[0]", "0.3", "theta_max[0]"]),
    (dict(theta0=[0.5] + [0.2, 0.1] + [0.0] * 7), ["theta0[0]", "0.5", "[0.08, 0.2]"]),
    (dict(gamma=[-1.0] + list(PAPER_GAMMA[1:])), ["gamma[0]", "-1.0", ">= 0"]),
    (dict(k1=-3.0), ["k1", "-3.0", "> 0"]),
    (dict(ks1=-1.0), ["ks1", "-1.0", ">= 0"]),
    (dict(epsilon=0.0), ["epsilon", "0.0", "> 0"]),
    (dict(harmonics=2, gamma=[1.0] * 10), ["harmonics = 2", "gamma", "4 + 2*harmonics = 8", "theta0, theta_min, theta_max and gamma",
                                          "theta0 8, theta_min 8, theta_max 8, gamma 10"]),
    (dict(harmonics=-1), ["harmonics", "-1"]),
    (dict(velocity="central"), ["velocity", "'central'", "'raw'"]),
    (dict(adaptation="x"), ["adaptation", "'integration_by_parts'"]),
    (dict(friction_shape="sign"), ["friction_shape", "'arctan'"]),
])
def test_bad_input_names_parameter_value_range(kw, words):
    with pytest.raises(ValueError) as exc:
        DCARC(**kw)
    for w in words:
        assert w in str(exc.value)


def test_arc_rejects_integration_by_parts_and_bad_mapping():
    with pytest.raises(ValueError, match="adaptation = 'integration_by_parts' is invalid"):
        ARC(adaptation="integration_by_parts")
    with pytest.raises(ValueError, match="kp = "):
        dcarc_gains_from_pid(100.0, 300000.0, 50.0)
    with pytest.raises(ValueError, match="theta_min"):
        check_bounds([0.0, 0.0], [0.0, 1.0], [0.0, 2.0])


def test_projection_eq10_and_eq35():
    th = np.array([1.0, 0.0, -1.0])
    lo, hi = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    out = proj(th, np.array([2.0, 3.0, -4.0]), lo, hi, np.zeros(3))
    assert list(out) == [0.0, 3.0, 0.0]
    out = proj(th, np.array([-2.0, -3.0, 4.0]), lo, hi, np.zeros(3))
    assert list(out) == [-2.0, -3.0, 4.0]
    projected_update(th, np.array([5.0, 0.5, np.nan]), lo, hi)
    assert list(th) == [1.0, 0.5, -1.0]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.floats(1e-6, 1e3),
       mode=st.sampled_from([("desired", "p", "raw"), ("desired", "integration_by_parts", "raw"),
                             ("desired", "p", "error_difference"), ("state", "p", "raw")]),
       gscale=st.floats(0.0, 1e6))
def test_theta_stays_in_bounds_for_random_signals(seed, scale, mode, gscale):
    """P1 of eq (11): theta_min <= theta_hat <= theta_max at every sample, whatever the signals."""
    rng = np.random.default_rng(seed)
    reg, ad, vel = mode
    cls = ARC if reg == "state" else DCARC
    c = cls(adaptation=ad, velocity=vel, gamma=[g * gscale for g in PAPER_GAMMA])
    cc = c.compile(_ctx())
    n = c.n_params
    sig = np.zeros(len(cc.signal_names))
    lo, hi = np.array(c.theta_min), np.array(c.theta_max)
    for k in range(200):
        y, v = rng.normal() * scale, rng.normal() * scale
        ref = rng.normal(size=4) * scale
        u = arc_step(k, k * 2e-4, y, v, ref, 0.0, cc.params, cc.state, sig)
        th = SIGNALS.unpack(sig)["theta"]
        assert th.size == n
        assert np.all(th >= lo) and np.all(th <= hi), (k, th)
        assert math.isfinite(u)


def test_eq37_matches_p_based_update_for_smooth_signals():
    """With exact velocity, eq (37) and eq (35) with tau = phi_d p give nearly the same theta."""
    ref_obj = Sinusoid(0.15, 5.0, phase=-math.pi / 2, offset=0.15)
    Ts, n = 2e-4, 2000
    t = np.arange(n) * Ts
    ref = ref_obj.evaluate(t)
    e = 2e-6 * np.sin(7.0 * t) + 1e-6 * np.cos(31.0 * t)
    de = 14e-6 * np.cos(7.0 * t) - 31e-6 * np.sin(31.0 * t)
    out = []
    for ad in ("p", "integration_by_parts"):
        c = DCARC(adaptation=ad, gamma=[g * 100 for g in PAPER_GAMMA], theta_min=[-1] * 10, theta_max=[1] * 10,
                  theta0=[0.1, 0.2, 0.1] + [0] * 7)
        cc = c.compile(ControlContext(Ts=Ts, n_samples=n, reference=ref_obj, y0=0.0))
        sig = np.zeros(len(cc.signal_names))
        for k in range(n):
            arc_step(k, t[k], ref[k, 0] + e[k], ref[k, 1] + de[k], ref[k], 0.0, cc.params, cc.state, sig)
        out.append(SIGNALS.unpack(sig)["theta"])
    drift = np.abs(out[0] - np.array([0.1, 0.2, 0.1] + [0] * 7))
    assert np.max(drift) > 1e-4  # the adaptation moved
    np.testing.assert_allclose(out[1], out[0], atol=0.01 * np.max(drift))


def test_harmonics_sizes_the_preset_vectors_together():
    """harmonics = q alone resizes theta0, theta_min, theta_max and gamma of the preset (the paper's
    M, B, Af, d_n entries kept, its cogging value in each of the 2q weights)."""
    for q in (0, 1, 2, 5):
        c = registry.make("DCARC1", harmonics=q)
        assert len(c.theta0) == len(c.theta_min) == len(c.theta_max) == len(c.gamma) == 4 + 2 * q
        assert c.gamma[:3] == PAPER_GAMMA[:3] and c.gamma[-1] == PAPER_GAMMA[-1]
        assert c.theta_max[3:-1] == (0.1,) * (2 * q) and c.theta_min[-1] == -0.5
    assert registry.make("DCARC2", harmonics=2).gamma == (1.0, 10.0, 10.0, 0.0, 0.0, 0.0, 0.0, 1000.0)
    # a vector the user wrote is not resized: one message naming all four
    with pytest.raises(ValueError) as exc:
        registry.make("DCARC1", harmonics=2, theta0=[0.1, 0.2, 0.1, 0.0, 0.0, 0.0])
    msg = str(exc.value)
    assert "theta0" in msg and "theta0 6, theta_min 8, theta_max 8, gamma 8" in msg and "= 8 numbers" in msg
