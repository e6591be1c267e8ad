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

from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from ..control.base import Controller
from ..control.linear import LinearPart, NoLinearPart, gain, zinv, ztf
from ..plant.stage import Stage
from .operating import DEFAULT_VELOCITY

__all__ = ["LoopModel", "NoLinearPart", "controller_blocks", "controller_side", "evaluate", "forces_left_out",
           "friction_slope", "loop_model", "plant_continuous", "plant_discrete"]

REF = ("r0", "r1", "r2")   # reference row y_d, y_d', y_d'' (no linear part reads the jerk)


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
    z = np.asarray(z, complex)
    if not n:
        return np.full(z.shape, D[0, 0], complex)
    # (z_i I - A) x_i = B for every z_i at once (one batched LAPACK solve)
    x = np.linalg.solve(z.reshape(-1, 1, 1) * np.eye(n) - A, np.broadcast_to(B.astype(complex), (z.size, n, 1)))
    return (D[0, 0] + (C @ x)[:, 0, 0]).reshape(z.shape)


def _ct():
    import control as ct

    return ct


# ---- the plant ------------------------------------------------------------------------------

def friction_slope(plant, velocity: float) -> float:
    """d(force)/dv [N/(m/s)] of the plant's force terms at ``velocity`` (steady sliding): the sum of
    their :meth:`~linmotor.plant.forces.ForceTerm.slope` (a term without one is left out, and named
    by :func:`forces_left_out`)."""
    total = 0.0
    for t in plant.forces:
        k = t.slope(float(velocity))
        if k is not None:
            total += float(k)
    return total


def forces_left_out(plant, velocity: float) -> list[str]:
    """The force terms the linear plant leaves out: those whose ``slope`` is None."""
    from ..components import describe

    return [f"forces[{i}] {describe('force', t)}" for i, t in enumerate(plant.forces)
            if t.slope(float(velocity)) is None]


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


# ---- the controller's linear part --------------------------------------------------------

def controller_blocks(controller: Controller, Ts: float, velocity: float = DEFAULT_VELOCITY):
    """The linear part of ``controller`` (its ``linear_model(Ts, velocity)``) as python-control blocks
    (inputs y, v, r0..r2, uprev; output u) and a dict describing it. :class:`NoLinearPart` for a
    controller without one."""
    model = getattr(controller, "linear_model", None)
    if model is None:
        raise NoLinearPart(
            f"controller = {getattr(controller, 'name', controller)!r} ({type(controller).__name__}) is invalid for "
            "the loop analysis: it has no linear part this analysis models; accepted is a "
            "linmotor.control.base.Controller whose class gives linear_model(Ts, velocity)")
    part = model(Ts, velocity)
    if not isinstance(part, LinearPart):
        raise ValueError(f"{type(controller).__name__}.linear_model returned {type(part).__name__}: accepted is a "
                         "linmotor.control.linear.LinearPart(blocks, info)")
    return list(part.blocks), dict(part.info)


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
    stage.plant.check_sampling(Ts, Ts / opt.finest_substeps)
    common, info = _controller_side_blocks(stage, controller, opt, velocity)
    P = plant_discrete(stage.plant, Ts, velocity)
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


def _controller_side_blocks(stage, controller, opt, velocity):
    """The loop's blocks other than the plant (inputs x, r0..r2, n; output ua) and the controller's info."""
    Ts = opt.Ts
    cblocks, info = controller_blocks(controller, Ts, velocity)
    used = {name for b in cblocks for name in b.input_labels}
    unread = [r for r in REF if r not in used]   # the loop's inputs must exist: a law may not read them all
    if unread:
        cblocks.append(gain(unread, [0.0] * len(unread), "reference_unread", Ts))
    delay = ztf([1.0], [1.0, 0.0], "u", "ua", Ts) if opt.delay else gain(["u"], [1.0], "ua", Ts)
    uprev = ztf([1.0], [1.0, 0.0], "ua", "uprev", Ts)
    return [*cblocks, *_velocity_blocks(stage.encoder, Ts), delay, uprev,
            gain(["x", "n"], [1.0, 1.0], "y", Ts)], info


def controller_side(stage: Stage, controller: Controller, options, velocity: float = DEFAULT_VELOCITY):
    """(K, info): the discrete system from the sensed position ``x`` [m] to the applied input ``ua``
    of everything in the loop but the plant (the controller's linear part, the encoder's velocity
    filter, the computation delay, ``u_prev``), so that the loop gain is ``L = -K P``."""
    ct = _ct()
    common, info = _controller_side_blocks(stage, controller, options, velocity)
    K = ct.interconnect(common, inplist=["x", *REF, "n"], outlist=["ua"], inputs=["x", *REF, "n"],
                        outputs=["ua"], check_unused=False)
    return K[0, 0], info


def evaluate(sys, f_hz, Ts: float) -> np.ndarray:
    """Complex frequency response of a discrete SISO state-space ``sys`` at ``f_hz`` [Hz]."""
    return _ss_eval(sys, np.exp(2j * np.pi * np.asarray(f_hz, float) * Ts))


def _plant_info(plant, velocity) -> dict:
    m = plant.motor
    out = {"total_mass": m.total_mass, "kf": m.kf, "viscous": m.viscous,
           "friction_slope": friction_slope(plant, velocity)}
    left = forces_left_out(plant, velocity)
    if left:
        out["forces_left_out"] = left
    if plant.flexible is not None:
        f = plant.flexible
        out["flexible"] = {"frequency": f.frequency, "antiresonance": f.antiresonance if f.sensor == "motor" else None,
                           "damping": f.damping, "load_fraction": f.load_fraction, "sensor": f.sensor}
    if plant.amplifier is not None:
        out["amplifier_bandwidth"] = plant.amplifier.bandwidth
    return out
