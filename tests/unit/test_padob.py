"""PADOB: the paper's claims on a 10-period run, the memory, the decomposition, bad input."""

import math

import numpy as np
import pytest

from linmotor import scenarios
from linmotor.control import registry
from linmotor.control.base import ControlContext
from linmotor.control.padob import DEFAULT_LEAD, PADOB, learning_filter
from linmotor.metrics import per_period_max
from linmotor.reference import InitializationFilter, PointToPoint, Reference, Sinusoid

TS = 2e-4
REF = Sinusoid.cosine(0.1, math.pi, 0.1)


def _ctx(ref=REF, Ts=TS):
    return ControlContext(Ts=Ts, n_samples=100, reference=ref, y0=0.0)


@pytest.fixture(scope="module")
def runs(builtin_run):
    out = {}
    for case in (1, 2):
        for name in ("PI-DOB", "PADOB"):
            r = builtin_run(f"padob-case{case}", name, 20.0)
            out[case, name] = (r, np.array(per_period_max(r.t, r.e, 2.0, r.duration)) * 1e6)
    return out


def test_padob_per_period_error_falls_and_beats_pi_dob(runs):
    for case in (1, 2):
        pa = runs[case, "PADOB"][1]
        pi = runs[case, "PI-DOB"][1]
        assert len(pa) == 10
        # falls over the first 10 periods: learning starts at period 3, then strictly decreasing
        assert np.all(np.diff(pa[2:]) < 0), pa
        assert pa[-1] < 0.25 * pa[1]
        # ends at least 3 times below PI-DOB
        assert pa[-1] * 3.0 <= pi[-1], (case, pa[-1], pi[-1])


def test_default_lead_meets_the_measured_bounds(runs):
    """The PADOB preset's phase lead (docs/padob.md, lead table: 1.61 / 0.207 µm in Case 1, 1.46 /
    0.198 µm in Case 2): period 10 ends below 2.5 µm with a last-period RMS below 0.3 µm, where
    the same law without a lead ends at 4.57 / 0.319 µm."""
    from linmotor.metrics import per_period_rms

    assert registry.make("PADOB").lead == DEFAULT_LEAD > 0
    for case in (1, 2):
        r, pm = runs[case, "PADOB"]
        rms = np.array(per_period_rms(r.t, r.e, 2.0, r.duration)) * 1e6
        assert pm[9] <= 2.5 and rms[-1] <= 0.3, (case, pm[9], rms[-1])
        assert pm[9] <= 1.7 and rms[-1] <= 0.22, (case, pm[9], rms[-1])  # the table's figures, 6 % margin


def test_case2_within_30_percent_of_case1(runs):
    e1 = runs[1, "PADOB"][1][-1]
    e2 = runs[2, "PADOB"][1][-1]
    assert abs(e2 - e1) <= 0.3 * e1, (e1, e2)


def test_phase_switch_after_two_periods_of_travel_or_of_time(builtin_run):
    # PADOB-paper: switch = "travel", the paper's x_s >= 2 x_sp (x_sp = 0.4 m per period)
    r = builtin_run("padob-case1", "PADOB-paper", 7.0)
    ph, xs = r.signals["phase"], r.signals["x_s"]
    k = int(np.argmax(ph > 0.5))
    assert k > 0 and np.all(ph[k:] == 1.0) and np.all(ph[:k] == 0.0)
    assert xs[k] >= 0.8 > xs[k - 1]
    assert abs(r.t[k] - 4.0) < 0.02
    # PADOB: switch = "samples", at exactly two periods of samples (2 N = 20000)
    r = builtin_run("padob-case1", "PADOB", 20.0)  # the run of the `runs` fixture
    ph = r.signals["phase"]
    k = int(np.argmax(ph > 0.5))
    assert k == 20000 and np.all(ph[k:] == 1.0) and np.all(ph[:k] == 0.0)
    # before the switch PADOB is the DOB law: identical to the DOB preset up to the switch
    d = builtin_run("padob-case1", "DOB", 4.0)
    assert d.t.size == k
    np.testing.assert_allclose(r.u[:k], d.u, atol=1e-9)


def test_decomposition_initializes_from_dob_output(builtin_run):
    """Eqs (12)-(13): over the first PADOB period, a_M(k) + K1 S(k) = even part and
    b_B(k) + K2 S(k) = odd part (about P/2) of the DOB output of the last DOB period."""
    sc = scenarios.load("padob-case1")
    r = builtin_run("padob-case1", "PADOB-paper", 7.0)
    c = sc.controller("PADOB-paper")
    k = int(np.argmax(r.signals["phase"] > 0.5))
    N = 10000
    tau, S = r.signals["tau_hat"], r.signals["S"]
    taup = np.empty(N)
    idx = np.arange(k - N, k)
    taup[idx % N] = tau[idx]
    ks = np.arange(k, k + N)
    j = ks % N
    jm = (N - j) % N
    np.testing.assert_allclose(r.signals["a_M"][ks] + c.K1 * S[ks], 0.5 * (taup[j] + taup[jm]), atol=1e-9)
    np.testing.assert_allclose(r.signals["b_B"][ks] + c.K2 * S[ks], 0.5 * (taup[j] - taup[jm]), atol=1e-9)
    # friction is odd about P/2 and dominates the odd part: about +-20 N while moving
    assert 10.0 < np.median(0.5 * (taup[j] - taup[jm])[(j > 1000) & (j < 4000)]) < 30.0


def test_paper_variant_is_the_pure_periodic_update():
    """PADOB-paper: a_M(k) = a_M(k - N) - K1 S(k) exactly (eq (17)), b_B likewise (eq (18))."""
    sc = scenarios.load("padob-case2")
    r = sc.run("PADOB-paper", duration=9.0)
    k = int(np.argmax(r.signals["phase"] > 0.5))
    N = 10000
    a, b, S = r.signals["a_M"], r.signals["b_B"], r.signals["S"]
    c = sc.controller("PADOB-paper")
    ks = np.arange(k + N, r.t.size)
    np.testing.assert_allclose(a[ks], a[ks - N] - c.K1 * S[ks], atol=1e-9)
    np.testing.assert_allclose(b[ks], b[ks - N] - c.K2 * S[ks], atol=1e-9)
    assert (c.Mn, c.Bn) == (10.0, 60.0)


def test_learning_filter_is_zero_phase_unit_dc():
    q = learning_filter(150.0, 81, TS)
    np.testing.assert_allclose(q, q[::-1])
    assert q.sum() == pytest.approx(1.0)
    assert learning_filter(None, 1, TS).tolist() == [1.0]


class _Ramp(Reference):
    """A reference that never repeats."""

    def evaluate(self, t):
        t = np.atleast_1d(np.asarray(t, float))
        return np.column_stack((0.01 * t, np.full_like(t, 0.01), 0 * t, 0 * t))


def test_no_period_raises():
    with pytest.raises(ValueError, match=r"reference.period = None is invalid.*periodic reference"):
        PADOB().compile(_ctx(_Ramp()))


def test_point_to_point_moves_give_padob_their_cycle_time():
    """Back-and-forth moves repeat with their cycle time: PADOB learns over it (rounded to a sample)."""
    ref = PointToPoint(distance=0.1, v_max=0.5, a_max=5.0, dwell=0.05, repeats=4, start_delay=0.1)
    assert ref.period is None and ref.repeat_period == ref.cycle_time
    cc = PADOB().compile(_ctx(ref))
    p = cc.parameters()
    assert p["N"] == round(ref.cycle_time / TS) and p["x_sp"] == pytest.approx(0.2)
    assert cc.warnings == ()
    filtered = PADOB().compile(_ctx(InitializationFilter(ref))).parameters()
    assert filtered["N"] == p["N"] and filtered["x_sp"] == p["x_sp"]


def test_a_period_other_than_the_references_is_a_warning():
    """More than one sample away from the reference's period: the run says so; within one: not."""
    cc = PADOB(period=1.5).compile(_ctx())
    assert len(cc.warnings) == 1 and cc.warnings[0].startswith("period: PADOB's period = 1.5 s differs from the "
                                                               "reference's period 2 s by 2500 samples")
    assert PADOB(period=2.0 + TS).compile(_ctx()).warnings == ()
    assert len(PADOB(period=2.0 + 2 * TS).compile(_ctx()).warnings) == 1


@pytest.mark.parametrize("kw, words", [
    (dict(period=0.0), ["period", "0.0", "> 0"]),
    (dict(period=-2.0), ["period", "-2.0"]),
    (dict(Mn=0.0), ["Mn", "0.0", "> 0"]),
    (dict(Mn=-3.0), ["Mn", "-3.0"]),
    (dict(q_order=1), ["q_order", "1", ">= 2"]),
    (dict(K1=0.0), ["K1", "0.0"]),
    (dict(K2=-1.0), ["K2", "-1.0"]),
    (dict(lam=0.0), ["lam", "0.0"]),
    (dict(learning_taps=80), ["learning_taps", "80", "odd"]),
    (dict(forgetting=0.0), ["forgetting", "0.0"]),
    (dict(forgetting=1.5), ["forgetting", "1.5"]),
    (dict(lead=-1), ["lead", "-1", ">= 0"]),
    (dict(lead=2.5), ["lead", "2.5", "integer"]),
])
def test_bad_parameters_raise(kw, words):
    with pytest.raises(ValueError) as exc:
        PADOB(**kw)
    for w in words:
        assert w in str(exc.value)


def test_compile_time_checks():
    with pytest.raises(ValueError, match=r"q_bandwidth = 3000.0 Hz is invalid.*Nyquist"):
        PADOB(q_bandwidth=3000.0).compile(_ctx())
    with pytest.raises(ValueError, match=r"period = 2.00003 s is invalid.*integer number"):
        PADOB(period=2.00003).compile(_ctx())
    with pytest.raises(ValueError, match=r"learning_cutoff = 2600.0 Hz is invalid"):
        PADOB(learning_cutoff=2600.0).compile(_ctx())
    with pytest.raises(ValueError, match=r"lead = 9960 is invalid: accepted is an integer from 0 to 9959 samples"):
        PADOB(lead=9960).compile(_ctx())
    assert PADOB(lead=9959).compile(_ctx()).parameters()["L"] == 10000 + 40 + 9959 + 1
    cc = PADOB().compile(_ctx())
    assert cc.signal_names == ("tau_hat", "a_M", "b_B", "S", "phase", "x_s")


def test_presets():
    p = registry.make("PADOB-paper", Mn=10.0, Bn=60.0)
    assert p.learning_cutoff is None and p.forgetting == 1.0 and p.name == "PADOB-paper" and p.lead == 0
    d = registry.make("PADOB")
    assert d.learning_cutoff == 150.0 and d.name == "PADOB"


@pytest.mark.slow
def test_robust_memory_does_not_grow_where_the_paper_update_does():
    """40 periods with a one-sample computation delay: the default PADOB settles, while the
    paper's pure periodic integrator collects high-frequency content (input chatter grows).
    (The full 100-period comparison is benchmarks/bench_padob_long.py.)"""
    sc = scenarios.load("padob-case1", {"sim.delay": 1})
    out = {}
    for name in ("PADOB", "PADOB-paper"):
        r = sc.run(name, duration=80.0)
        pm = np.array(per_period_max(r.t, r.e, 2.0, r.duration))
        out[name] = (pm, np.max(np.abs(r.u[-10000:])))
    pm, u_last = out["PADOB"]
    assert pm[-5:].max() <= 1.5 * pm.min()
    assert u_last < 100.0
    assert out["PADOB-paper"][1] > 2.0 * u_last
    assert out["PADOB-paper"][0][-1] > out["PADOB-paper"][0].min() * 1.5


def test_dob_velocity_and_padob_switch_are_parameters():
    from linmotor.control import registry

    s = scenarios.load("padob-case1")
    half = s.run("DOB", 1.0)
    raw = scenarios.load("padob-case1", {"controllers[DOB].params.velocity": "raw"}).run("DOB", 1.0)
    # raw compares v with xd'(t_k) instead of xd'(t_k) - Ts/2 xd'': the error follows the bias,
    # about +Ts/2 xd''/lam (xd'' = 0.1 pi^2 cos(pi t))
    d = (raw.e - half.e)[500:5000]
    expected = 0.5 * 2e-4 * half.ref[500:5000, 2] / 60.0
    assert float(np.corrcoef(d, expected)[0, 1]) > 0.95
    slope = float(np.dot(d, expected) / np.dot(expected, expected))
    assert 0.8 < slope < 1.6, slope
    for bad in ({"velocity": "half"}, {"switch": "time"}, {"switch_periods": 0.5}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            registry.make("PADOB", **bad)
    assert registry.make("PADOB").switch == "samples" and registry.make("PADOB-paper").switch == "travel"


P2P_SCENARIO = """name = "p2p"
duration = 3.0
[plant]
motor = { mass = 2.4, kf = 1.0 }
forces = [{ type = "cogging_harmonics", pitch = 0.02, amplitudes = [4.0], phases = [0.3] },
          { type = "friction", fc = 3.0 }]
[sim]
Ts = 1e-4
[reference]
type = "point_to_point"
distance = 0.05
v_max = 0.2
a_max = 5.0
j_max = 500.0
dwell = 0.1
repeats = 4
start_delay = 0.1
[[controllers]]
name = "DOB"
params = { Mn = 2.4, Bn = 0.0 }
[[controllers]]
name = "PADOB"
params = { Mn = 2.4, Bn = 0.0 }
"""


def test_padob_learns_over_the_cycles_of_point_to_point_moves(tmp_path):
    """No period to give: PADOB takes the moves' cycle time, and its last cycle beats the DOB's."""
    f = tmp_path / "p2p.toml"
    f.write_text(P2P_SCENARIO)
    sc = scenarios.load(str(f))
    dob, padob = sc.run("DOB"), sc.run("PADOB")
    assert padob.info.warnings == ()
    e_last = [r.metrics()["e_final_um"] for r in (dob, padob)]  # the last complete cycle
    assert e_last[1] < 0.7 * e_last[0], e_last


SHORT = {"reference.omega": 10.0 * math.pi, "duration": 1.0}  # period 0.2 s = 1000 samples, 5 periods


def _replay(r, c, Ts, lead):
    """(17)-(18) of PADOB replayed from a run's own S and tau_hat, in the kernel's order of operations:
    the applied a_M(k) = f sum_i q_i w(k - N + i) - K1 S(k) and the memory w(k - lead) =
    f sum_i q_i w(k - lead - N + i) - K1 S(k); for lead = 0 the stored value is the applied one."""
    N = int(round(0.2 / Ts))
    q = learning_filter(c.learning_cutoff, c.learning_taps, Ts).tolist()
    m = (len(q) - 1) // 2
    L = N + m + lead + 1
    fg = c.forgetting
    S, tau = r.signals["S"], r.signals["tau_hat"]
    k0 = int(np.argmax(r.signals["phase"] > 0.5))
    taup = [0.0] * N
    for i in range(k0 - N, k0):
        taup[i % N] = float(tau[i])
    out = []
    for K, sign in ((c.K1, 1.0), (c.K2, -1.0)):
        w = [0.0] * L
        for i in range(k0 - N - m - lead, k0):      # eqs (12)-(13) on the last DOB period
            ta, tm = taup[i % N], taup[(N - i % N) % N]
            w[i % L] = 0.5 * (ta + tm) if sign > 0 else 0.5 * (ta - tm)
        got = np.empty(r.t.size - k0)

        def mem(kk):
            acc = 0.0
            for i in range(-m, m + 1):
                acc += q[i + m] * w[(kk - N + i) % L]
            return fg * acc

        for k in range(k0, r.t.size):
            Sk = float(S[k])
            a = mem(k) - K * Sk
            if lead == 0:
                w[k % L] = a
            else:
                w[(k - lead) % L] = mem(k - lead) - K * Sk
            got[k - k0] = a
        out.append(got)
    return k0, out


@pytest.mark.parametrize("lead", [0, 7])
def test_memory_update_is_the_law_bit_for_bit(lead):
    """lead = 0 is the law without a lead (the stored estimate is the applied one), bit for bit;
    lead = m updates the slot m samples back. Replayed in Python from the run's own S."""
    sc = scenarios.load("padob-case1", {**SHORT, "controllers[PADOB].params.lead": lead})
    c = sc.controller("PADOB")
    r = sc.run("PADOB")
    k0, (a, b) = _replay(r, c, sc.options.Ts, lead)
    assert k0 == 2000 and c.lead == lead
    assert np.array_equal(r.signals["a_M"][k0:], a)
    assert np.array_equal(r.signals["b_B"][k0:], b)
