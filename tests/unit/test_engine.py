"""Tests of linmotor.sim: backends, timing (delay, ZOH, sampling), saturation, seeds,
divergence, Result and input validation."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from linmotor.plant.actuator import Actuator  # noqa: E402
from linmotor.plant import ExternalForce, Friction, LuGre, Motor, Plant  # noqa: E402
from linmotor.reference import PointToPoint, Sinusoid  # noqa: E402
from linmotor.plant.sensors import Encoder  # noqa: E402
from linmotor.sim import Result, SimOptions, SimulationDiverged, simulate  # noqa: E402
from linmotor.plant.stage import Stage  # noqa: E402

from helpers import DCARC_REF, KF, ZERO_REF, Sequence, dcarc_cogging, dcarc_motor, dcarc_pid, zoh_propagate  # noqa: E402


def assert_results_identical(a: Result, b: Result):
    for name in ("t", "ref", "state", "y", "v_meas", "u_cmd", "u"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.signals.keys() == b.signals.keys()
    for k in a.signals:
        np.testing.assert_array_equal(a.signals[k], b.signals[k], err_msg=k)


# --------------------------------------------------------------------------- backends
def test_rk4_agrees_with_solve_ivp_on_cogging_and_lugre():
    """Closed loop (PID), cogging + stiff LuGre, ideal encoder, 0.2 s, 10 substeps.

    Tolerance 1e-9 m in position (1/500 of a 0.5 um encoder count). Justification: the
    reference restarts DOP853 at each of the 1000 samples with rtol = 1e-11 on |x| <= 0.07 m,
    i.e. a local error budget of ~7e-13 m per sample, which can accumulate to ~7e-10 m in
    the worst case; RK4's own error at h = 20 us is far smaller. Measured: ~4e-16 m in x,
    ~3e-12 m/s in v (the reference's own tolerance), ~2e-14 m in the bristle state.
    """
    lugre = LuGre(sigma0=1e6, sigma1=1000.0, sigma2=0.5, fc=0.1 * KF, fs=0.05 * KF, vs=0.01)
    stage = Stage(Plant(dcarc_motor(), (dcarc_cogging(), lugre)), Encoder(0.0), Actuator(10.0))
    rk = simulate(stage, dcarc_pid(), DCARC_REF, 0.2, substeps=10)
    ref = simulate(stage, dcarc_pid(), DCARC_REF, 0.2, backend="solve_ivp")
    assert ref.info.backend == "solve_ivp"
    dx, dv, dz = np.max(np.abs(rk.state - ref.state), axis=0)
    assert dx < 1e-9, f"position differs by {dx} m"
    assert dv < 1e-8, f"velocity differs by {dv} m/s"
    assert dz < 1e-6 * np.max(np.abs(ref.state[:, 2])), f"bristle state differs by {dz} m"
    assert np.max(np.abs(ref.state[:, 2])) > 1e-6  # the bristle did deflect


def _rich_stage(seed=7, noise=2e-7):
    forces = (dcarc_cogging(), Friction(fc=0.1 * KF, fs=0.02 * KF), LuGre(1e5, 300.0, 0.1, 1.0))
    enc = Encoder(0.5e-6, noise_std=noise, seed=seed, velocity_cutoff=800.0, velocity_filter_order=2)
    return Stage(Plant(dcarc_motor(), forces), enc, Actuator(0.55))


@pytest.mark.parametrize("delay", [0, 1])
def test_python_backend_bit_identical_to_compiled(delay):
    stage = _rich_stage()
    a = simulate(stage, dcarc_pid(), DCARC_REF, 0.1, delay=delay)
    b = simulate(stage, dcarc_pid(), DCARC_REF, 0.1, delay=delay, backend="python")
    assert a.info.backend == "compiled" and b.info.backend == "python"
    assert np.any(a.u_cmd != a.u)  # saturation is exercised
    assert_results_identical(a, b)


def test_same_seed_bit_identical_different_seed_differs():
    a = simulate(_rich_stage(seed=11), dcarc_pid(), DCARC_REF, 0.05)
    b = simulate(_rich_stage(seed=11), dcarc_pid(), DCARC_REF, 0.05)
    c = simulate(_rich_stage(seed=12), dcarc_pid(), DCARC_REF, 0.05)
    assert_results_identical(a, b)
    assert not np.array_equal(a.y, c.y)
    assert not np.array_equal(a.state, c.state)


# --------------------------------------------------------------------------- timing
def test_reference_sampled_at_sample_instants():
    res = simulate(Stage(Plant(Motor(1.0)), Encoder(0.0)), Sequence(np.zeros(50)), DCARC_REF, 0.01, Ts=2e-4)
    np.testing.assert_array_equal(res.t, np.arange(50) * 2e-4)
    np.testing.assert_array_equal(res.ref, DCARC_REF.evaluate(res.t))
    np.testing.assert_array_equal(res.signals["t"], res.t)  # the step gets t_k = k Ts


def test_zero_delay_holds_u_k_over_interval_k():
    u = np.random.default_rng(5).uniform(-1, 1, 300)
    motor = Motor(1.0, kf=2.0, viscous=3.0)
    res = simulate(Stage(Plant(motor), Encoder(0.0)), Sequence(u), ZERO_REF, 300 * 1e-3, Ts=1e-3)
    np.testing.assert_array_equal(res.u, u)
    np.testing.assert_array_equal(res.signals["u_prev"][1:], u[:-1])
    assert res.signals["u_prev"][0] == 0.0
    exact = zoh_propagate(motor, [0.0, 0.0], u, 1e-3)
    assert np.max(np.abs(res.state - exact)) < 1e-9 * np.max(np.abs(exact))


def test_one_sample_delay():
    """delay = 1: the input applied over interval k is the saturated u_cmd of sample k-1."""
    u = np.random.default_rng(6).uniform(-2, 2, 300)
    motor = Motor(1.0, kf=2.0, viscous=3.0)
    stage = Stage(Plant(motor), Encoder(0.0), Actuator(1.5))
    res = simulate(stage, Sequence(u), ZERO_REF, 300 * 1e-3, Ts=1e-3, delay=1)
    assert res.u[0] == 0.0
    np.testing.assert_array_equal(res.u[1:], np.clip(res.u_cmd[:-1], -1.5, 1.5))
    np.testing.assert_array_equal(res.u_cmd, u)
    np.testing.assert_array_equal(res.signals["u_prev"][1:], res.u[:-1])  # u_prev = applied
    shifted = np.concatenate(([0.0], np.clip(u[:-1], -1.5, 1.5)))
    exact = zoh_propagate(motor, [0.0, 0.0], shifted, 1e-3)
    assert np.max(np.abs(res.state - exact)) < 1e-9 * np.max(np.abs(exact))


def test_saturation_clips_applied_records_commanded():
    u = np.random.default_rng(8).uniform(-3, 3, 1000)
    stage = Stage(Plant(Motor(1.0, viscous=1.0)), Encoder(0.0), Actuator(1.0))
    res = simulate(stage, Sequence(u), ZERO_REF, 1000 * 2e-4)
    np.testing.assert_array_equal(res.u_cmd, u)
    np.testing.assert_array_equal(res.u, np.clip(u, -1.0, 1.0))
    frac = res.metrics()["saturated_fraction"]
    assert frac == pytest.approx(np.mean(np.abs(u) > 1.0), abs=0)
    assert 0.6 < frac < 0.74  # 2/3 expected
    assert res.metrics()["u_peak"] == pytest.approx(np.max(np.abs(u)))


def test_external_force_sampled_on_half_substep_grid():
    """x'' = f(t)/m with quadratic f: RK4 with f at substep start/middle/end is exact."""
    a, b, c, m = 0.4, -3.0, 50.0, 2.0
    ext = ExternalForce(bias=a, func=lambda t: b * t + c * t**2)
    plant = Plant(Motor(m), external=ext, x0=0.001, v0=0.02)
    res = simulate(Stage(plant, Encoder(0.0)), Sequence(np.zeros(500)), ZERO_REF, 0.1, Ts=2e-4, substeps=3)
    t = res.t
    x = 0.001 + 0.02 * t + (a * t**2 / 2 + b * t**3 / 6 + c * t**4 / 12) / m
    v = 0.02 + (a * t + b * t**2 / 2 + c * t**3 / 3) / m
    np.testing.assert_allclose(res.x, x, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(res.v, v, rtol=1e-12, atol=1e-15)


def test_solve_ivp_with_time_varying_external_force_matches_rk4():
    """The accuracy reference integrates a time-varying external force where the solver asks."""
    from linmotor.plant import SineStep

    ext = ExternalForce(bias=0.2, func=SineStep(amplitude=1.5, frequency=40.0, phase=0.3))
    plant = Plant(Motor(1.3, viscous=2.0), external=ext)
    stage = Stage(plant, Encoder(0.0))
    u = np.random.default_rng(2).uniform(-1, 1, 100)
    a = simulate(stage, Sequence(u), ZERO_REF, 0.02, Ts=2e-4, substeps=10)
    b = simulate(stage, Sequence(u), ZERO_REF, 0.02, Ts=2e-4, backend="solve_ivp")
    assert np.max(np.abs(a.x - b.x)) < 1e-9
    assert np.max(np.abs(b.x)) > 1e-5  # the force moved the stage


def test_float_substeps_accepted():
    stage = Stage(Plant(Motor(1.0, viscous=2.0)), Encoder(0.0))
    u = np.linspace(-1, 1, 20)
    a = simulate(stage, Sequence(u), ZERO_REF, 20 * 2e-4, substeps=2)
    b = simulate(stage, Sequence(u), ZERO_REF, 20 * 2e-4, substeps=2.0)
    assert_results_identical(a, b)


# --------------------------------------------------------------------------- divergence
class TestDivergence:
    stage = Stage(Plant(Motor(1.0), x0=1e-3), Encoder(0.0))

    def test_unstable_controller_nonfinite(self):
        """Positive feedback u = 1e8 x grows without bound until the state overflows."""
        with pytest.raises(SimulationDiverged) as info:
            simulate(self.stage, Sequence(np.zeros(1), kx=1e8), ZERO_REF, 1.0, travel=1e308)
        exc = info.value
        assert exc.signal in ("state", "u")
        assert f"t = {exc.time:.6g} s" in str(exc) and f"signal {exc.signal}" in str(exc)
        res = exc.result
        assert isinstance(res, Result)
        # the samples up to the failing one, then the state the failing interval reached
        assert res.t[-2] == exc.time and len(res.t) == round(exc.time / 2e-4) + 2
        assert res.t[-1] == pytest.approx(exc.time + 2e-4)
        assert np.all(np.isfinite(res.state[:-1])) and np.all(np.isfinite(res.y[:-1]))
        assert np.all(np.isfinite(res.u_cmd[:-2])) and np.isnan(res.u_cmd[-1])
        assert res.status.startswith("diverged at t =")
        assert abs(res.x[-2]) > 1e290 or not np.isfinite(res.x[-1])  # it really ran away
        assert res.metrics()["e_max_um"] > 1e290  # and the metrics show it

    def test_nonfinite_input_at_known_sample(self):
        u = np.zeros(100)
        u[37] = np.nan
        with pytest.raises(SimulationDiverged, match=r"t = 0\.0074 s \(sample 37, signal u\)") as info:
            simulate(self.stage, Sequence(u), ZERO_REF, 0.02)
        res = info.value.result
        assert info.value.signal == "u" and len(res.t) == 39
        assert np.all(np.isfinite(res.state)) and np.all(np.isfinite(res.u_cmd[:-2]))

    def test_travel_limit(self):
        with pytest.raises(SimulationDiverged, match=r"signal x\).*travel range") as info:
            simulate(self.stage, Sequence(np.zeros(1), kx=1e4), ZERO_REF, 1.0, travel=0.05)
        exc = info.value
        assert exc.signal == "x"
        res = exc.result
        assert np.all(np.isfinite(res.state)) and np.all(np.abs(res.x[:-1] - 1e-3) <= 0.05)
        assert abs(res.x[-1] - 1e-3) > 0.05  # the last row is the state that left the range
        assert res.metrics()["e_max_um"] > 0.05e6  # the metrics show the blow-up
        assert f"t = {exc.time:.6g} s" in str(exc)

    def test_stable_run_does_not_raise(self):
        res = simulate(self.stage, Sequence(np.zeros(1), kx=-1e4, kv=-100.0), ZERO_REF, 0.05)
        assert res.status == "ok" and len(res.t) == 250


# --------------------------------------------------------------------------- Result
@pytest.fixture(scope="module")
def lugre_result():
    forces = (dcarc_cogging(), LuGre(1e5, 300.0, 0.1, 5.0))
    stage = Stage(Plant(dcarc_motor(), forces), Encoder(0.5e-6), Actuator(10.0))
    return simulate(stage, dcarc_pid(), DCARC_REF, 0.05)


def test_to_pandas_columns(lugre_result):
    df = lugre_result.to_pandas()
    expected = ["y_d", "yd_d", "ydd_d", "yddd_d", "x", "v", "y", "v_meas", "e", "e_meas", "u_cmd", "u", "z1",
                "ctrl.u_ff", "ctrl.integral"]
    assert list(df.columns) == expected
    assert df.index.name == "t" and len(df) == 250
    np.testing.assert_array_equal(df["e"].to_numpy(), lugre_result.x - lugre_result.ref[:, 0])
    np.testing.assert_array_equal(df["e_meas"].to_numpy(), lugre_result.y - lugre_result.ref[:, 0])
    np.testing.assert_array_equal(df["z1"].to_numpy(), lugre_result.state[:, 2])
    units = df.attrs["units"]
    assert units["t"] == "s" and units["e_meas"] == "m" and units["u"] == "V" and units["z1"] == "m"
    assert units["ctrl.u_ff"] == "V" and units["ctrl.integral"] == "m s"
    assert set(units) == {"t", *df.columns}


def test_save_load_round_trip(lugre_result, tmp_path):
    path = lugre_result.save(tmp_path / "run")
    assert path.suffix == ".npz" and path.exists()
    back = Result.load(path)
    assert_results_identical(lugre_result, back)
    assert back.info == lugre_result.info
    assert back.windows == lugre_result.windows
    assert back.final_window == lugre_result.final_window
    assert back.period == lugre_result.period and back.status == lugre_result.status


def test_plot_draws_the_error_figure_and_returns_it(lugre_result):
    import matplotlib.pyplot as plt

    fig = lugre_result.plot(signals=("u_ff",))
    assert isinstance(fig, matplotlib.figure.Figure)
    ax = fig.axes
    assert [a.get_ylabel() for a in ax] == ["tracking error [µm]", "input u [V]", "u_ff [V]"]
    assert ax[-1].get_xlabel() == "time t [s]"
    assert [ln.get_label() for ln in ax[0].get_lines()] == ["e = x − y_d (true)", "e_meas = y − y_d (measured)"]
    np.testing.assert_allclose(ax[0].get_lines()[1].get_ydata(), lugre_result.e_meas * 1e6)
    with pytest.raises(ValueError, match="'nope' is not a signal of PID; accepted are u_ff, integral"):
        lugre_result.plot(signals=("nope",))
    plt.close("all")


def test_meta(lugre_result):
    m = lugre_result.info
    # substeps = 'auto' (the default) records the count it chose and its estimate
    assert m.Ts == 2e-4 and m.substeps == m.substeps_auto["substeps"] and m.delay == 0 and m.u_max == 10.0
    assert m.substeps_auto["met"] and m.substeps_auto["estimate_m"] <= m.substeps_auto["tolerance_m"] == 1e-9
    assert m.resolution == 0.5e-6 and m.backend == "compiled" and m.controller == "PID"
    assert m.duration == pytest.approx(0.05)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(Ts=0.0), "Ts"),
        (dict(Ts=-2e-4), "Ts"),
        (dict(Ts=float("nan")), "Ts"),
        (dict(Ts=math.inf), "Ts"),
        (dict(substeps=0), "substeps"),
        (dict(substeps=1.5), "substeps"),
        (dict(substeps="fast"), "substeps"),
        (dict(tolerance=0.0), "tolerance"),
        (dict(delay=2), "delay"),
        (dict(travel=0.0), "travel"),
        (dict(backend="rk45"), "backend"),
        (dict(rtol=-1.0), "rtol"),
    ],
)
def test_bad_sim_options(kw, name):
    with pytest.raises(ValueError, match=rf"^{name} = "):
        SimOptions(**kw)
    with pytest.raises(ValueError, match=rf"^{name} = "):
        simulate(Stage(Plant(Motor(1.0))), Sequence(np.zeros(5)), ZERO_REF, 1e-3, **kw)


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: PointToPoint(0.1, v_max=0.0, a_max=1.0), "v_max"),
        (lambda: PointToPoint(0.1, v_max=-1.0, a_max=1.0), "v_max"),
        (lambda: PointToPoint(0.1, v_max=1.0, a_max=float("nan")), "a_max"),
        (lambda: Sinusoid(0.1, 0.0), "omega"),
        (lambda: Sinusoid(float("inf"), 1.0), "amplitude"),
        (lambda: Actuator(0.0), "u_max"),
        (lambda: Actuator(-1.0), "u_max"),
        (lambda: Actuator(float("nan")), "u_max"),
        (lambda: Stage(Motor(1.0)), "plant"),
        (lambda: Stage(Plant(Motor(1.0)), encoder=1e-6), "encoder"),
    ],
)
def test_bad_component_parameters(make, name):
    with pytest.raises(ValueError, match=rf"^{name} = "):
        make()


def test_bad_simulate_arguments():
    stage = Stage(Plant(Motor(1.0)), Encoder(0.0))
    ctrl = Sequence(np.zeros(5))
    with pytest.raises(ValueError, match=r"^duration = "):
        simulate(stage, ctrl, ZERO_REF, 0.0)
    with pytest.raises(ValueError, match=r"^Ts = .*no longer than the run"):
        simulate(stage, ctrl, ZERO_REF, 1e-5)
    with pytest.raises(ValueError, match=r"^stage = "):
        simulate(Plant(Motor(1.0)), ctrl, ZERO_REF, 1e-3)
    with pytest.raises(ValueError, match=r"^controller = "):
        simulate(stage, object(), ZERO_REF, 1e-3)
    with pytest.raises(ValueError, match=r"^reference = "):
        simulate(stage, ctrl, lambda t: t, 1e-3)
    with pytest.raises(ValueError, match="options"):
        simulate(stage, ctrl, ZERO_REF, 1e-3, SimOptions(), Ts=1e-3)
