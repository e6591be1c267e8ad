"""The flexible (two-mass) mode and the current-loop lag of the plant."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest
from scipy import signal

from linmotor.plant import CurrentLoop, FlexibleMode, Motor, Plant
from linmotor.plant.sensors import Encoder
from linmotor.sim import simulate
from linmotor.plant.stage import Stage

from helpers import ZERO_REF, Sequence

from helpers import DATA


def _reference_module():
    spec = importlib.util.spec_from_file_location("make_rigid_reference", DATA / "make_rigid_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_rigid_plant_is_bit_identical_to_the_code_before_the_new_dynamics():
    ref = np.load(DATA / "rigid_reference.npz")
    mod = _reference_module()
    runs = mod.runs()
    assert len(ref.files) == 5 * len(runs)
    for name, res in runs.items():
        for a, v in mod.arrays(res).items():
            np.testing.assert_array_equal(v, ref[f"{name}/{a}"], err_msg=f"{name}/{a}")


def _multisine(n, Ts, f_lo, f_hi, nper, amp, seed=1):
    """A periodic multisine of period nper samples on every FFT bin in [f_lo, f_hi]."""
    f = np.fft.rfftfreq(nper, Ts)
    lines = np.flatnonzero((f >= f_lo) & (f <= f_hi))
    ph = np.random.default_rng(seed).uniform(0, 2 * np.pi, lines.size)
    t = np.arange(nper) * Ts
    one = np.sum(np.cos(2 * np.pi * f[lines, None] * t + ph[:, None]), axis=0)
    one *= amp / np.max(np.abs(one))
    return np.tile(one, n // nper + 1)[:n], f[lines]


@pytest.mark.parametrize("sensor", ["motor", "load"])
def test_open_loop_resonance_and_antiresonance_at_the_stated_frequencies(sensor):
    Ts, nper = 2e-4, 10000          # 0.5 Hz lines: the 1 % tolerances are 2 and 1.5 Hz
    mode = FlexibleMode(frequency=200.0, damping=0.01, load_fraction=0.4, sensor=sensor)
    plant = Plant(Motor(mass=6.9, kf=69.0), flexible=mode)
    n = 3 * nper
    u, _ = _multisine(n, Ts, 100.0, 260.0, nper, 0.5)
    res = simulate(Stage(plant, Encoder(resolution=0.0)), Sequence(u), ZERO_REF, n * Ts, Ts=Ts, substeps=10)
    # one period per segment, the first (transient) dropped; a free mass drifts: take the
    # velocity's difference (no drift) against the input of the interval
    seg = slice(nper, None)
    vel = np.diff(res.y)[nper - 1:] / Ts
    uu = res.u[seg][: vel.size]
    f, puy = signal.csd(uu, vel, fs=1 / Ts, window="boxcar", nperseg=nper, noverlap=0)
    _, puu = signal.welch(uu, fs=1 / Ts, window="boxcar", nperseg=nper, noverlap=0)
    band = (f >= 100.0) & (f <= 260.0)
    mag = np.abs(puy[band] / puu[band])
    fb = f[band]
    i = int(np.argmax(mag))
    assert abs(fb[i] / 200.0 - 1) < 0.01, fb[i]
    if sensor == "motor":
        j = int(np.argmin(mag[: i]))
        assert abs(fb[j] / mode.antiresonance - 1) < 0.01, (fb[j], mode.antiresonance)
        assert abs(mode.antiresonance - 200.0 * math.sqrt(0.6)) < 1e-9
    else:  # the load side has no anti-resonance: the response falls monotonically below the peak
        assert np.min(mag[: i]) > 0.5 * mag[0]


def test_current_loop_lag_is_first_order_at_its_bandwidth():
    Ts = 1e-4
    plant = Plant(Motor(mass=1.0, kf=2.0), amplifier=CurrentLoop(bandwidth=500.0))
    n = 4000
    res = simulate(Stage(plant, Encoder(resolution=0.0)), Sequence(np.ones(n)), ZERO_REF, n * Ts, Ts=Ts, substeps=20)
    t = res.t
    F = res.state[:, 2]
    w = 2 * math.pi * 500.0
    np.testing.assert_allclose(F, 2.0 * (1 - np.exp(-w * t)), atol=1e-9)
    # position: the double integral of F / m
    x = 2.0 * (t ** 2 / 2 - t / w + (1 - np.exp(-w * t)) / w ** 2)
    np.testing.assert_allclose(res.x, x, atol=1e-12)


def test_flexible_solve_ivp_agrees_with_rk4():
    mode = FlexibleMode(frequency=250.0, damping=0.05, load_fraction=0.3, sensor="load")
    plant = Plant(Motor(mass=6.9, kf=69.0, viscous=13.8), flexible=mode, amplifier=CurrentLoop(2000.0))
    u = np.sin(np.arange(200) * 0.3)
    st = Stage(plant, Encoder(resolution=0.0))
    a = simulate(st, Sequence(u), ZERO_REF, 200 * 2e-4, substeps=20)
    b = simulate(st, Sequence(u), ZERO_REF, 200 * 2e-4, backend="solve_ivp")
    assert a.info.position_state == 2
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-9 * np.max(np.abs(b.y)))
    for j in range(b.state.shape[1]):
        np.testing.assert_allclose(a.state[:, j], b.state[:, j], rtol=0, atol=1e-6 * np.max(np.abs(b.state[:, j])))  # RK4, 4th order


@pytest.mark.parametrize("kw, msg", [
    (dict(frequency=200.0, damping=0.0), "damping = 0.0 is invalid"),
    (dict(frequency=200.0, damping=-0.1), "damping = -0.1 is invalid"),
    (dict(frequency=200.0, load_fraction=1.0), "load_fraction = 1.0 is invalid"),
    (dict(frequency=200.0, load_fraction=0.0), "load_fraction = 0.0 is invalid"),
    (dict(frequency=200.0, sensor="table"), "sensor = 'table' is invalid"),
    (dict(frequency=-5.0), "frequency = -5.0 is invalid"),
])
def test_bad_flexible_mode(kw, msg):
    with pytest.raises(ValueError, match=msg):
        FlexibleMode(**kw)


def test_mode_above_nyquist_is_rejected_by_the_engine():
    plant = Plant(Motor(mass=1.0), flexible=FlexibleMode(frequency=3000.0))
    with pytest.raises(ValueError, match=r"frequency = 3000.0 Hz is invalid: accepted is a resonance > 0 and below the Nyquist frequency 2500 Hz"):
        simulate(Stage(plant), Sequence(np.zeros(3)), ZERO_REF, 6e-4)


def test_result_names_the_extra_states():
    plant = Plant(Motor(mass=1.0), flexible=FlexibleMode(100.0, sensor="load"), amplifier=CurrentLoop(1000.0))
    res = simulate(Stage(plant, Encoder(resolution=0.0)), Sequence(np.ones(5)), ZERO_REF, 1e-3)
    df = res.to_pandas()
    for c in ("x_load", "v_load", "F_applied"):
        assert c in df.columns
    np.testing.assert_array_equal(df["x"].to_numpy(), df["x_load"].to_numpy())   # the encoder's side
