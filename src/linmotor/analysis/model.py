"""The discrete-time linear model of the loop exactly as :func:`linmotor.sim.simulate` runs it.

Built with python-control from the same stage, controller and options the simulator uses, so
the two cannot disagree on a delay or a filter. Every signal is a sample at ``t_k = k Ts``:

``plant``
    the continuous plant (rigid mover, or the two-mass mode of
    :class:`linmotor.plant.FlexibleMode`, with the current-loop lag of
    :class:`linmotor.plant.CurrentLoop`) discretized by its exact zero-order-hold equivalent
    (``ct.c2d(..., 'zoh')``): the input really is held over each interval. Input: the applied
    input ``up = ua + d`` [V] (``d``: an input disturbance); output: the position ``x`` the
    encoder reads. Friction enters through its slope at the operating velocity (viscous
    terms, Stribeck slope); cogging, quantization and saturation are left out.
``measurement``
    ``y = x + n`` (``n``: measurement noise); ``v = H_v(z) (1 - z^-1)/Ts y``, the backward
    difference and the encoder's Butterworth low-pass (:meth:`linmotor.plant.sensors.Encoder.velocity_filter`).
``computation delay``
    ``ua = u`` (``delay = 0``) or ``ua = z^-1 u`` (``delay = 1``); the controller's
    ``u_prev = z^-1 ua`` (the input applied over the previous interval).
``controller``
    its linear part (:func:`controller_blocks`): PID-FF (DCARC eq (39)); DOB / PI-DOB (PADOB
    eq (14) with the Q-filter of Fig. 2 in its ZOH / Tustin forms); DCARC / ARC with the
    physical-parameter estimates frozen at theta(0), the disturbance estimate's adaptation
    as the integral of p that eqs (40)-(41) identify with a PID's integral, and the robust
    gain at the operating point.

The loop gain ``L`` is broken at the plant input (the controller keeps its own ``u_prev``):
``L = -(ua / w)`` with ``w`` injected in place of ``up``; ``S = 1/(1 + L) = up/d``,
``T = 1 - S``, process sensitivity ``PS = y/d``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from ..control.base import Controller
from ..plant import Friction, LuGre
from ..plant.stage import Stage

from .operating import DEFAULT_VELOCITY

REF = ("r0", "r1", "r2")   # reference row y_d, y_d', y_d'' (no linear part reads the jerk)


class NoLinearPart(ValueError):
    """The controller has no linear time-invariant part this analysis can model."""


@dataclass
class LoopModel:
    """The loop's python-control systems (all discrete, ``dt = Ts``) and how they were built.

    ``closed``: inputs ``r0, r1, r2`` (reference row), ``d`` (input disturbance [V]), ``n``
    (measurement noise [m]); outputs ``y, x, v, u, ua, up``. ``L``, ``S``, ``T``, ``PS``:
    SISO loop gain, sensitivity, complementary and process sensitivity (above).
    ``info``: the operating point, gains used (e.g. the PID-equivalent gains of eqs
    (40)-(41)) and what is left out.
    """

    controller: str
    Ts: float
    closed: object
    L: object
    S: object
    T: object
    PS: object
    plant: object        # discrete plant, up -> x
    info: dict = field(default_factory=dict)

    @property
    def nyquist_hz(self) -> float:
        return 0.5 / self.Ts

    def response(self, sys, f_hz) -> np.ndarray:
        """Complex frequency response of one of the SISO systems at frequencies ``f_hz`` [Hz]."""
        z = np.exp(2j * np.pi * np.asarray(f_hz, float) * self.Ts)
        return _ss_eval(sys, z)


def _ss_eval(sys, z) -> np.ndarray:
    A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    out = np.empty(z.shape, complex)
    eye = np.eye(n)
    for i, zi in enumerate(z.flat):
        out.flat[i] = (D[0, 0] + (C @ np.linalg.solve(zi * eye - A, B))[0, 0]) if n else D[0, 0]
    return out


# ---- small builders ----------------------------------------------------------------------

def _ct():
    import control as ct

    return ct


def gain(inputs, gains, output, Ts):
    """Static block ``output = sum gains_i inputs_i``."""
    ct = _ct()
    D = np.atleast_2d(np.asarray(gains, float))
    return ct.ss(np.zeros((0, 0)), np.zeros((0, D.shape[1])), np.zeros((1, 0)), D, Ts,
                 inputs=list(inputs), outputs=[output])


def ztf(num, den, inp, out, Ts):
    """SISO block from polynomials in z (descending powers), as state space."""
    ct = _ct()
    return ct.ss(ct.tf(np.asarray(num, float), np.asarray(den, float), Ts), inputs=[inp], outputs=[out])


def zinv(num_zinv, den_zinv):
    """Polynomials in z^-1 (``b0 + b1 z^-1 + ...``) as polynomials in z of the same degree."""
    b = np.asarray(num_zinv, float)
    a = np.asarray(den_zinv, float)
    n = max(b.size, a.size)
    return np.concatenate((b, np.zeros(n - b.size))), np.concatenate((a, np.zeros(n - a.size)))


# ---- the plant ------------------------------------------------------------------------------

def friction_slope(plant, velocity: float) -> float:
    """d(friction force)/dv [N/(m/s)] of the plant's friction terms at ``velocity`` (steady sliding)."""
    v = float(velocity)
    total = 0.0
    for t in plant.forces:
        if isinstance(t, Friction):
            def f(w, t=t):
                return float(t.force(0.0, w))
        elif isinstance(t, LuGre):   # steady state: z = g(v) sgn(v), force g sigma0 sgn v + sigma2 v
            def f(w, t=t):
                return float(np.sign(w) * (t.fc + t.fs * np.exp(-(w / t.vs) ** 2)) + t.sigma2 * w)
        else:
            continue
        if v == 0.0:     # Coulomb step at v = 0: only the viscous part is linear
            total += float(t.b if isinstance(t, Friction) else t.sigma2)
            continue
        h = 1e-6 * max(abs(v), 1e-3)
        total += (f(v + h) - f(v - h)) / (2 * h)
    return total


def plant_continuous(plant, velocity: float = DEFAULT_VELOCITY):
    """Continuous state space of the plant's linear part, input u [V] -> sensed position [m].

    States ``[x_1, v_1, (x_2, v_2), (F)]`` as in the compiled kernel.
    """
    ct = _ct()
    m = plant.motor
    b = m.viscous + friction_slope(plant, velocity)
    kf = m.kf
    flex, amp = plant.flexible, plant.amplifier
    nm = 2 if flex is None else 4
    n = nm + (1 if amp is not None else 0)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    m1 = m.total_mass if flex is None else flex.masses(m.total_mass)[0]
    A[0, 1] = 1.0
    A[1, 1] = -b / m1
    if flex is not None:
        m2 = flex.masses(m.total_mass)[1]
        k, c = flex.spring_damper(m.total_mass)
        A[1, 0] += -k / m1
        A[1, 1] += -c / m1
        A[1, 2] = k / m1
        A[1, 3] = c / m1
        A[2, 3] = 1.0
        A[3, 0] = k / m2
        A[3, 1] = c / m2
        A[3, 2] = -k / m2
        A[3, 3] = -c / m2
    if amp is not None:
        w = amp.omega
        A[1, nm] = 1.0 / m1
        A[nm, nm] = -w
        B[nm, 0] = w * kf
    else:
        B[1, 0] = kf / m1
    C[0, 2 if (flex is not None and flex.sensor == "load") else 0] = 1.0
    return ct.ss(A, B, C, np.zeros((1, 1)), inputs=["u"], outputs=["x"])


def plant_discrete(plant, Ts: float, velocity: float = DEFAULT_VELOCITY):
    """Exact ZOH equivalent of :func:`plant_continuous`: input ``up`` [V], output ``x`` [m]."""
    ct = _ct()
    P = ct.c2d(plant_continuous(plant, velocity), Ts, method="zoh")
    return ct.ss(P.A, P.B, P.C, P.D, Ts, inputs=["up"], outputs=["x"])


# ---- the controllers' linear parts -------------------------------------------------------

def _sf_slope(gain_: float, v: float, shape: str = "arctan") -> float:
    gv = gain_ * v
    if shape == "arctan":
        return 2.0 / math.pi * gain_ / (1.0 + gv * gv)
    th = math.tanh(gv)
    return gain_ * (1.0 - th * th)


def _integrator(inp, out, Ts):
    """Rectangular sum including the current sample: ``s_k = s_{k-1} + Ts e_k``."""
    return ztf([Ts, 0.0], [1.0, -1.0], inp, out, Ts)


def _pid_blocks(c, Ts, velocity):
    sfs = c.coulomb_ff * _sf_slope(c.sf_gain, velocity)
    blocks = [
        gain(["y", "r0"], [1, -1], "e", Ts),
        gain(["v", "r1"], [1, -1], "de", Ts),
        # without integral action no integrator state (it would be an unobservable pole at z = 1)
        _integrator("e", "ie", Ts) if c.ki else gain(["e"], [0.0], "ie", Ts),
    ]
    if c.friction_on_desired:
        g = gain(["e", "ie", "de", "r2", "r1"], [-c.kp, -c.ki, -c.kd, c.mass_ff, c.viscous_ff + sfs], "u", Ts)
    else:
        g = gain(["e", "ie", "de", "r2", "r1", "v"], [-c.kp, -c.ki, -c.kd, c.mass_ff, c.viscous_ff, sfs], "u", Ts)
    info = {"kp": c.kp, "ki": c.ki, "kd": c.kd, "friction_ff_slope": sfs,
            "left_out": "the constant disturbance_ff; the friction feedforward enters by its slope at the operating velocity"}
    return blocks + [g], info


def _dob_blocks(c, Ts, velocity):
    from ..control.dob import design_dob_filters

    f = design_dob_filters(c.qfilter, c.Mn, c.Bn, Ts)
    n = f["n"]
    # u path: the step advances the ZOH filter with u_prev and reads its next output, z Hu(z)
    bu = f["bu"]
    numu = np.concatenate((bu[1:], [0.0]))
    blocks = [
        gain(["y", "r0"], [1, -1], "e", Ts),
        gain(["v", "r1", "r2"], [1, -1, 0.5 * Ts], "de", Ts),   # desired velocity at t_k - Ts/2
        gain(["de", "e"], [1, c.lam], "S", Ts),
        _integrator("S", "iS", Ts) if c.KI else gain(["S"], [0.0], "iS", Ts),
        ztf(numu, f["au"], "uprev", "qu", Ts) if n else gain(["uprev"], [1.0], "qu", Ts),
        ztf(*zinv(f["bx"], f["ax"]), "y", "qx", Ts) if n else gain(["y"], [0.0], "qx", Ts),
        gain(["r2", "r1", "S", "de", "iS", "qu", "qx"],
             [c.Mn, c.Bn, -c.K0, -c.Mn * c.lam, -c.KI, 1.0, -1.0], "u", Ts),
    ]
    info = {"Mn": c.Mn, "Bn": c.Bn, "K0": c.K0, "lam": c.lam, "KI": c.KI,
            "q_filter": f"{c.q_kind} order {c.q_order}, {c.q_bandwidth:g} Hz"}
    return blocks, info


def _arc_blocks(c, Ts, velocity):
    from ..control.arc import pid_gains_from_dcarc

    th = np.asarray(c.theta0, float)
    n = c.n_params
    g5 = float(c.gamma[n - 1])
    sfs = _sf_slope(c.sf_gain, velocity, c.friction_shape)
    q = c.harmonics
    # robust gain h^2/(4 eps) of u_s2 (eqs (21)-(22), (30)-(31)) at the operating point:
    # ||phi|| with y_d' = v, y_d'' = 0, the cogging sin/cos pairs of unit norm each
    phin = math.sqrt(velocity ** 2 + (2 / math.pi * math.atan(c.sf_gain * velocity)) ** 2 + q + 1.0)
    g2 = c.robust_gain(phin)
    ks = c.ks1 + g2
    blocks = [gain(["y", "r0"], [1, -1], "e", Ts)]
    if c.velocity == "raw":
        blocks.append(gain(["v", "r1"], [1, -1], "de", Ts))
    else:  # the tracking error differenced
        blocks.append(ztf([1.0 / Ts, -1.0 / Ts], [1.0, 0.0], "e", "de", Ts))
    blocks += [
        gain(["de", "e"], [1, c.k1], "p", Ts),                                   # eq (12)
    ]
    if not g5:            # gamma_5 = 0 freezes theta_5 too
        blocks.append(gain(["p"], [0.0], "th5", Ts))
    elif c.adaptation == "integration_by_parts":
        # eq (37) with phi_5 = 1: theta_5 = gamma_5 (k1 trapezoidal int e + e), int e' dt = e exactly
        h = 0.5 * Ts * c.k1
        blocks.append(ztf([g5 * (h + 1.0), g5 * (h - 1.0)], [1.0, -1.0], "e", "th5", Ts))
    else:                 # eq (35) with tau = phi p: theta_5 integrates p by the trapezoidal rule
        blocks.append(ztf([0.5 * Ts * g5, 0.5 * Ts * g5], [1.0, -1.0], "p", "th5", Ts))
    if c.regressor == "desired":   # DCARC, eq (24): -phi_d^T theta with theta_1..3 frozen
        blocks.append(gain(["r2", "r1", "th5", "p"], [th[0], th[1] + th[2] * sfs, -1.0, -ks], "u", Ts))
    else:                          # ARC, eq (13)-(14): phi from the measured velocity x2 = y_d' + e'
        a = th[1] + th[2] * sfs
        blocks.append(gain(["r2", "de", "r1", "th5", "p"], [th[0], -th[0] * c.k1 + a, a, -1.0, -ks], "u", Ts))
    eq = pid_gains_from_dcarc(c.k1, ks, g5)
    info = {"k1": c.k1, "ks1": c.ks1, "robust_gain": g2, "ks_effective": ks, "gamma5": g5,
            "pid_equivalent": eq,
            "frozen": "theta_1..theta_4 (M, B, Af, cogging) at theta(0); projection inactive"}
    return blocks, info


def controller_blocks(controller: Controller, Ts: float, velocity: float = DEFAULT_VELOCITY):
    """The linear part of ``controller`` as python-control blocks (inputs y, v, r0..r3, uprev;
    output u) and a dict describing it. Raises :class:`NoLinearPart` for any other controller."""
    from ..control.arc import _AdaptiveRobust
    from ..control.dob import DOBController
    from ..control.pid import PIDFF

    if isinstance(controller, PIDFF):
        return _pid_blocks(controller, Ts, velocity)
    if isinstance(controller, DOBController):
        return _dob_blocks(controller, Ts, velocity)
    if isinstance(controller, _AdaptiveRobust):
        return _arc_blocks(controller, Ts, velocity)
    from ..control.padob import PADOB

    if isinstance(controller, PADOB):
        raise NoLinearPart(
            f"controller = {controller.name!r} is invalid for the loop analysis: its periodic adaptation "
            "(17)-(18) is a one-period memory, not a linear part; accepted are PID-FF, DOB/PI-DOB, ARC and "
            "DCARC (analyze DOB for PADOB's first phase)")
    raise NoLinearPart(
        f"controller = {getattr(controller, 'name', controller)!r} ({type(controller).__name__}) is invalid for "
        "the loop analysis: it has no linear part this analysis models; accepted are PID-FF, DOB/PI-DOB, ARC and DCARC")


def _velocity_blocks(encoder, Ts):
    vb, va = encoder.velocity_filter(Ts)
    # backward difference (1 - z^-1)/Ts, then the low-pass H_v(z)
    num = np.polymul([1.0 / Ts, -1.0 / Ts], vb)
    den = np.polymul([1.0, 0.0], va)
    num, den = zinv(num, den)
    return [ztf(num, den, "y", "v", Ts)]


def loop_model(stage: Stage, controller: Controller, options=None, velocity: float = DEFAULT_VELOCITY,
               **kw) -> LoopModel:
    """The discrete-time linear model of ``controller`` on ``stage`` as simulated with ``options``
    (a :class:`linmotor.sim.SimOptions`, or its fields as keywords), linearized at ``velocity`` [m/s]."""
    from ..sim.engine import SimOptions

    ct = _ct()
    opt = options if options is not None else SimOptions(**kw)
    if not isinstance(stage, Stage):
        raise ValueError(f"stage = {stage!r} is invalid: accepted is a linmotor.Stage")
    V.finite("velocity", velocity)
    Ts = opt.Ts
    stage.plant.check_sampling(Ts, Ts / opt.substeps)
    cblocks, info = controller_blocks(controller, Ts, velocity)
    P = plant_discrete(stage.plant, Ts, velocity)
    delay = ztf([1.0], [1.0, 0.0], "u", "ua", Ts) if opt.delay else gain(["u"], [1.0], "ua", Ts)
    uprev = ztf([1.0], [1.0, 0.0], "ua", "uprev", Ts)
    common = [*cblocks, *_velocity_blocks(stage.encoder, Ts), delay, uprev,
              gain(["x", "n"], [1.0, 1.0], "y", Ts)]
    closed = ct.interconnect(
        [P, gain(["ua", "d"], [1.0, 1.0], "up", Ts), *common],
        inplist=[*REF, "d", "n"], outlist=["y", "x", "v", "u", "ua", "up"], inputs=[*REF, "d", "n"],
        outputs=["y", "x", "v", "u", "ua", "up"], check_unused=False)
    Pw = ct.ss(P.A, P.B, P.C, P.D, Ts, inputs=["w"], outputs=["x"])
    opened = ct.interconnect([Pw, *common], inplist=["w", *REF, "n"], outlist=["ua"], inputs=["w", *REF, "n"],
                             outputs=["ua"], check_unused=False)
    L = -opened[0, 0]
    d = closed.input_labels.index("d")
    S = closed[closed.output_labels.index("up"), d]
    T = -closed[closed.output_labels.index("ua"), d]
    PS = closed[closed.output_labels.index("y"), d]
    info = {"operating_velocity": velocity, "delay": opt.delay, "Ts": Ts, **info,
            "plant": _plant_info(stage.plant, velocity)}
    return LoopModel(controller=controller.name, Ts=Ts, closed=closed, L=L, S=S, T=T, PS=PS, plant=P, info=info)


def _plant_info(plant, velocity) -> dict:
    m = plant.motor
    out = {"total_mass": m.total_mass, "kf": m.kf, "viscous": m.viscous,
           "friction_slope": friction_slope(plant, velocity)}
    if plant.flexible is not None:
        f = plant.flexible
        out["flexible"] = {"frequency": f.frequency, "antiresonance": f.antiresonance if f.sensor == "motor" else None,
                           "damping": f.damping, "load_fraction": f.load_fraction, "sensor": f.sensor}
    if plant.amplifier is not None:
        out["amplifier_bandwidth"] = plant.amplifier.bandwidth
    return out
