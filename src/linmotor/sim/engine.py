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
import os
import time
from dataclasses import dataclass

import numpy as np

from .. import jit
from .. import validate as V
from ..control.base import ControlContext, Controller
from ..reference.base import Reference
from ..plant.stage import Stage
from .options import SimOptions
from .status import NONFINITE_INPUT, NONFINITE_STATE, OK, TRAVEL
from .result import Result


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


@dataclass
class Prepared:
    """A run checked and ready: the compiled controller and plant, the sampled inputs."""

    stage: Stage
    controller: Controller
    reference: Reference          # started from the plant's initial state
    options: SimOptions
    duration: float
    n: int
    cc: object                    # CompiledController
    cp: object                    # CompiledPlant
    t: np.ndarray | None = None
    ref: np.ndarray | None = None
    noise: np.ndarray | None = None
    fext: np.ndarray | None = None
    vb: np.ndarray | None = None
    va: np.ndarray | None = None


#: memory a run may take, as a fraction of this machine's physical memory
MEMORY_FRACTION = 0.5
#: longest run accepted: estimated wall time [s] (at ``STEP_COST`` per RK4 substep)
MAX_WALL_S = 24 * 3600.0
#: a generous upper bound of the cost of one RK4 substep with the controller [s]
STEP_COST = 2e-7


def _physical_memory() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8e9


def estimate(stage: Stage, n: int, opt: SimOptions, n_signals: int = 8) -> tuple[float, float]:
    """(bytes, seconds) a run of ``n`` samples needs: recorded arrays, external-force grid, RK4 work."""
    ns = stage.plant.n_states
    per_sample = 8.0 * (ns + 4 + 5 + n_signals + 2)
    ext = 8.0 * 2 * opt.substeps if stage.plant.external.time_varying else 0.0
    return n * (per_sample + ext), n * opt.substeps * STEP_COST


def _check_size(stage: Stage, n: int, opt: SimOptions, duration: float) -> None:
    mem, wall = estimate(stage, n, opt)
    limit = MEMORY_FRACTION * _physical_memory()
    if mem > limit:
        raise ValueError(
            f"duration = {duration!r} s is invalid at Ts = {opt.Ts!r} s and {opt.substeps} substeps: the run "
            f"needs about {mem / 1e9:.3g} GB of memory, accepted is at most {limit / 1e9:.3g} GB on this machine "
            "(shorten the run, or raise Ts)")
    if wall > MAX_WALL_S:
        raise ValueError(
            f"substeps = {opt.substeps!r} is invalid with duration = {duration!r} s at Ts = {opt.Ts!r} s: "
            f"{n * opt.substeps:.3g} RK4 steps would take about {wall / 3600:.3g} h, accepted is at most "
            f"{MAX_WALL_S / 3600:g} h (fewer substeps or a shorter run)")


def check_timing(stage: Stage, duration: float, opt: SimOptions) -> int:
    """The number of samples of a run, after checking that this machine can hold and run it."""
    V.positive("duration", duration)
    n = int(round(duration / opt.Ts))
    if n < 1:
        raise ValueError(f"Ts = {opt.Ts!r} s is invalid for duration = {duration!r} s: accepted is a sample "
                         "period no longer than the run")
    _check_size(stage, n, opt, duration)
    return n


def prepare(stage: Stage, controller: Controller, reference: Reference, duration: float,
            options: SimOptions | None = None, *, sample: bool = True, **kw) -> Prepared:
    """Check a run and compile its parts; with ``sample=False`` only check (no numba, no big arrays).

    Every error a run can raise before its first sample is raised here, as a ValueError
    naming the parameter, the value and what is accepted.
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
    n = check_timing(stage, duration, opt)
    plant = stage.plant
    plant.check_sampling(opt.Ts, opt.Ts / opt.substeps)
    cp = plant.compile()
    stage.encoder.check(opt.Ts)
    ref_obj = reference.start_from(plant.x0, plant.v0, 0.0)
    noise = stage.encoder.noise(n) if sample else np.zeros(1)
    y0 = stage.encoder.quantized(plant.x0 + noise[0])
    cc = controller.compile(ControlContext(Ts=opt.Ts, n_samples=n, reference=ref_obj, y0=y0))
    prep = Prepared(stage, controller, ref_obj, opt, float(duration), n, cc, cp)
    if sample:
        prep.t = np.arange(n) * opt.Ts
        prep.ref = np.ascontiguousarray(ref_obj.evaluate(prep.t), dtype=np.float64)
        prep.noise = noise
        prep.vb, prep.va = stage.encoder.velocity_filter(opt.Ts)
        prep.fext = _ext_grid(stage, n, opt)
    return prep


def check(stage: Stage, controller: Controller, reference: Reference, duration: float,
          options: SimOptions | None = None) -> None:
    """Raise the ValueError that :func:`simulate` would raise before running, without running."""
    prepare(stage, controller, reference, duration, options, sample=False)


def simulate(stage: Stage, controller: Controller, reference: Reference, duration: float,
             options: SimOptions | None = None, **kw) -> Result:
    """Run ``controller`` on ``stage`` along ``reference`` for ``duration`` seconds.

    Keyword arguments are :class:`SimOptions` fields (``Ts=``, ``substeps=``, ...).
    Raises :class:`SimulationDiverged` (with the partial result) if the run diverges.
    """
    return run(prepare(stage, controller, reference, duration, options, **kw))


def run(prep: Prepared) -> Result:
    """Run a prepared simulation (see :func:`prepare`)."""
    if prep.t is None:
        raise ValueError("prepared = a check-only preparation is invalid: accepted is prepare(..., sample=True)")
    stage, controller, opt, n, cc, cp = prep.stage, prep.controller, prep.options, prep.n, prep.cc, prep.cp
    plant, ref_obj, t, ref = stage.plant, prep.reference, prep.t, prep.ref
    xs = plant.initial_state()
    q = float(stage.encoder.resolution)
    nsig = len(cc.signal_names)
    out_state = np.zeros((n + 1, cp.n_states))  # one row more: the state after a failing interval
    out_y, out_v, out_u, out_ua = (np.zeros(n) for _ in range(4))
    out_sig = np.zeros((n, nsig))
    u_max = float(stage.actuator.u_max)
    h = opt.Ts / opt.substeps
    lo, hi = plant.x0 - opt.travel, plant.x0 + opt.travel

    jit.load()  # numba from here on (see linmotor.jit)
    from numba.core.registry import CPUDispatcher

    from ..plant.kernel import rhs_py
    from .loop import run_loop

    step = jit.resolve(cc.step)
    args = (step, cc.params, cc.state, xs, cp.ti, cp.pf, opt.substeps, h, prep.fext, prep.noise, q, prep.vb,
            prep.va, ref, u_max, opt.delay, lo, hi, out_state, out_y, out_v, out_u, out_ua, out_sig)
    backend = opt.backend
    if backend == "compiled" and not isinstance(step, CPUDispatcher):
        backend = "python"  # a plain Python step function cannot be called from compiled code
    wall = time.perf_counter()
    if backend == "compiled":
        status, kend = run_loop(*args)
    else:
        status, kend = _python_loop(*args, backend=backend, opt=opt, rhs=rhs_py(cp.ti, cp.pf),
                                    ext=plant.external)
    wall = time.perf_counter() - wall

    duration = prep.duration
    meta = {
        "controller": controller.name, "Ts": opt.Ts, "substeps": opt.substeps, "delay": opt.delay,
        "u_max": u_max, "resolution": q, "kf": float(plant.motor.kf), "duration": n * opt.Ts, "backend": backend,
        "sim_wall_s": wall,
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
    if status == OK:
        return Result(
            t=t, ref=ref, state=out_state[:n], y=out_y, v_meas=out_v, u_cmd=out_u, u=out_ua,
            signals={name: out_sig[:, j].copy() for j, name in enumerate(cc.signal_names)},
            meta=meta, windows=wins, final_window=ref_obj.final_window(n * opt.Ts), period=ref_obj.period,
        )
    # a diverged run keeps its samples up to the failing one, plus a last row at t_{k+1} with the
    # state the failing interval reached (the blow-up), so that its metrics show it
    m = kend + 2
    out_state[kend + 1] = xs
    tl = np.append(t[:kend + 1], (kend + 1) * opt.Ts)
    refl = np.vstack((ref[:kend + 1], ref_obj.evaluate(tl[-1:])))
    nan = np.array([np.nan])
    xm = xs[cp.position_state or 0]
    yl = float(stage.encoder.quantized(xm)) if np.isfinite(xm) else np.nan
    meta["duration"] = m * opt.Ts - opt.Ts
    res = Result(
        t=tl, ref=refl, state=out_state[:m].copy(), y=np.append(out_y[:kend + 1], yl),
        v_meas=np.append(out_v[:kend + 1], nan), u_cmd=np.append(out_u[:kend + 1], nan),
        u=np.append(out_ua[:kend + 1], nan),
        signals={name: np.append(out_sig[:kend + 1, j], nan) for j, name in enumerate(cc.signal_names)},
        meta=meta, windows=wins, final_window=ref_obj.final_window(meta["duration"]), period=ref_obj.period,
    )
    tk = float(t[kend])
    if status == NONFINITE_INPUT:
        sig, what = "u", f"controller {controller.name!r} returned u = {out_u[kend]!r}"
    elif status == NONFINITE_STATE:
        sig, what = "state", f"the plant state became non-finite over [{tk:.6g}, {tk + opt.Ts:.6g}] s"
    else:
        sig, what = "x", (f"position x = {xs[0]:.6g} m left the travel range [{lo:g}, {hi:g}] m over "
                          f"[{tk:.6g}, {tk + opt.Ts:.6g}] s")
    res.status = f"diverged at t = {tk:.6g} s (sample {kend}): {what}"
    raise SimulationDiverged(
        f"simulation of {controller.name!r} diverged at t = {tk:.6g} s (sample {kend}, signal {sig}): {what}",
        res, tk, sig,
    )


def _python_loop(step, p, s, xs, ti, pf, nsub, h, fext, noise, q, vb, va, ref, u_max, delay, lo, hi,
                 out_state, out_y, out_v, out_u, out_ua, out_sig, *, backend, opt, rhs, ext=None):
    """The loop of :func:`linmotor.sim.loop.run_loop` in Python (same order of operations)."""
    from ..plant.kernel import rk4_interval, sensed_index
    from ..kernels import iir_step, quantize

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
            if ext is None or not ext.time_varying:
                f = lambda tt, ss, _u=u_applied, _f=fext[0]: rhs(tt, ss, _u, _f)  # noqa: E731
            else:  # the external force evaluated where the integrator asks for it
                f = lambda tt, ss, _u=u_applied: rhs(tt, ss, _u, float(ext.sample(np.array([tt]))[0]))  # noqa: E731
            from scipy.integrate import solve_ivp

            sol = solve_ivp(f, (k * Ts, (k + 1) * Ts), xs, method="DOP853", rtol=opt.rtol, atol=opt.atol)
            xs[:] = sol.y[:, -1]
        else:
            rk4_interval(xs, u_applied, fext, 2 * nsub * k, nsub, h, ti, pf, work, anc)
        if not np.all(np.isfinite(xs)):
            return NONFINITE_STATE, k
        if xs[0] < lo or xs[0] > hi:
            return TRAVEL, k
    return OK, n
