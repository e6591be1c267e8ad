"""simulate(): one closed-loop run of a controller on a stage along a reference.

Backends:

``'compiled'`` (default)
    the whole loop in numba (:func:`linmotor.sim.loop.run_loop`), plant by fixed-step RK4;
``'python'``
    the same loop in Python around the same compiled RK4 interval (for controllers whose
    step is a plain Python function);
``'solve_ivp'``
    the same loop in Python, the plant integrated by scipy's ``solve_ivp`` restarted at
    every sample (DOP853, tight tolerances): the accuracy reference.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba.core.registry import CPUDispatcher
from scipy.integrate import solve_ivp

from .. import validate as V
from ..control.base import ControlContext, Controller
from ..plant.kernel import rhs_py, rk4_interval, sensed_index
from ..reference.base import Reference
from ..sensors import iir_step, quantize
from ..stage import Stage
from .loop import NONFINITE_INPUT, NONFINITE_STATE, OK, TRAVEL, run_loop
from .result import Result


@dataclass(frozen=True)
class SimOptions:
    """How the digital loop is simulated.

    Parameters
    ----------
    Ts : float
        Sample period of the controller [s], > 0 (default 0.2 ms, 5 kHz).
    substeps : int
        RK4 steps per sample interval, >= 1 (default 10).
    delay : int
        0: u_k acts over [t_k, t_{k+1}); 1: one-sample computation delay, u_k acts over
        [t_{k+1}, t_{k+2}).
    travel : float
        The run stops (diverged) when |x - x0| exceeds this distance [m], > 0.
    backend : {'compiled', 'python', 'solve_ivp'}
    rtol, atol : float
        Tolerances of the solve_ivp backend.
    """

    Ts: float = 2e-4
    substeps: int = 10
    delay: int = 0
    travel: float = 10.0
    backend: str = "compiled"
    rtol: float = 1e-11
    atol: float = 1e-14

    def __post_init__(self):
        V.positive("Ts", self.Ts)
        # store the checked int: a float such as 2.0 passes the check but cannot index the loop
        object.__setattr__(self, "substeps", V.integer("substeps", self.substeps, minimum=1))
        if self.delay not in (0, 1):
            raise ValueError(f"delay = {self.delay!r} is invalid: accepted is 0 or 1 (samples)")
        object.__setattr__(self, "delay", int(self.delay))
        V.positive("travel", self.travel)
        V.choice("backend", self.backend, ("compiled", "python", "solve_ivp"))
        V.positive("rtol", self.rtol)
        V.positive("atol", self.atol)


class SimulationDiverged(RuntimeError):
    """A run stopped because a signal became non-finite or left the travel range.

    ``result`` holds the run up to and including the failing sample; ``time`` [s] and
    ``signal`` say when and where.
    """

    def __init__(self, message: str, result: Result, time: float, signal: str):
        super().__init__(message)
        self.result = result
        self.time = time
        self.signal = signal


def _ext_grid(stage: Stage, n: int, opt: SimOptions) -> np.ndarray:
    ext = stage.plant.external
    if not ext.time_varying:
        return np.array([float(ext.bias)])
    h = opt.Ts / opt.substeps
    return ext.sample(np.arange(2 * opt.substeps * n + 1) * (0.5 * h))


def simulate(stage: Stage, controller: Controller, reference: Reference, duration: float,
             options: SimOptions | None = None, **kw) -> Result:
    """Run ``controller`` on ``stage`` along ``reference`` for ``duration`` seconds.

    Keyword arguments are :class:`SimOptions` fields (``Ts=``, ``substeps=``, ...).
    Raises :class:`SimulationDiverged` (with the partial result) if the run diverges.
    """
    opt = options if options is not None else SimOptions(**kw)
    if options is not None and kw:
        raise ValueError("give either options= or SimOptions keywords, not both")
    if not isinstance(stage, Stage):
        raise ValueError(f"stage = {stage!r} is invalid: accepted is a linmotor.Stage")
    if not isinstance(controller, Controller):
        raise ValueError(f"controller = {controller!r} is invalid: accepted is a linmotor Controller")
    if not isinstance(reference, Reference):
        raise ValueError(f"reference = {reference!r} is invalid: accepted is a linmotor Reference")
    V.positive("duration", duration)
    n = int(round(duration / opt.Ts))
    if n < 1:
        raise ValueError(f"duration = {duration!r} is invalid: accepted is at least one sample period ({opt.Ts} s)")

    plant = stage.plant
    plant.check_sampling(opt.Ts, opt.Ts / opt.substeps)
    cp = plant.compile()
    xs = plant.initial_state()
    ref_obj = reference.start_from(plant.x0, plant.v0, 0.0)
    t = np.arange(n) * opt.Ts
    ref = np.ascontiguousarray(ref_obj.evaluate(t), dtype=np.float64)
    noise = stage.encoder.noise(n)
    q = float(stage.encoder.resolution)
    vb, va = stage.encoder.velocity_filter(opt.Ts)
    fext = _ext_grid(stage, n, opt)
    y0 = quantize(plant.x0 + noise[0], q)
    cc = controller.compile(ControlContext(Ts=opt.Ts, n_samples=n, reference=ref_obj, y0=y0))
    nsig = len(cc.signal_names)

    out_state = np.zeros((n, cp.n_states))
    out_y, out_v, out_u, out_ua = (np.zeros(n) for _ in range(4))
    out_sig = np.zeros((n, nsig))
    u_max = float(stage.actuator.u_max)
    h = opt.Ts / opt.substeps
    lo, hi = plant.x0 - opt.travel, plant.x0 + opt.travel

    args = (cc.step, cc.params, cc.state, xs, cp.ti, cp.pf, opt.substeps, h, fext, noise, q, vb, va, ref,
            u_max, opt.delay, lo, hi, out_state, out_y, out_v, out_u, out_ua, out_sig)
    backend = opt.backend
    if backend == "compiled" and not isinstance(cc.step, CPUDispatcher):
        backend = "python"  # a plain Python step function cannot be called from compiled code
    wall = time.perf_counter()
    if backend == "compiled":
        status, kend = run_loop(*args)
    else:
        status, kend = _python_loop(*args, backend=backend, opt=opt, rhs=rhs_py(cp.ti, cp.pf))
    wall = time.perf_counter() - wall

    m = n if status == OK else kend + 1
    meta = {
        "controller": controller.name, "Ts": opt.Ts, "substeps": opt.substeps, "delay": opt.delay,
        "u_max": u_max, "resolution": q, "duration": m * opt.Ts, "backend": backend, "sim_wall_s": wall,
    }
    if cp.position_state:
        meta["position_state"] = cp.position_state  # the encoder reads the load side
    if plant.flexible is not None or plant.amplifier is not None:
        nb = cp.n_states - 2 - (2 if plant.flexible is not None else 0) - (1 if plant.amplifier is not None else 0)
        meta["state_names"] = (["x_motor", "v_motor"] + [f"z{j + 1}" for j in range(nb)]
                               + (["x_load", "v_load"] if plant.flexible is not None else [])
                               + (["F_applied"] if plant.amplifier is not None else []))
    wins: dict = {}
    for w in ref_obj.windows(duration):
        wins.setdefault(w.name, []).append((w.t0, w.t1))
    res = Result(
        t=t[:m], ref=ref[:m], state=out_state[:m], y=out_y[:m], v_meas=out_v[:m], u_cmd=out_u[:m],
        u=out_ua[:m], signals={name: out_sig[:m, j].copy() for j, name in enumerate(cc.signal_names)},
        meta=meta, windows=wins, final_window=ref_obj.final_window(m * opt.Ts), period=ref_obj.period,
    )
    if status != OK:
        tk = float(t[kend])
        if status == NONFINITE_INPUT:
            sig, what = "u", f"controller {controller.name!r} returned u = {out_u[kend]!r}"
        elif status == NONFINITE_STATE:
            sig, what = "state", f"the plant state became non-finite over [{tk:.6g}, {tk + opt.Ts:.6g}] s"
        else:
            sig, what = "x", f"position x left the travel range [{lo:g}, {hi:g}] m over [{tk:.6g}, {tk + opt.Ts:.6g}] s"
        res.status = f"diverged at t = {tk:.6g} s (sample {kend}): {what}"
        raise SimulationDiverged(
            f"simulation of {controller.name!r} diverged at t = {tk:.6g} s (sample {kend}, signal {sig}): {what}",
            res, tk, sig,
        )
    return res


def _python_loop(step, p, s, xs, ti, pf, nsub, h, fext, noise, q, vb, va, ref, u_max, delay, lo, hi,
                 out_state, out_y, out_v, out_u, out_ua, out_sig, *, backend, opt, rhs):
    """The loop of :func:`linmotor.sim.loop.run_loop` in Python (same order of operations)."""
    n = ref.shape[0]
    work = np.zeros((5, xs.shape[0]))
    anc = np.zeros((max(ti.shape[0], 1), 3))
    zi = np.zeros(max(len(vb), len(va)) - 1)
    sig = np.zeros(out_sig.shape[1])
    Ts = h * nsub
    isens = sensed_index(ti, pf)
    y_prev = u_applied = u_pending = 0.0
    for k in range(n):
        out_state[k] = xs
        y = quantize(xs[isens] + (noise[k] if noise.shape[0] > 1 else 0.0), q)
        vd = 0.0 if k == 0 else (y - y_prev) / Ts
        if zi.shape[0]:
            vd = iir_step(vd, vb, va, zi)
        y_prev = y
        u = float(step(k, k * Ts, y, vd, ref[k], u_applied, p, s, sig))
        out_y[k], out_v[k], out_u[k] = y, vd, u
        out_sig[k] = sig
        if not math.isfinite(u):
            return NONFINITE_INPUT, k
        us = min(max(u, -u_max), u_max)
        if delay == 0:
            u_applied = us
        else:
            u_applied, u_pending = u_pending, us
        out_ua[k] = u_applied
        if backend == "solve_ivp":
            if fext.shape[0] == 1:
                f = lambda tt, ss, _u=u_applied, _f=fext[0]: rhs(tt, ss, _u, _f)  # noqa: E731
            else:
                raise ValueError("backend = 'solve_ivp' is invalid for a time-varying external force: "
                                 "accepted is a plant with a constant external force")
            sol = solve_ivp(f, (k * Ts, (k + 1) * Ts), xs, method="DOP853", rtol=opt.rtol, atol=opt.atol)
            xs[:] = sol.y[:, -1]
        else:
            rk4_interval(xs, u_applied, fext, 2 * nsub * k, nsub, h, ti, pf, work, anc)
        if not np.all(np.isfinite(xs)):
            return NONFINITE_STATE, k
        if xs[0] < lo or xs[0] > hi:
            return TRAVEL, k
    return OK, n
