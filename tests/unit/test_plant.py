"""Tests of linmotor.plant: exact linear response, RK4 order, force terms, friction models.

The plant is driven open loop by :class:`Sequence`, a controller whose compiled step returns
a precomputed input sequence (plus optional state feedback), so that the plant alone is tested.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from linmotor.plant.actuator import Actuator
from linmotor.control import PIDFF
from linmotor.plant import CoggingHarmonics, CoggingTable, ExternalForce, Friction, LuGre, Motor, Plant
from linmotor.plant import kernel
from linmotor.plant.forces import KARNOPP
from linmotor.reference import PointToPoint, Sinusoid
from linmotor.plant.sensors import Encoder
from linmotor.sim import simulate
from linmotor.sim.options import AUTO_SUBSTEPS
from linmotor.plant.stage import Stage

from helpers import KF, ZERO_REF, Sequence, dcarc_cogging, dcarc_motor, zoh_propagate


class TestLinearPlant:
    def test_matches_exact_zoh_discretization(self):
        """Viscous motor under a random held input: RK4 trajectory equals the exact ZOH map."""
        motor = Motor(2.0, payload=0.5, kf=3.0, viscous=40.0)  # pole at -16 /s
        Ts, n = 1e-3, 2000
        u = np.random.default_rng(1).uniform(-1.0, 1.0, n)
        plant = Plant(motor, x0=0.01, v0=-0.02)
        res = simulate(Stage(plant, Encoder(0.0)), Sequence(u), ZERO_REF, n * Ts, Ts=Ts, substeps=10)
        exact = zoh_propagate(motor, [0.01, -0.02], u, Ts)
        np.testing.assert_array_equal(res.u, u)
        rel = np.max(np.abs(res.state - exact), axis=0) / np.max(np.abs(exact), axis=0)
        assert np.all(rel < 1e-9), f"relative error {rel} (position, velocity)"

    def test_zoh_by_matrix_exponential_one_interval(self):
        """The same exactness against expm of the augmented system, for a single interval."""
        motor = Motor(1.5, kf=2.0, viscous=9.0)
        Ts = 5e-4
        aug = np.zeros((3, 3))
        aug[0, 1] = 1.0
        aug[1, 1] = -motor.viscous / motor.total_mass
        aug[1, 2] = motor.kf / motor.total_mass
        phi = scipy.linalg.expm(aug * Ts)
        res = simulate(Stage(Plant(motor, x0=0.2, v0=0.3), Encoder(0.0)), Sequence([0.7, 0.0]), ZERO_REF,
                       2 * Ts, Ts=Ts, substeps=4)
        expected = phi @ np.array([0.2, 0.3, 0.7])
        np.testing.assert_allclose(res.state[1], expected[:2], rtol=1e-12)


# --------------------------------------------------------------------------- RK4 order
def test_rk4_fourth_order_on_nonlinear_plant():
    """Halving the substep divides the error by ~16 (cogging + smooth Stribeck friction).

    The mover passes through v = 0 several times, so the smooth friction's steep part is
    exercised; the kernel evaluates the cogging sin/cos by a Taylor series around a
    per-interval anchor, which must not spoil the order.
    """
    fr = Friction(fc=0.1 * KF, fs=0.05 * KF, vs=0.05, b=1.0, model="smooth", v_eps=0.02)
    plant = Plant(dcarc_motor(), (dcarc_cogging(), fr))
    Ts, n = 5e-4, 600
    t = np.arange(n) * Ts
    u = 1.5 * np.sin(20.0 * t)
    stage = Stage(plant, Encoder(0.0))

    def run(sub):
        return simulate(stage, Sequence(u), ZERO_REF, n * Ts, Ts=Ts, substeps=sub).state

    fine = run(128)
    assert fine[:, 1].min() < -0.3 and fine[:, 1].max() > 0.3  # velocity reverses
    errs = np.array([np.sqrt(np.mean((run(s) - fine) ** 2, axis=0)) for s in (1, 2, 4)])
    ratios = errs[:-1] / errs[1:]
    assert np.all((ratios > 12.0) & (ratios < 20.0)), f"error ratios {ratios} (rows: 1->2, 2->4; x, v)"


def test_smooth_friction_viscous_part_is_smooth():
    """b|v|sgn(v) = b v: the smooth model keeps it linear (no kink in dF/dv at v = 0)."""
    fr = Friction(fc=2.0, fs=1.0, vs=0.01, b=3.0, model="smooth", v_eps=1e-3)
    v = np.array([-1e-3, -1e-6, 0.0, 1e-6, 1e-3])
    expected = (2.0 + np.exp(-((v / 0.01) ** 2))) * np.tanh(v / 1e-3) + 3.0 * v
    np.testing.assert_allclose(fr.force(0.0, v), expected, rtol=1e-15, atol=1e-300)


# --------------------------------------------------------------------------- kernel forces
def kernel_accel(plant: Plant, s, u=0.0, fext=0.0, anchor=None):
    """Acceleration from the compiled rhs (anchor: harmonic Taylor anchor position, or None)."""
    cp = plant.compile()
    anc = np.zeros((max(cp.ti.shape[0], 1), 3))
    if anchor is None:
        anc[:, 0] = np.nan
    else:
        kernel.set_anchors(anchor, cp.ti, cp.pf, anc)
    ds = np.empty(len(s))
    kernel.rhs(np.asarray(s, float), float(u), float(fext), cp.ti, cp.pf, ds, anc)
    return ds


@pytest.mark.parametrize("offset", [0.0, 1e-5, 3e-4, -5e-3, 2e-2])
def test_kernel_harmonic_cogging_matches_series(offset):
    """Taylor-near-anchor (|w dx| < 0.1) and far-from-anchor (libm) paths both give the series."""
    cog = dcarc_cogging()
    motor = Motor(2.0, kf=1.0)
    plant = Plant(motor, (cog,))
    xa = 0.1234
    x = xa + offset
    a = kernel_accel(plant, [x, 0.0], anchor=xa)[1]
    assert a * motor.total_mass == pytest.approx(-cog.force(x), rel=1e-13, abs=1e-13)


def test_kernel_table_friction_lugre_match_python():
    xs = np.linspace(0.0, 0.02, 9)
    tab = CoggingTable(xs, 0.5 * np.sin(2 * np.pi * xs / 0.02), method="cubic")
    fr = Friction(fc=1.0, fs=0.4, vs=0.02, b=2.0, model="smooth", v_eps=1e-3)
    lg = LuGre(sigma0=1e5, sigma1=300.0, sigma2=0.7, fc=1.2, fs=0.3, vs=0.01)
    motor = Motor(3.0, kf=2.0, viscous=0.5)
    plant = Plant(motor, (tab, fr, lg))
    x, v, z, u, f = 0.0371, 0.013, 4e-6, 0.8, 0.25
    ds = kernel_accel(plant, [x, v, z], u=u, fext=f)
    g = (1.2 + 0.3 * math.exp(-((v / 0.01) ** 2))) / 1e5
    zdot = v - abs(v) * z / g
    f_lugre = 1e5 * z + 300.0 * zdot + 0.7 * v
    expected = (2.0 * u + f - 0.5 * v - tab.force(x) - fr.force(x, v) - f_lugre) / 3.0
    assert ds[0] == v
    assert ds[2] == pytest.approx(zdot, rel=1e-13)
    assert ds[1] == pytest.approx(expected, rel=1e-12)


def test_karnopp_is_compiled_last():
    plant = Plant(Motor(1.0), (Friction(fc=1.0), dcarc_cogging(), LuGre(1e5, 1.0, 0.0, 1.0)))
    cp = plant.compile()
    assert cp.ti[-1, 0] == KARNOPP
    assert cp.n_states == 3


# --------------------------------------------------------------------------- Karnopp friction
class TestKarnopp:
    Ts = 2e-4

    def run(self, u_volts, force_bias=0.0, cog=None, duration=0.5):
        motor = Motor(2.0, kf=1.0)
        fr = Friction(fc=2.0, fs=0.5, vs=0.01)  # break-away force 2.5 N
        forces = (fr,) if cog is None else (cog, fr)
        plant = Plant(motor, forces, external=ExternalForce(bias=force_bias))
        n = int(round(duration / self.Ts))
        return simulate(Stage(plant, Encoder(0.0)), Sequence(np.full(n, u_volts)), ZERO_REF, duration, Ts=self.Ts)

    def test_sticks_below_breakaway(self):
        res = self.run(2.4)
        assert np.max(np.abs(res.x)) < 1e-9, f"crept {np.max(np.abs(res.x))} m"

    def test_sticks_below_breakaway_with_cogging_and_external_force(self):
        cog = CoggingHarmonics(0.03, (0.3,), (0.5,))
        res = self.run(1.0, force_bias=-2.8, cog=cog)  # net -1.8 - 0.3 sin(.5): |F| < 2.5 N
        assert np.max(np.abs(res.x)) < 1e-9

    def test_moves_above_breakaway(self):
        res = self.run(2.6, duration=0.2)
        # once sliding the friction is fc + fs exp(-(v/vs)^2) -> fc: at least (2.6 - 2.5)/2 m/s^2
        t = 0.2 - self.Ts
        assert res.x[-1] > 0.5 * 0.05 * t**2
        assert np.all(np.diff(res.x) >= 0)

    def test_negative_direction(self):
        res = self.run(-3.0, duration=0.1)
        assert res.x[-1] < -0.5 * 0.2 * (0.1 - self.Ts) ** 2


def test_smooth_friction_creeps_at_v_eps_atanh():
    """The tanh model has no sticking: under F < fc it creeps at v = v_eps atanh(F / fc).

    This is why the smooth model does not reproduce dwell phases (see docs/plant.md).
    """
    fr = Friction(fc=2.0, model="smooth", v_eps=1e-4)
    plant = Plant(Motor(2.0, kf=1.0), (fr,))
    n = 1000
    res = simulate(Stage(plant, Encoder(0.0)), Sequence(np.full(n, 1.0)), ZERO_REF, n * 2e-4, Ts=2e-4)
    assert res.v[-1] == pytest.approx(1e-4 * math.atanh(0.5), rel=1e-6)


#: RK4 steps per sample of the friction-model runs: the finest count ``substeps = 'auto'`` may choose (64;
#: it chooses 2 to 64 for these models), so the runs differ by the friction model, not by the integration
FINE = AUTO_SUBSTEPS[-1]


def _pid_rms(friction: Friction, reference, duration: float) -> float:
    stage = Stage(Plant(dcarc_motor(), (dcarc_cogging(), friction)), Encoder(0.0), Actuator(10.0))
    ctrl = PIDFF(kp=16000, kd=50, ki=300000, mass_ff=0.1, viscous_ff=0.2)
    return simulate(stage, ctrl, reference, duration, substeps=FINE).metrics()["e_rms_um"]


def test_smooth_and_karnopp_converge_on_sinusoid():
    """DCARC sinusoid under PID: halving v_eps / dv changes the RMS error by < 0.001 um and the
    two models agree to < 0.002 um (measured: 3.4e-5, 3.7e-5 and 5.9e-5 um)."""
    ref = Sinusoid(0.15, 5.0, phase=-math.pi / 2, offset=0.15)
    T = 2 * math.pi / 5
    kw = dict(fc=0.1 * KF, fs=0.02 * KF, vs=0.01)
    s1 = _pid_rms(Friction(model="smooth", v_eps=1e-4, **kw), ref, T)
    s2 = _pid_rms(Friction(model="smooth", v_eps=5e-5, **kw), ref, T)
    k1 = _pid_rms(Friction(model="karnopp", dv=2e-5, **kw), ref, T)
    k2 = _pid_rms(Friction(model="karnopp", dv=1e-5, **kw), ref, T)
    assert abs(s1 - s2) < 1e-3, (s1, s2)
    assert abs(k1 - k2) < 1e-3, (k1, k2)
    assert abs(s2 - k2) < 2e-3, (s2, k2)


def test_karnopp_band_converges_with_dwell():
    """Point-to-point with dwells (the mover sticks ~45% of the time): halving dv from 1e-4
    changes the RMS error by < 1e-3 um (measured 1.2e-5 um)."""
    ref = PointToPoint(0.01, 0.1, 2.0, dwell=0.2)
    kw = dict(fc=0.1 * KF, fs=0.02 * KF, vs=0.01)
    k1 = _pid_rms(Friction(model="karnopp", dv=1e-4, **kw), ref, 0.8)
    k2 = _pid_rms(Friction(model="karnopp", dv=5e-5, **kw), ref, 0.8)
    assert abs(k1 - k2) < 1e-3, (k1, k2)


# --------------------------------------------------------------------------- cogging table
class TestCoggingTable:
    xs = np.linspace(0.0, 0.03, 13)
    fs = np.array([0.0, 1.0, 0.5, -0.2, 0.3, 0.8, -1.0, -0.4, 0.1, 0.6, -0.3, 0.2, 0.0])

    @pytest.mark.parametrize("method", ["cubic", "linear"])
    def test_reproduces_knots_and_is_periodic(self, method):
        tab = CoggingTable(self.xs, self.fs, method=method)
        np.testing.assert_allclose(tab.force(self.xs), self.fs, rtol=0, atol=1e-14)
        x = np.linspace(-0.05, 0.08, 777)
        np.testing.assert_allclose(tab.force(x + 0.03), tab.force(x), rtol=0, atol=1e-12)
        np.testing.assert_allclose(tab.force(x - 2 * 0.03), tab.force(x), rtol=0, atol=1e-12)

    def test_explicit_period(self):
        tab = CoggingTable(self.xs[:-1], self.fs[:-1], period=0.03)
        np.testing.assert_allclose(tab.force(self.xs[:-1] + 0.03), self.fs[:-1], atol=1e-14)

    def test_linear_is_linear_between_knots(self):
        tab = CoggingTable(self.xs, self.fs, method="linear")
        mid = 0.5 * (self.xs[:-1] + self.xs[1:])
        np.testing.assert_allclose(tab.force(mid), 0.5 * (self.fs[:-1] + self.fs[1:]), atol=1e-14)

    def test_cubic_reproduces_harmonic_series(self):
        cog = dcarc_cogging()
        xs = np.linspace(0.0, cog.pitch, 129)  # 128 intervals per pitch
        tab = CoggingTable(xs, cog.force(xs))
        x = np.random.default_rng(3).uniform(-0.2, 0.2, 2000)
        err = np.max(np.abs(tab.force(x) - cog.force(x)))
        assert err < 1e-4 * np.sum(np.abs(cog.amplitudes)), err  # measured ~1e-6 relative

    @pytest.mark.parametrize("method", ["cubic", "linear"])
    def test_kernel_matches_force(self, method):
        tab = CoggingTable(self.xs, self.fs, method=method)
        plant = Plant(Motor(1.0), (tab,))
        x = np.concatenate((self.xs, np.random.default_rng(4).uniform(-0.1, 0.1, 200)))
        a = np.array([kernel_accel(plant, [xi, 0.0])[1] for xi in x])
        np.testing.assert_allclose(-a, tab.force(x), rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- motor
def test_motor_normalized_round_trip():
    m = Motor.from_normalized(0.1, 0.2, kf=69.0, payload=5.0)
    assert m.mass == pytest.approx(6.9) and m.viscous == pytest.approx(13.8)
    assert m.total_mass == pytest.approx(11.9)
    assert m.normalized() == pytest.approx({"M": 11.9 / 69.0, "B": 0.2})


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: Motor(0.0), "mass"),
        (lambda: Motor(-1.0), "mass"),
        (lambda: Motor(float("nan")), "mass"),
        (lambda: Motor(1.0, kf=math.inf), "kf"),
        (lambda: Motor(1.0, payload=-1.0), "payload"),
        (lambda: Motor(1.0, viscous=float("nan")), "viscous"),
        (lambda: Motor.from_normalized(-0.1, 0.2, 69.0), "M"),
        (lambda: Friction(fc=float("nan")), "fc"),
        (lambda: Friction(fc=1.0, dv=0.0), "dv"),
        (lambda: Friction(fc=1.0, v_eps=-1.0), "v_eps"),
        (lambda: Friction(fc=1.0, tau_stick=math.inf), "tau_stick"),
        (lambda: Friction(fc=1.0, model="sign"), "model"),
        (lambda: LuGre(0.0, 1.0, 1.0, 1.0), "sigma0"),
        (lambda: LuGre(1e5, 1.0, 1.0, float("nan")), "fc"),
        (lambda: CoggingHarmonics(0.0, (1.0,)), "pitch"),
        (lambda: CoggingHarmonics(0.05, (1.0, float("nan"))), "amplitudes"),
        (lambda: CoggingHarmonics(0.05, (1.0, 2.0), (0.0,)), "phases"),
        (lambda: CoggingHarmonics(0.05, (1.0,), harmonics=(0,)), "harmonics"),
        (lambda: CoggingTable((0.0, 0.02, 0.01, 0.03), (0.0, 1.0, 2.0, 0.0)), "positions"),
        (lambda: CoggingTable((0.0, 0.01, 0.01, 0.03), (0.0, 1.0, 2.0, 0.0)), "positions"),
        (lambda: CoggingTable((0.0, 0.01, 0.02), (0.0, 1.0, 2.0)), "forces"),
        (lambda: CoggingTable((0.0, 0.01, 0.02), (0.0, 1.0, 2.0), period=0.01), "period"),
        (lambda: CoggingTable((0.0, 0.01, math.inf), (0.0, 1.0, 0.0)), "positions"),
        (lambda: CoggingTable((0.0, 0.01, 0.02), (0.0, 1.0, 0.0), method="spline"), "method"),
        (lambda: ExternalForce(bias=math.inf), "bias"),
        (lambda: Plant(Motor(1.0), x0=float("nan")), "x0"),
        (lambda: Plant(Motor(1.0), forces=(3.0,)), r"forces\[0\]"),
    ],
)
def test_bad_plant_parameters_raise_value_error_naming_them(make, name):
    with pytest.raises(ValueError, match=rf"^{name} = "):
        make()


def test_external_force_nonfinite_output_raises():
    ext = ExternalForce(func=lambda t: np.where(t > 1e-3, np.nan, 0.0))
    plant = Plant(Motor(1.0), external=ext)
    with pytest.raises(ValueError, match="external force"):
        simulate(Stage(plant, Encoder(0.0)), Sequence(np.zeros(10)), ZERO_REF, 0.002, Ts=2e-4)


def test_an_unknown_force_term_code_is_refused_not_run_as_friction():
    import numpy as np

    from linmotor.plant import ForceTerm, Motor, Plant

    class Odd(ForceTerm):
        n_states = 0

        def encode(self):
            return 99, np.zeros(3)

        def force(self, x, v):
            return 0.0 * x

    with pytest.raises(ValueError, match="code 99"):
        Plant(Motor(1.0), (Odd(),)).compile()
