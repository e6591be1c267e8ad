"""Tests of linmotor.plant.sensors: quantization, noise, the velocity estimate and its timing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from linmotor.plant.actuator import Actuator
from linmotor.control import PIDFF
from linmotor.plant import CoggingHarmonics, Friction, Motor, Plant
from linmotor.kernels import iir_step, quantize
from linmotor.plant.sensors import Encoder
from linmotor.sim import simulate
from linmotor.plant.stage import Stage

from helpers import DCARC_REF, ZERO_REF, Sequence  # noqa: E402


def _slack(x, q):
    """Rounding slack of q * floor(x/q + 1/2): a few ulps of max(|x|, q)."""
    return 8 * np.finfo(float).eps * np.maximum(np.abs(x), q)


# --------------------------------------------------------------------------- quantization
@settings(max_examples=500, deadline=None)
@given(
    x=st.floats(-10.0, 10.0, allow_nan=False),
    q=st.sampled_from([1e-9, 20e-9, 0.5e-6, 1e-6, 1e-3]) | st.floats(1e-9, 1e-3),
)
def test_quantize_within_half_step(x, q):
    y = quantize(x, q)
    assert abs(y - x) <= q / 2 + _slack(x, q)
    assert abs(y / q - round(y / q)) < 1e-6  # a multiple of q


def test_quantize_zero_resolution_is_identity():
    x = np.random.default_rng(0).normal(size=100)
    assert all(quantize(xi, 0.0) == xi for xi in x)


def test_quantize_rounds_half_up():
    q = 0.5e-6
    assert quantize(0.26e-6, q) == q and quantize(0.24e-6, q) == 0.0
    assert quantize(-0.26e-6, q) == -q and quantize(-0.24e-6, q) == 0.0


def test_measured_position_within_half_count_in_closed_loop():
    """DCARC-like stage under PID, 0.5 um encoder, no noise: |y_k - x(t_k)| <= q/2 at every sample."""
    q = 0.5e-6
    cog = CoggingHarmonics(0.05, (1.38, 2.76), (0.3, 1.0))
    stage = Stage(Plant(Motor.from_normalized(0.1, 0.2, 69.0), (cog, Friction(fc=6.9))), Encoder(q), Actuator(10.0))
    res = simulate(stage, PIDFF(kp=16000, kd=50, ki=300000, mass_ff=0.1, viscous_ff=0.2), DCARC_REF, 0.3)
    err = np.abs(res.y - res.x)
    assert np.all(err <= q / 2 + _slack(res.x, q)), err.max()
    assert err.max() > 0.4 * q  # the check is not vacuous
    np.testing.assert_allclose(res.y / q, np.round(res.y / q), atol=1e-6)


def test_ideal_encoder_reads_true_position():
    stage = Stage(Plant(Motor(1.0), x0=0.123, v0=0.4), Encoder(0.0))
    res = simulate(stage, Sequence(np.ones(100)), ZERO_REF, 0.02)
    np.testing.assert_array_equal(res.y, res.x)


# --------------------------------------------------------------------------- noise
def test_noise_added_before_quantization_from_seeded_generator():
    q, sd, seed, n = 1e-9, 1e-7, 42, 500
    stage = Stage(Plant(Motor(1.0), x0=0.01), Encoder(q, noise_std=sd, seed=seed))
    res = simulate(stage, Sequence(np.zeros(n)), ZERO_REF, n * 2e-4)
    noise = np.random.default_rng(seed).normal(0.0, sd, n)
    assert np.all(np.abs(res.y - (res.x + noise)) <= q / 2 + _slack(res.x, q))


def test_noise_same_seed_same_sequence():
    a = Encoder(1e-6, noise_std=1e-6, seed=3).noise(1000)
    b = Encoder(1e-6, noise_std=1e-6, seed=3).noise(1000)
    c = Encoder(1e-6, noise_std=1e-6, seed=4).noise(1000)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.std(a) == pytest.approx(1e-6, rel=0.1)
    np.testing.assert_array_equal(Encoder(1e-6).noise(1000), np.zeros(1))


# --------------------------------------------------------------------------- velocity estimate
def test_velocity_is_backward_difference_at_t_minus_half_ts():
    """Constant acceleration a: (x_k - x_{k-1})/Ts is exactly v(t_k - Ts/2); v_0 = 0."""
    Ts, a, v0 = 2e-4, 0.5, 0.3
    stage = Stage(Plant(Motor(2.0, kf=1.0), v0=v0), Encoder(0.0))  # u = 1 V: a = 0.5 m/s^2
    res = simulate(stage, Sequence(np.ones(200)), ZERO_REF, 200 * Ts, Ts=Ts)
    assert res.v_meas[0] == 0.0  # no earlier sample, even though v(0) = 0.3 m/s
    np.testing.assert_array_equal(res.v_meas[1:], (res.y[1:] - res.y[:-1]) / Ts)
    t = res.t[1:]
    np.testing.assert_allclose(res.v_meas[1:], v0 + a * (t - Ts / 2), rtol=1e-9)
    # against the velocity at t_k it lags by a Ts / 2
    np.testing.assert_allclose(res.v[1:] - res.v_meas[1:], a * Ts / 2, rtol=1e-6)


def test_quantized_velocity_is_difference_of_counts():
    q, Ts = 0.5e-6, 2e-4
    stage = Stage(Plant(Motor(2.0, kf=1.0), v0=0.01), Encoder(q))
    res = simulate(stage, Sequence(np.zeros(100)), ZERO_REF, 100 * Ts, Ts=Ts)
    counts = np.diff(np.round(res.y / q))
    np.testing.assert_allclose(res.v_meas[1:], counts * q / Ts, rtol=1e-9)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_velocity_filter_matches_scipy_lfilter(order):
    Ts = 2e-4
    enc = Encoder(0.0, velocity_cutoff=300.0, velocity_filter_order=order)
    u = np.sin(np.arange(400) * 0.05)
    res = simulate(Stage(Plant(Motor(1.0), v0=0.2), enc), Sequence(u), ZERO_REF, 400 * Ts, Ts=Ts)
    raw = np.concatenate(([0.0], np.diff(res.y) / Ts))
    b, a = signal.butter(order, 300.0, fs=1.0 / Ts)
    np.testing.assert_allclose(res.v_meas, signal.lfilter(b, a, raw), rtol=1e-10, atol=1e-13)


def test_iir_step_matches_lfilter():
    b, a = signal.butter(3, 0.2)
    x = np.random.default_rng(9).normal(size=300)
    zi = np.zeros(3)
    y = np.array([iir_step(xi, b, a, zi) for xi in x])
    np.testing.assert_allclose(y, signal.lfilter(b, a, x), rtol=1e-12, atol=1e-14)


def test_velocity_filter_cutoff_above_nyquist():
    with pytest.raises(ValueError, match=r"^velocity_cutoff = .*Nyquist"):
        Encoder(velocity_cutoff=3000.0).velocity_filter(2e-4)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(resolution=-0.5e-6), "resolution"),
        (dict(resolution=float("nan")), "resolution"),
        (dict(resolution=math.inf), "resolution"),
        (dict(noise_std=-1e-9), "noise_std"),
        (dict(noise_std=float("nan")), "noise_std"),
        (dict(seed=-1), "seed"),
        (dict(seed=1.5), "seed"),
        (dict(velocity_cutoff=0.0), "velocity_cutoff"),
        (dict(velocity_cutoff=float("inf")), "velocity_cutoff"),
        (dict(velocity_cutoff=100.0, velocity_filter_order=0), "velocity_filter_order"),
    ],
)
def test_bad_encoder_parameters(kw, name):
    with pytest.raises(ValueError, match=rf"^{name} = "):
        Encoder(**kw)


def test_integral_valued_float_seed_accepted():
    assert Encoder(noise_std=1e-6, seed=5.0).seed == 5
    np.testing.assert_array_equal(Encoder(noise_std=1e-6, seed=5.0).noise(10), Encoder(noise_std=1e-6, seed=5).noise(10))
