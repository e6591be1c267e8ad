"""Tests of linmotor.reference: analytic columns, limits, exactness, filter, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from linmotor.reference import InitializationFilter, PointToPoint, Reference, Sinusoid, Window
from linmotor.reference.init_filter import expm_times

DCARC_BETA = (150.0, 7500.0, 125000.0)


def dcarc_case1() -> Sinusoid:
    return Sinusoid(0.15, 5.0, phase=-math.pi / 2, offset=0.15)


def assert_fd_consistent(ref: Reference, t: np.ndarray, h: float, rtol: float = 1e-6):
    """Each of velocity, acceleration, jerk equals the central difference of the column above."""
    y, yp, ym = ref.evaluate(t), ref.evaluate(t + h), ref.evaluate(t - h)
    for k in range(3):
        fd = (yp[:, k] - ym[:, k]) / (2.0 * h)
        scale = max(np.max(np.abs(y[:, k + 1])), 1e-300)
        np.testing.assert_allclose(fd, y[:, k + 1], rtol=0, atol=rtol * scale, err_msg=f"column {k + 1}")


def away_from(t: np.ndarray, switches: np.ndarray, margin: float) -> np.ndarray:
    """The points of t farther than margin from every switching instant."""
    dist = np.min(np.abs(t[:, None] - switches[None, :]), axis=1)
    return t[dist > margin]


# --------------------------------------------------------------------------- sinusoid
class TestSinusoid:
    def test_formula_and_dcarc_case1_start(self):
        ref = dcarc_case1()
        t = np.linspace(0.0, 3.0, 301)
        y = ref.evaluate(t)
        assert y.shape == (301, 4)
        np.testing.assert_allclose(y[:, 0], 0.15 * np.sin(5 * t - math.pi / 2) + 0.15, atol=1e-15)
        np.testing.assert_allclose(ref.evaluate(0.0)[0], [0.0, 0.0, 3.75, 0.0], atol=1e-14)
        assert ref.period == pytest.approx(2 * math.pi / 5)

    def test_cosine_factory_padob(self):
        ref = Sinusoid.cosine(0.1, math.pi, offset=0.1)
        t = np.linspace(0.0, 4.0, 401)
        y = ref.evaluate(t)
        np.testing.assert_allclose(y[:, 0], 0.1 - 0.1 * np.cos(np.pi * t), atol=1e-15)
        np.testing.assert_allclose(y[:, 1], 0.1 * np.pi * np.sin(np.pi * t), atol=1e-15)
        assert ref.period == pytest.approx(2.0)
        assert ref.final_window(7.0) == pytest.approx((5.0, 7.0))
        assert ref.final_window(1.5) == (0.0, 1.5)

    @pytest.mark.parametrize(
        "ref", [dcarc_case1(), Sinusoid.cosine(0.1, math.pi, 0.1), Sinusoid(-2.0, 40.0, 0.3, -1.0)]
    )
    def test_derivatives_match_finite_differences(self, ref):
        t = np.linspace(0.0, 2.0 * ref.period, 997) + 0.0123
        assert_fd_consistent(ref, t, h=1e-5 / ref.omega)

    @pytest.mark.parametrize(
        "kwargs, name",
        [
            ({"amplitude": 1.0, "omega": 0.0}, "omega"),
            ({"amplitude": 1.0, "omega": -3.0}, "omega"),
            ({"amplitude": float("nan"), "omega": 1.0}, "amplitude"),
            ({"amplitude": 1.0, "omega": 1.0, "phase": float("inf")}, "phase"),
            ({"amplitude": 1.0, "omega": 1.0, "offset": "x"}, "offset"),
        ],
    )
    def test_validation(self, kwargs, name):
        with pytest.raises(ValueError, match=name):
            Sinusoid(**kwargs)

    def test_bad_times(self):
        with pytest.raises(ValueError, match="t = "):
            dcarc_case1().evaluate([0.0, float("nan")])


# ----------------------------------------------------------------------- point to point
P2P_CASES = {
    # DCARC case 2 (distance not given in the paper; 0.5 m), with and without payload
    "case2_trap": dict(distance=0.5, v_max=2.0, a_max=40.0, repeats=3, dwell=0.1),
    "case2_payload_scurve": dict(distance=0.5, v_max=1.5, a_max=20.0, j_max=2000.0, repeats=3, dwell=0.1),
    # DCARC case 3: extreme low speeds
    "case3_a": dict(distance=0.1, v_max=0.02, a_max=0.5, repeats=2),
    "case3_b": dict(distance=0.01, v_max=0.002, a_max=0.05, j_max=5.0, repeats=2),
    "case3_c": dict(distance=0.001, v_max=0.0002, a_max=0.005, j_max=0.5, repeats=2, dwell=0.5),
    # short moves: triangular velocity profiles
    "short_trap": dict(distance=0.01, v_max=2.0, a_max=40.0, repeats=2),
    "short_scurve_a_reached": dict(distance=0.06, v_max=2.0, a_max=40.0, j_max=4000.0),
    "short_scurve_pure_jerk": dict(distance=0.001, v_max=2.0, a_max=40.0, j_max=4000.0, repeats=2),
    # v_max reached before a_max (v j < a^2), with cruise
    "scurve_v_first": dict(distance=0.5, v_max=0.2, a_max=40.0, j_max=1000.0),
    # negative distance, offset start, start delay
    "negative": dict(distance=-0.2, v_max=1.0, a_max=10.0, j_max=500.0, start=0.3, start_delay=0.25, repeats=2),
    "negative_trap": dict(distance=-0.2, v_max=1.0, a_max=10.0, start=-1.0, start_delay=0.25, dwell=0.05),
}


@pytest.fixture(params=list(P2P_CASES), ids=list(P2P_CASES))
def p2p(request) -> PointToPoint:
    return PointToPoint(**P2P_CASES[request.param])


def fine_grid(ref: PointToPoint, n: int = 400_001) -> np.ndarray:
    t = np.linspace(-0.1 * ref.cycle_time, ref.duration_total + 0.1 * ref.cycle_time, n)
    return np.concatenate([t, ref.switch_times])


class TestPointToPoint:
    def test_limits_respected(self, p2p):
        y = p2p.evaluate(fine_grid(p2p))
        tol = 1e-9
        assert np.max(np.abs(y[:, 1])) <= p2p.v_max * (1 + tol)
        assert np.max(np.abs(y[:, 2])) <= p2p.a_max * (1 + tol)
        if p2p.j_max is None:
            assert np.all(y[:, 3] == 0.0)
        else:
            assert np.max(np.abs(y[:, 3])) <= p2p.j_max * (1 + tol)
        # never overshoots the travel interval
        lo, hi = sorted((p2p.start, p2p.start + p2p.distance))
        span = abs(p2p.distance)
        assert np.all(y[:, 0] >= lo - 1e-12 * span) and np.all(y[:, 0] <= hi + 1e-12 * span)

    def test_peak_values(self, p2p):
        y = p2p.evaluate(fine_grid(p2p))
        assert np.max(np.abs(y[:, 1])) == pytest.approx(p2p.v_peak, rel=1e-6)
        assert np.max(np.abs(y[:, 2])) == pytest.approx(p2p.a_peak, rel=1e-6)
        if p2p.windows(p2p.duration_total):  # cruising profiles reach v_max
            assert p2p.v_peak == pytest.approx(p2p.v_max, rel=1e-12)

    def test_exact_end_points(self, p2p):
        end = p2p.start + p2p.distance
        for i, t_move in enumerate(p2p.move_starts):
            target = end if i % 2 == 0 else p2p.start
            arrive = t_move + p2p.move_time
            times = [arrive, arrive + 0.5 * p2p.dwell] if p2p.dwell > 0 else [arrive]
            if p2p.dwell == 0 and i < len(p2p.move_starts) - 1:
                times = [arrive * (1 - 1e-15)]  # the next move starts right there
                assert p2p.evaluate(times)[0, 0] == pytest.approx(target, abs=1e-12 * abs(p2p.distance))
                continue
            y = p2p.evaluate(times)
            assert np.all(y[:, 0] == target), (i, y)
            assert np.all(y[:, 1:] == 0.0)
        assert p2p.move_starts[0] == p2p.start_delay
        # before, and long after: at rest at start
        y = p2p.evaluate([-1.0, -1e-12, p2p.duration_total, p2p.duration_total + 100.0])
        np.testing.assert_array_equal(y, [[p2p.start, 0, 0, 0]] * 4)

    def test_continuity_at_switches(self, p2p):
        ts = p2p.switch_times
        dt = 1e-9 * p2p.move_time
        left, right = p2p.evaluate(ts - dt), p2p.evaluate(ts)
        span = abs(p2p.distance)
        assert np.max(np.abs(left[:, 0] - right[:, 0])) <= p2p.v_max * dt + 1e-12 * span
        assert np.max(np.abs(left[:, 1] - right[:, 1])) <= p2p.a_max * dt + 1e-12 * p2p.v_max
        if p2p.j_max is not None:  # S-curve: acceleration is continuous too
            assert np.max(np.abs(left[:, 2] - right[:, 2])) <= p2p.j_max * dt + 1e-12 * p2p.a_max

    def test_derivatives_match_finite_differences(self, p2p):
        h = 1e-6 * p2p.move_time
        t = np.linspace(0.0, p2p.duration_total, 20_011)
        t = away_from(t, p2p.switch_times, 5 * h)
        assert t.size > 10_000
        assert_fd_consistent(p2p, t, h)

    def test_symmetric_return(self, p2p):
        """The back move mirrors the out move about the midpoint of the travel."""
        tau = np.linspace(0.0, p2p.move_time, 1001)
        out = p2p.evaluate(p2p.start_delay + tau)
        back = p2p.evaluate(p2p.start_delay + p2p.move_time + p2p.dwell + tau)
        mid = p2p.start + p2p.distance / 2
        np.testing.assert_allclose(back[1:-1, 0] - mid, -(out[1:-1, 0] - mid), atol=1e-12 * abs(p2p.distance))
        np.testing.assert_allclose(back[1:-1, 1], -out[1:-1, 1], atol=1e-12 * p2p.v_max)

    def test_timing(self, p2p):
        assert p2p.period is None
        assert p2p.cycle_time == pytest.approx(2 * (p2p.move_time + p2p.dwell))
        assert p2p.duration_total == pytest.approx(p2p.start_delay + p2p.repeats * p2p.cycle_time)

    def test_windows_are_cruises(self, p2p):
        wins = p2p.windows(p2p.duration_total)
        y_all = p2p.evaluate(fine_grid(p2p, 100_001))
        cruising = np.max(np.abs(y_all[:, 1])) >= p2p.v_max * (1 - 1e-12)
        assert len(wins) == (2 * p2p.repeats if cruising else 0)
        for w in wins:
            assert isinstance(w, Window) and w.name == "constant_speed"
            assert 0.0 <= w.t0 < w.t1 <= p2p.duration_total
            y = p2p.evaluate(np.linspace(w.t0, w.t1, 101))
            np.testing.assert_allclose(np.abs(y[:, 1]), p2p.v_max, rtol=1e-12)
            assert np.all(y[1:-1, 2] == 0.0)
        # only cruises wholly inside the duration
        if wins:
            cut = 0.5 * (wins[0].t0 + wins[0].t1)
            assert p2p.windows(cut) == []
            assert p2p.windows(wins[1].t1) == wins[:2]

    def test_final_window(self, p2p):
        full = p2p.final_window(p2p.duration_total + 1.0)
        t0 = p2p.start_delay + (p2p.repeats - 1) * p2p.cycle_time
        assert full == pytest.approx((t0, t0 + p2p.cycle_time))
        assert p2p.final_window(p2p.start_delay + 0.9 * p2p.cycle_time) == (
            0.0,
            p2p.start_delay + 0.9 * p2p.cycle_time,
        )
        if p2p.repeats > 1:
            d = p2p.start_delay + 1.5 * p2p.cycle_time
            assert p2p.final_window(d) == pytest.approx((p2p.start_delay, p2p.start_delay + p2p.cycle_time))

    @pytest.mark.parametrize("j_max", [None, 4000.0, 100.0])
    def test_distance_sweep_covers_distance(self, j_max):
        """Over distances across every profile-shape threshold, each move lands on d."""
        v, a = 2.0, 40.0
        thresholds = [v * v / a]
        if j_max is not None:
            tj = a / j_max if v * j_max >= a * a else math.sqrt(v / j_max)
            ta = tj + v / a if v * j_max >= a * a else 2 * tj
            thresholds += [v * ta, 2 * a**3 / j_max**2]
        near = [x * f for x in thresholds for f in (1 - 1e-9, 1.0, 1 + 1e-9, 0.95, 1.05)]
        for d in [*np.geomspace(1e-7, 5.0, 41), *near]:
            ref = PointToPoint(d, v, a, j_max)
            tau = np.linspace(0.0, ref.move_time, 2001)
            y = ref.evaluate(tau)
            end = ref.evaluate(ref.move_time * (1 - 1e-9))[0]
            assert end[0] == pytest.approx(d, rel=1e-12, abs=0), d
            assert np.all(y[:, 1] >= -1e-12 * v) and np.all(np.diff(y[:, 0]) >= -1e-15 * d), d
            assert ref.v_peak <= v * (1 + 1e-12) and ref.a_peak <= a * (1 + 1e-12), d
            assert np.max(np.abs(y[:, 2])) <= a * (1 + 1e-9), d
            if j_max is not None:
                assert np.max(np.abs(y[:, 3])) <= j_max * (1 + 1e-9), d

    def test_known_trapezoid_numbers(self):
        ref = PointToPoint(0.5, 2.0, 40.0)
        # accel 0.05 s to 2 m/s covering 0.05 m, cruise 0.2 s, decel 0.05 s
        assert ref.move_time == pytest.approx(0.3)
        np.testing.assert_allclose(ref.evaluate(0.05)[0], [0.05, 2.0, 0.0, 0.0], atol=1e-14)
        assert ref.windows(1.0) == [
            Window("constant_speed", pytest.approx(0.05), pytest.approx(0.25)),
            Window("constant_speed", pytest.approx(0.35), pytest.approx(0.55)),
        ]
        tri = PointToPoint(0.01, 2.0, 40.0)  # triangular: v_peak = sqrt(d a)
        assert tri.v_peak == pytest.approx(math.sqrt(0.4))
        assert tri.move_time == pytest.approx(2 * math.sqrt(0.01 / 40))

    def test_known_scurve_numbers(self):
        # pure-jerk triangular: d = 2 j tj^3
        ref = PointToPoint(0.002, 2.0, 40.0, j_max=2000.0)
        tj = (0.002 / 4000.0) ** (1 / 3)
        assert ref.move_time == pytest.approx(4 * tj)
        assert ref.a_peak == pytest.approx(2000.0 * tj)
        # large j_max tends to the trapezoid (delayed by tj = a / j)
        trap, s = PointToPoint(0.5, 2.0, 40.0), PointToPoint(0.5, 2.0, 40.0, j_max=1e11)
        t = np.linspace(0.0, 0.6, 601)
        np.testing.assert_allclose(s.evaluate(t)[:, 0], trap.evaluate(t)[:, 0], atol=1e-8)

    def test_frozen(self):
        ref = PointToPoint(0.1, 1.0, 1.0)
        with pytest.raises(AttributeError):
            ref.distance = 2.0  # type: ignore[misc]

    @pytest.mark.parametrize(
        "kwargs, name",
        [
            ({"distance": 0.0}, "distance"),
            ({"distance": float("inf")}, "distance"),
            ({"v_max": 0.0}, "v_max"),
            ({"v_max": -2.0}, "v_max"),
            ({"a_max": 0.0}, "a_max"),
            ({"a_max": float("nan")}, "a_max"),
            ({"j_max": 0.0}, "j_max"),
            ({"j_max": -1.0}, "j_max"),
            ({"dwell": -0.1}, "dwell"),
            ({"repeats": 0}, "repeats"),
            ({"repeats": 1.5}, "repeats"),
            ({"start_delay": -1.0}, "start_delay"),
            ({"start": float("nan")}, "start"),
        ],
    )
    def test_validation(self, kwargs, name):
        args = dict(distance=0.1, v_max=1.0, a_max=10.0) | kwargs
        with pytest.raises(ValueError, match=name):
            PointToPoint(**args)

    def test_validation_message_names_value_and_accepted(self):
        with pytest.raises(ValueError, match=r"v_max = -2\.0 is invalid: accepted is a finite number > 0"):
            PointToPoint(0.1, -2.0, 1.0)


# ----------------------------------------------------------------- initialization filter
def integrate_eq23(ref: InitializationFilter, t_eval: np.ndarray) -> np.ndarray:
    """Integrate eq. (23) numerically (DOP853), restarting at the inner reference's switches."""
    b1, b2, b3 = ref.beta
    inner = ref.inner
    piecewise = isinstance(inner, PointToPoint)
    inner_switches = [s for s in inner.switch_times if 0 < s < t_eval[-1]] if piecewise else []
    breaks = [0.0, *inner_switches, t_eval[-1]]
    x = ref.evaluate(0.0)[0, :3]
    out = []
    for lo, hi in zip(breaks[:-1], breaks[1:]):
        jerk_piece = inner.evaluate(0.5 * (lo + hi))[0, 3]  # a move's jerk is constant on a piece

        def rhs(t, x, jerk_piece=jerk_piece):
            r = inner.evaluate(t)[0]
            jerk_r = jerk_piece if piecewise else r[3]
            return [x[1], x[2], jerk_r + b1 * (r[2] - x[2]) + b2 * (r[1] - x[1]) + b3 * (r[0] - x[0])]

        sel = np.append(t_eval[(t_eval >= lo) & (t_eval < hi)], hi)
        sol = solve_ivp(rhs, (lo, hi), x, method="DOP853", rtol=1e-13, atol=1e-15, t_eval=sel)
        assert sol.success, sol.message
        out.append(sol.y[:, :-1].T)
        x = sol.y[:, -1]
    out.append(x[None, :])  # at t_eval[-1]
    return np.vstack(out)


class TestInitializationFilter:
    def test_starts_at_initial_state(self):
        f = InitializationFilter(dcarc_case1(), DCARC_BETA, y0=0.012, v0=-0.3, a0=7.0)
        np.testing.assert_allclose(f.evaluate(0.0)[0, :3], [0.012, -0.3, 7.0], rtol=0, atol=1e-15)

    def test_converges_dcarc_case1(self):
        ref = dcarc_case1()
        f = InitializationFilter(ref, DCARC_BETA, y0=0.0, v0=0.0, a0=0.0)
        t = np.linspace(0.5, 5.0, 4501)
        err = f.evaluate(t) - ref.evaluate(t)
        assert np.max(np.abs(err[:, 0])) < 1e-9
        # and it really differs from y_r early on (y_r''(0) = 3.75 != 0)
        assert abs(f.evaluate(0.04)[0, 0] - ref.evaluate(0.04)[0, 0]) > 1e-4

    def test_triple_pole_closed_form(self):
        """DCARC betas: (s + 50)^3; eps(0) = eps'(0) = 0, eps''(0) = c gives c t^2/2 e^{-50t}."""
        ref = dcarc_case1()
        f = InitializationFilter(ref, DCARC_BETA, y0=0.0, v0=0.0, a0=0.0)
        t = np.linspace(0.0, 2.0, 20001)
        eps = f.evaluate(t) - ref.evaluate(t)
        c = -3.75
        e = np.exp(-50 * t)
        exact = np.column_stack(
            (
                c * t**2 / 2 * e,
                c * (t - 25 * t**2) * e,
                c * (1 - 100 * t + 1250 * t**2) * e,
                c * (-150 + 7500 * t - 62500 * t**2) * e,
            )
        )
        scale = np.max(np.abs(exact), axis=0)
        np.testing.assert_allclose(eps, exact, rtol=0, atol=1e-12 * scale.max())
        for k in range(4):
            np.testing.assert_allclose(eps[:, k], exact[:, k], rtol=0, atol=1e-11 * scale[k])

    @pytest.mark.parametrize(
        "inner, beta, init",
        [
            (dcarc_case1(), DCARC_BETA, (0.0, 0.0, 0.0)),
            (dcarc_case1(), DCARC_BETA, (0.02, 0.5, -3.0)),
            (Sinusoid.cosine(0.1, math.pi, 0.1), (30.0, 300.0, 1000.0), (0.05, 0.0, 0.0)),  # 3 distinct poles
            (Sinusoid(0.1, 3.0), (12.0, 100.0, 400.0), (0.0, 0.1, 0.0)),  # complex poles
            (PointToPoint(0.2, 1.0, 20.0, j_max=1000.0, dwell=0.05), DCARC_BETA, (-0.01, 0.1, 0.0)),
        ],
    )
    def test_matches_solve_ivp(self, inner, beta, init):
        f = InitializationFilter(inner, beta, *init)
        t = np.linspace(0.0, 1.2, 1201)
        num = integrate_eq23(f, t)
        y = f.evaluate(t)
        np.testing.assert_allclose(y[:, :3], num, rtol=0, atol=1e-8)
        # jerk: eq. (23) solved for y_d''' with the exact states
        b1, b2, b3 = f.beta
        r = inner.evaluate(t)
        jerk = r[:, 3] + b1 * (r[:, 2] - y[:, 2]) + b2 * (r[:, 1] - y[:, 1]) + b3 * (r[:, 0] - y[:, 0])
        np.testing.assert_allclose(y[:, 3], jerk, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(jerk))))

    @pytest.mark.parametrize("beta", [DCARC_BETA, (30.0, 300.0, 1000.0), (12.0, 100.0, 400.0)])
    def test_derivatives_match_finite_differences(self, beta):
        f = InitializationFilter(dcarc_case1(), beta, y0=0.01, v0=0.2, a0=-1.0)
        t = np.linspace(1e-3, 1.0, 2001)
        assert_fd_consistent(f, t, h=1e-6)

    def test_expm_times_matches_scipy(self):
        rng = np.random.default_rng(0)
        tau = np.concatenate([[0.0], rng.uniform(0, 50, 200), np.logspace(-8, 3, 50)])
        for a in (
            np.array([[0.0, 1, 0], [0, 0, 1], [-1, -3, -3]]),  # defective (s + 1)^3
            rng.normal(size=(3, 3)),
            np.array([[0.0, 1, 0], [0, 0, 1], [-125000.0, -7500.0, -150.0]]) * 1e-2,
        ):
            ours = expm_times(a, tau)
            ref = scipy.linalg.expm(tau[:, None, None] * a)
            scale = np.max(np.abs(ref), axis=(1, 2), keepdims=True)
            assert np.all(np.abs(ours - ref) <= 1e-11 * np.maximum(scale, 1.0))

    def test_none_means_on_reference(self):
        inner = dcarc_case1()
        t = np.linspace(0.0, 1.0, 101)
        np.testing.assert_array_equal(InitializationFilter(inner).evaluate(t), inner.evaluate(t))
        f = InitializationFilter(inner, y0=0.01)  # only the position starts off the reference
        np.testing.assert_allclose(f.initial_error(), [0.01, 0.0, 0.0], atol=1e-17)
        np.testing.assert_allclose(f.evaluate(0.0)[0, :3], inner.evaluate(0.0)[0, :3] + [0.01, 0, 0], atol=1e-16)

    def test_start_from_fills_only_missing(self):
        f = InitializationFilter(dcarc_case1(), y0=0.5)
        g = f.start_from(1.0, 2.0, 3.0)
        assert (g.y0, g.v0, g.a0) == (0.5, 2.0, 3.0)
        assert (f.y0, f.v0, f.a0) == (0.5, None, None)
        assert g.inner is f.inner and g.beta == f.beta
        h = InitializationFilter(dcarc_case1()).start_from(0.1, 0.0)
        assert (h.y0, h.v0, h.a0) == (0.1, 0.0, 0.0)
        with pytest.raises(ValueError, match="v0"):
            InitializationFilter(dcarc_case1()).start_from(0.0, float("nan"))

    def test_delegation(self):
        p = PointToPoint(0.2, 1.0, 20.0, repeats=2)
        f = InitializationFilter(p)
        assert f.period is None
        assert f.windows(10.0) == p.windows(10.0)
        assert f.final_window(10.0) == p.final_window(10.0)
        s = InitializationFilter(dcarc_case1())
        assert s.period == dcarc_case1().period
        assert s.final_window(3.0) == dcarc_case1().final_window(3.0)

    @pytest.mark.parametrize(
        "kwargs, name",
        [
            ({"beta": (1.0, 1.0, 2.0)}, "beta"),  # b1 b2 < b3: unstable
            ({"beta": (-1.0, 1.0, 0.5)}, "beta"),
            ({"beta": (1.0, 1.0, 0.0)}, "beta"),
            ({"beta": (1.0, 1.0)}, "beta"),
            ({"beta": (1.0, float("nan"), 1.0)}, "beta"),
            ({"y0": float("inf")}, "y0"),
            ({"v0": "fast"}, "v0"),
            ({"a0": float("nan")}, "a0"),
            ({"inner": 3.0}, "inner"),
        ],
    )
    def test_validation(self, kwargs, name):
        args = dict(inner=dcarc_case1()) | kwargs
        with pytest.raises(ValueError, match=name):
            InitializationFilter(**args)

    def test_negative_time_rejected(self):
        f = InitializationFilter(dcarc_case1(), y0=0.1)
        with pytest.raises(ValueError, match="t = "):
            f.evaluate([-0.1, 0.0])
