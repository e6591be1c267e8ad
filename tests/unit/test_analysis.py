"""The loop analysis: the model is the simulated loop, and its margins are right."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from linmotor.analysis import NoLinearPart, loop_model, margins
from linmotor.analysis.model import plant_discrete
from linmotor.analysis.signals import Chirp
from linmotor.control import registry
from linmotor.plant import CurrentLoop, FlexibleMode, Motor, Plant
from linmotor.plant.sensors import Encoder
from linmotor.sim import SimOptions, SimulationDiverged, simulate
from linmotor.plant.stage import Stage

from helpers import Sequence

# DCARC with its physical-parameter adaptation off, its friction estimate zero (S_f of the
# desired velocity is nonlinear) and no robust term: the simulated law is then linear
_LIN = dict(robust=False, gamma=(0.0,) * 9 + (1000.0,), theta0=(0.1, 0.2, 0.0) + (0.0,) * 7,
            theta_min=(0.08, 0.15, 0.0) + (-0.1,) * 6 + (-0.5,))
CASES = [
    ("PID", dict(coulomb_ff=0.0), "dcarc"),
    ("DCARC1", _LIN, "dcarc"),
    ("ARC", dict(_LIN, velocity="error_difference"), "dcarc"),
    ("DCARC1-fast", dict(_LIN, velocity="error_difference", adaptation="integration_by_parts"), "dcarc"),
    ("DOB", dict(Mn=12.0, Bn=72.68), "padob"),
    ("PI-DOB", dict(Mn=10.0, Bn=60.0, q_kind="butterworth", q_order=2, q_bandwidth=150.0), "padob"),
]


def _stage(kind, flexible=None, amplifier=None, encoder=None):
    motor = Motor(12.0, viscous=72.38) if kind == "padob" else Motor.from_normalized(0.1, 0.2, 69.0)
    enc = encoder or Encoder(resolution=0.0, velocity_cutoff=1000.0, velocity_filter_order=2)
    return Stage(Plant(motor, flexible=flexible, amplifier=amplifier), enc)


def _model_response(model, ref, t):
    import control as ct  # python-control: imported by the tests that use it, not at collection

    R = ref.evaluate(t)
    z = np.zeros_like(t)
    out = ct.forced_response(model.closed, T=t, U=np.vstack([R[:, 0], R[:, 1], R[:, 2], z, z]))
    return out.outputs[model.closed.output_labels.index("y")], out.outputs[model.closed.output_labels.index("u")]


@pytest.mark.parametrize("name, params, kind", CASES, ids=[c[0] for c in CASES])
def test_model_is_the_simulated_loop_on_a_linear_plant(name, params, kind):
    """Chirp reference, one-sample delay, filtered velocity: model and simulation agree to 1e-9."""
    c = registry.make(name, **params)
    st = _stage(kind)
    opt = SimOptions(Ts=2e-4, delay=1)
    ref = Chirp(1e-7, 1.0, 300.0, 0.4)   # small: DCARC's projection bounds stay inactive
    res = simulate(st, c, ref, 0.4, opt)
    y, u = _model_response(loop_model(st, c, opt, velocity=0.0), ref, res.t)
    assert np.max(np.abs(y - res.y)) <= 1e-9 * np.max(np.abs(res.y))
    assert np.max(np.abs(u - res.u_cmd)) <= 1e-9 * np.max(np.abs(res.u_cmd))


@pytest.mark.parametrize("name, params, kind", CASES[:1] + CASES[3:4], ids=["PID", "DOB"])
def test_model_is_the_simulated_loop_with_flexible_mode_and_current_loop(name, params, kind):
    c = registry.make(name, **params)
    st = _stage(kind, FlexibleMode(600.0, 0.05, 0.3, "motor"), CurrentLoop(3000.0))
    opt = SimOptions(Ts=2e-4, substeps=40, delay=1)   # RK4 error of the 600 Hz mode below 1e-9
    ref = Chirp(1e-7, 1.0, 300.0, 0.3)
    res = simulate(st, c, ref, 0.3, opt)
    y, u = _model_response(loop_model(st, c, opt, velocity=0.0), ref, res.t)
    assert np.max(np.abs(y - res.y)) <= 1e-9 * np.max(np.abs(res.y))


def _hand_margins(M, B, Kp, Ki, Kd, T):
    """PID on 1/(s (M s + B)) from the ZOH formula, margins by root finding on the unit circle."""
    a = B / M
    E = math.exp(-a * T)
    num = np.array([T - (1 - E) / a, (1 - E) / a - T * E]) / B          # ZOH of 1/(s(Ms+B))
    den = np.polymul([1.0, -1.0], [1.0, -E])
    # C(z) = Kp + Ki T z/(z-1) + Kd (z-1)/(T z) over the common denominator z (z - 1)
    cnum = np.polyadd(np.polyadd(Kp * np.array([1.0, -1.0, 0.0]), Ki * T * np.array([1.0, 0.0, 0.0])),
                      Kd / T * np.polymul([1.0, -1.0], [1.0, -1.0]))
    cden = np.array([1.0, -1.0, 0.0])

    def L(f):
        z = np.exp(2j * np.pi * f * T)
        return np.polyval(cnum, z) * np.polyval(num, z) / (np.polyval(cden, z) * np.polyval(den, z))

    fc = brentq(lambda f: abs(L(f)) - 1.0, 10.0, 1000.0)
    pm = 180.0 + math.degrees(np.angle(L(fc)))
    fp = brentq(lambda f: L(f).imag, 500.0, 2400.0)
    gm = -20 * math.log10(abs(L(fp)))
    f = np.linspace(1.0, 0.5 / T, 2_000_001)
    mm = float(np.min(np.abs(1 + L(f))))
    return {"crossover_hz": fc, "phase_margin_deg": pm, "gain_margin_db": gm, "gain_margin_hz": fp,
            "modulus_margin": mm}


def test_margins_of_the_papers_pid_agree_with_a_hand_built_z_domain_loop():
    c = registry.make("PID")   # Kp = 16000, Ki = 3e5, Kd = 50
    st = Stage(Plant(Motor.from_normalized(0.1, 0.2, 69.0)), Encoder())
    got = margins(loop_model(st, c, SimOptions(Ts=2e-4, delay=0)))
    want = _hand_margins(0.1, 0.2, 16000.0, 3e5, 50.0, 2e-4)
    assert got["closed_loop_stable"] is True
    for k, v in want.items():
        assert got[k] == pytest.approx(v, rel=5e-3), k
    assert got["sensitivity_peak_db"] == pytest.approx(-20 * math.log10(want["modulus_margin"]), rel=5e-3)


def test_eqs_40_41_dcarc_and_pid_loops_nearly_coincide():
    st = Stage(Plant(Motor.from_normalized(0.1, 0.2, 69.0)), Encoder())
    opt = SimOptions()
    pid = margins(loop_model(st, registry.make("PID"), opt))
    m = loop_model(st, registry.make("DCARC1"), opt)
    eq = m.info["pid_equivalent"]
    assert eq["ki"] == pytest.approx(3e5) and eq["kd"] == pytest.approx(m.info["ks_effective"])
    dc = margins(m)
    assert abs(dc["phase_margin_deg"] - pid["phase_margin_deg"]) < 2.0
    assert dc["crossover_hz"] == pytest.approx(pid["crossover_hz"], rel=0.03)


def test_rigid_tuned_pid_destabilized_by_a_200_hz_mode_as_predicted():
    """The paper's PID on the rigid stage has ~55 deg; a 200 Hz mode seen by a load-side encoder
    makes the loop unstable. The model's unstable pole predicts the simulated oscillation.
    (Without the friction feedforward, whose saturating S_f would turn the growth into a limit
    cycle: the plant has no friction here.)"""
    c = registry.make("PID", coulomb_ff=0.0)
    opt = SimOptions()
    rigid = margins(loop_model(_stage("dcarc"), c, opt))
    assert rigid["closed_loop_stable"] and rigid["phase_margin_deg"] > 45
    mode = FlexibleMode(200.0, 0.02, 0.3, "load")
    st = _stage("dcarc", mode, encoder=Encoder(resolution=0.0))
    model = loop_model(st, c, opt)
    flex = margins(model)
    assert flex["closed_loop_stable"] is False
    poles = np.asarray(model.closed.poles())
    p = poles[np.argmax(np.abs(poles))]
    f_pred = abs(np.angle(p)) / (2 * np.pi * opt.Ts)
    rate_pred = math.log(abs(p)) / opt.Ts
    assert 150.0 < f_pred < 300.0
    # a tiny initial offset, zero reference: the simulation grows at the predicted mode
    st0 = Stage(Plant(st.plant.motor, flexible=mode, x0=1e-15), st.encoder)
    still = Chirp(0.0, 1.0, 1.0, 1.0)
    with pytest.raises(SimulationDiverged):
        simulate(st0, c, still, 1.0, opt)
    res = simulate(st0, c, still, 0.12, opt)
    y, t = res.y[200:], res.t[200:]
    i = np.flatnonzero(np.sign(y[:-1]) != np.sign(y[1:]))
    tz = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])     # interpolated zero crossings
    f_sim = (tz.size - 1) / (2 * (tz[-1] - tz[0]))
    assert f_sim == pytest.approx(f_pred, rel=0.02)
    env = [np.max(np.abs(y[j:j + 100])) for j in (y.size - 200, y.size - 100)]
    rate_sim = math.log(env[1] / env[0]) / (100 * opt.Ts)
    assert rate_sim == pytest.approx(rate_pred, rel=0.05)


def test_collocated_mode_keeps_the_loop_stable_with_extra_crossovers():
    m = margins(loop_model(_stage("dcarc", FlexibleMode(200.0, 0.02, 0.3, "motor"), encoder=Encoder()),
                           registry.make("PID"), SimOptions()))
    assert m["closed_loop_stable"] is True
    assert len(m["gain_crossovers_hz"]) == 3       # the resonance peak crosses 0 dB twice more
    assert any(180 < f < 220 for f in m["gain_crossovers_hz"])


def test_current_loop_lag_shows_in_the_phase_at_its_bandwidth():
    Ts = 2e-4
    P0 = plant_discrete(Plant(Motor(1.0)), Ts)
    P1 = plant_discrete(Plant(Motor(1.0), amplifier=CurrentLoop(300.0)), Ts)
    z = np.exp(2j * np.pi * 300.0 * Ts)
    r = (P1.C @ np.linalg.solve(z * np.eye(P1.nstates) - P1.A, P1.B))[0, 0] / \
        (P0.C @ np.linalg.solve(z * np.eye(P0.nstates) - P0.A, P0.B))[0, 0]
    assert math.degrees(np.angle(r)) == pytest.approx(-45.0, abs=0.5)
    assert abs(r) == pytest.approx(1 / math.sqrt(2), rel=0.01)
    st = Stage(Plant(Motor.from_normalized(0.1, 0.2, 69.0)), Encoder())
    st1 = Stage(Plant(Motor.from_normalized(0.1, 0.2, 69.0), amplifier=CurrentLoop(300.0)), Encoder())
    a = margins(loop_model(st, registry.make("PID"), SimOptions()))
    b = margins(loop_model(st1, registry.make("PID"), SimOptions()))
    lag = math.degrees(math.atan(b["crossover_hz"] / 300.0))   # first-order lag at the crossover
    assert a["phase_margin_deg"] - b["phase_margin_deg"] == pytest.approx(lag, abs=1.5)


def test_controller_without_a_linear_part_says_so():
    st = _stage("padob")
    with pytest.raises(NoLinearPart, match="PADOB.*one-period memory"):
        loop_model(st, registry.make("PADOB"), SimOptions())
    with pytest.raises(NoLinearPart, match="no linear part"):
        loop_model(st, Sequence(np.zeros(3)), SimOptions())
