"""simulate(): one closed-loop run of a controller on a stage along a reference.

Backends:

``'compiled'`` (default)
    the whole loop in numba (:func:`linmotor.sim.loop.run_loop`), plant by fixed-step RK4;
``'python'``
    the same source run by Python (``run_loop.py_func``) around the same compiled kernels
    (for controllers whose step is a plain Python function);
``'solve_ivp'``
    the same source run by Python, the plant integrated by scipy's ``solve_ivp`` restarted at
    every sample (DOP853, tight tolerances): the accuracy reference.

A run has three steps: :func:`prepare` checks it (with the checks of :mod:`linmotor.sim.checks`)
and samples its inputs, :func:`run` passes them to the loop (as the named bundles of
:func:`loop_inputs`), :func:`assemble` builds the :class:`Result` and its :class:`RunInfo` from
what the loop recorded (the failure of a diverged run told by :mod:`linmotor.sim.diagnosis`).
What the steps hand each other is in :mod:`linmotor.sim.prepared`.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from .. import jit
from ..control.base import ControlContext, Controller
from ..plant.kernel import X
from ..plant.stage import Stage
from ..reference.base import Reference
from .. import shared
from . import accuracy, run_warnings
from .checks import check_compiled, check_labels, check_parts, check_timing, check_trajectory, reference_grid
from .diagnosis import SimulationDiverged, StepFailed, diagnose, diverged, step_failed
from .options import SimOptions
from .prepared import LoopInputs, Outcome, Prepared
from .result import Result
from .run_info import RunInfo, input_unit
from .status import OK

# the exceptions run() raises (defined with the diagnosis) are part of this module's interface
__all__ = ["SimulationDiverged", "StepFailed", "assemble", "check", "loop_inputs", "prepare", "run", "simulate"]


def _ext_grid(stage: Stage, n: int, opt: SimOptions) -> np.ndarray:
    ext = stage.plant.external
    if not ext.time_varying:
        return np.array([float(ext.bias)])
    h = opt.Ts / opt.substeps
    return ext.sample(np.arange(2 * opt.substeps * n + 1) * (0.5 * h))


def prepare(stage: Stage, controller: Controller, reference: Reference, duration: float,
            options: SimOptions | None = None, *, sample: bool = True, check_grid: bool = True,
            **kw) -> Prepared:
    """Check a run and compile its parts; with ``sample=False`` only check (no numba, no big arrays).

    ``check_grid=False`` (with ``sample=False``) skips the reference check of
    :func:`linmotor.sim.checks.check_reference`, for a caller that made it once for several
    controllers.

    Every error a run can raise before its first sample is raised here, as a ValueError
    naming the parameter, the value and what is accepted.
    """
    opt = options if options is not None else SimOptions(**kw)
    if options is not None and kw:
        raise ValueError("give either options= or SimOptions keywords, not both")
    check_parts(stage, controller, reference)
    n = check_timing(stage, duration, opt)
    plant = stage.plant
    plant.check_sampling(opt.Ts, opt.Ts / opt.finest_substeps)
    choice, timing = None, {}
    if opt.auto and sample:
        t_w = accuracy.window(reference.start_from(plant.x0, plant.v0, 0.0), n * opt.Ts)
        n_w = max(1, min(n, int(round(t_w / opt.Ts))))
        t0, c0, made = time.perf_counter(), time.thread_time(), []

        def make():
            made.append(True)
            return _choose_substeps(stage, controller, reference, n_w, opt)

        choice, timing = shared.get("substeps", (stage, controller, reference, n_w, opt), make)
        timing = {**(timing if made else {"pilot_loop_s": 0.0, "pilot_loop_cpu_s": 0.0, "estimate_s": 0.0,
                                          "estimate_cpu_s": 0.0}),
                  "choose_s": time.perf_counter() - t0, "choose_cpu_s": time.thread_time() - c0, "shared": not made}
        opt = dataclasses.replace(opt, substeps=choice.substeps)
        check_timing(stage, duration, opt)
    cp = plant.compile()
    stage.encoder.check(opt.Ts)
    ref_obj = reference.start_from(plant.x0, plant.v0, 0.0)
    noise = stage.encoder.noise(n) if sample else np.zeros(1)
    y0 = stage.encoder.quantized(plant.x0 + noise[0])
    if not sample and check_grid:
        check_trajectory(ref_obj, n, opt.Ts)
    cc = controller.compile(ControlContext(Ts=opt.Ts, n_samples=n, reference=ref_obj, y0=y0))
    check_compiled(controller, cc)
    prep = Prepared(stage, controller, ref_obj, opt, float(duration), n, cc, cp, substeps_auto=choice,
                    timing=timing)
    if sample:
        prep.t = shared.times(n, opt.Ts)
        prep.ref = shared.rows(ref_obj, n, opt.Ts, lambda: reference_grid(ref_obj, prep.t))
        prep.noise = noise
        prep.vb, prep.va = stage.encoder.velocity_filter(opt.Ts)
        prep.fext = _ext_grid(stage, n, opt)
    return prep


def _choose_substeps(stage: Stage, controller: Controller, reference: Reference, n_w: int,
                     opt: SimOptions) -> tuple:
    """``substeps = 'auto'``: a pilot run over the reference's first period or segment (``n_w``
    samples), then the step-doubling estimate of :mod:`linmotor.sim.accuracy` on its recorded
    intervals. Returns the choice and the wall and CPU time [s] of the pilot's compiled loop
    (``pilot_loop_s``, ``pilot_loop_cpu_s``) and of the estimate (``estimate_s``, ``estimate_cpu_s``)."""
    plant = stage.plant
    pilot = dataclasses.replace(opt, substeps=accuracy.PILOT_SUBSTEPS, backend="compiled")
    try:
        pilot_prep = prepare(stage, controller, reference, n_w * opt.Ts, pilot)
        res = run(pilot_prep, copy_signals=False)
    except SimulationDiverged as exc:  # the intervals before the failure still tell the error
        res = exc.result
    m = int(np.sum(np.isfinite(res.u)))
    ext = {}

    def grid(nsub):
        if nsub not in ext:
            ext[nsub] = _ext_grid(stage, max(m, 1), dataclasses.replace(opt, substeps=nsub))
        return ext[nsub]

    t0, c0 = time.perf_counter(), time.thread_time()
    choice = accuracy.choose(res.state[:m], res.u[:m], plant, plant.compile(), opt, grid, n_w * opt.Ts)
    return choice, {"pilot_loop_s": float(res.info.sim_wall_s),
                    "pilot_loop_cpu_s": float(pilot_prep.timing["loop_cpu_s"]),
                    "estimate_s": time.perf_counter() - t0, "estimate_cpu_s": time.thread_time() - c0}


def check(stage: Stage, controller: Controller, reference: Reference, duration: float,
          options: SimOptions | None = None, *, check_grid: bool = True) -> None:
    """Raise the ValueError that :func:`simulate` would raise before running, without running."""
    prepare(stage, controller, reference, duration, options, sample=False, check_grid=check_grid)


def simulate(stage: Stage, controller: Controller, reference: Reference, duration: float,
             options: SimOptions | None = None, *, scenario: str = "", title: str | None = None,
             windows=(), **kw) -> Result:
    """Run ``controller`` on ``stage`` along ``reference`` for ``duration`` seconds.

    Keyword arguments are :class:`SimOptions` fields (``Ts=``, ``substeps=``, ...), and the
    labels of the result (see :func:`run`): ``scenario``, ``title`` and extra ``windows``.
    Raises :class:`SimulationDiverged` (with the partial result) if the run diverges.
    """
    return run(prepare(stage, controller, reference, duration, options, **kw),
               scenario=scenario, title=title, windows=windows)


def loop_inputs(prep: Prepared) -> LoopInputs:
    """The loop's bundles, built from a prepared run (the one place that builds them).

    Every scalar is converted to the exact type of the loop's signature, fresh output arrays
    are allocated, and the plant starts from its initial state.
    """
    jit.load()  # numba from here on (see linmotor.jit)
    from . import loop as L

    stage, opt, n, cc, cp = prep.stage, prep.options, prep.n, prep.cc, prep.cp
    plant = stage.plant
    return LoopInputs(
        step=jit.resolve(cc.step),
        control=L.Control(p=cc.params, s=cc.state, ref=prep.ref),
        plant=L.PlantState(xs=plant.initial_state(), ti=cp.ti, pf=cp.pf, fext=prep.fext, nsub=int(opt.substeps),
                           h=float(opt.Ts / opt.substeps)),
        sensor=L.Sensor(noise=prep.noise, q=float(stage.encoder.resolution), vb=prep.vb, va=prep.va),
        limits=L.Limits(u_max=float(stage.actuator.u_max), delay=int(opt.delay),
                        x_lo=float(plant.x0 - opt.travel), x_hi=float(plant.x0 + opt.travel)),
        out=L.Record(state=np.zeros((n + 1, cp.n_states)),  # one row more: the state after a failing interval
                     y=np.zeros(n), v=np.zeros(n), u=np.zeros(n), ua=np.zeros(n),
                     sig=np.zeros((n, len(cc.signal_names)))),
    )


def _solve_ivp_interval(prep: Prepared):
    """An interval integrator with ``rk4_interval``'s arguments that restarts scipy's DOP853
    over each sample interval (the ``solve_ivp`` backend)."""
    from scipy.integrate import solve_ivp

    from ..plant.kernel import rhs_py

    opt, ext = prep.options, prep.stage.plant.external
    rhs = rhs_py(prep.cp.ti, prep.cp.pf)

    def interval(s, u, fext, f0, nsub, h, ti, pf, work, anc):
        k = f0 // (2 * nsub)
        Ts = h * nsub  # as the loop computes it
        if not ext.time_varying:
            f = lambda tt, ss: rhs(tt, ss, u, fext[0])  # noqa: E731
        else:  # the external force evaluated where the integrator asks for it
            f = lambda tt, ss: rhs(tt, ss, u, float(ext.sample(np.array([tt]))[0]))  # noqa: E731
        sol = solve_ivp(f, (k * Ts, (k + 1) * Ts), s, method="DOP853", rtol=opt.rtol, atol=opt.atol)
        s[:] = sol.y[:, -1]

    return interval


def _python_step(step, prep: Prepared):
    """A step called by Python returns what the compiled signature would: a float (an exception it
    raises is a :class:`StepFailed` naming the controller)."""

    def call(k, t, y, v, ref, u_prev, p, s, sig):
        try:
            return float(step(k, t, y, v, ref, u_prev, p, s, sig))
        except MemoryError:
            raise
        except Exception as exc:  # noqa: BLE001 - one line naming the controller
            raise step_failed(prep.controller.name, exc) from None

    return call


def run(prep: Prepared, *, scenario: str = "", title: str | None = None, windows=(),
        copy_signals: bool = True) -> Result:
    """Run a prepared simulation (see :func:`prepare`) and assemble its :class:`Result`.

    ``scenario`` and ``title`` label the result (``info.scenario``, ``info.title``: by default
    the controller's name); ``windows``, a sequence of ``(name, t0, t1)`` (or
    :class:`linmotor.reference.Window`), are added to the reference's windows for windowed
    metrics. ``copy_signals=False`` leaves the controller's signals as columns of the array the loop
    wrote (views, not contiguous copies: for a caller that only reads the metrics).
    Raises :class:`SimulationDiverged` (with the partial result) if the run diverges.
    """
    if prep.t is None:
        raise ValueError("prepared = a check-only preparation is invalid: accepted is prepare(..., sample=True)")
    extra = check_labels(scenario, title, windows)
    li = loop_inputs(prep)
    from numba.core.registry import CPUDispatcher

    from .loop import python_loop, run_loop

    backend = prep.options.backend
    if backend == "compiled" and not isinstance(li.step, CPUDispatcher):
        backend = "python"  # a plain Python step function cannot be called from compiled code
    wall, cpu = time.perf_counter(), time.thread_time()
    if backend == "compiled":
        try:
            status, k = run_loop(li.step, li.control, li.plant, li.sensor, li.limits, li.out)
        except MemoryError:
            raise
        except Exception as exc:  # noqa: BLE001 - the compiled kernels do not raise: the step did
            raise step_failed(prep.controller.name, exc) from None
    else:
        loop = python_loop(_solve_ivp_interval(prep) if backend == "solve_ivp" else None)
        status, k = loop(_python_step(li.step, prep), li.control, li.plant, li.sensor, li.limits, li.out)
    wall = time.perf_counter() - wall
    prep.timing["loop_cpu_s"] = time.thread_time() - cpu
    res = assemble(prep, li, Outcome(int(status), int(k), backend, wall), scenario=scenario, title=title,
                   windows=extra, copy_signals=copy_signals)
    if res.info.failure is not None:
        raise diverged(res)
    return res


def _state_names(prep: Prepared) -> tuple | None:
    """Names of the state columns with a flexible mode or a current loop (else None)."""
    plant, ns = prep.stage.plant, prep.cp.n_states
    if plant.flexible is None and plant.amplifier is None:
        return None
    nb = ns - 2 - (2 if plant.flexible is not None else 0) - (1 if plant.amplifier is not None else 0)
    return tuple(["x_motor", "v_motor"] + [f"z{j + 1}" for j in range(nb)]
                 + (["x_load", "v_load"] if plant.flexible is not None else [])
                 + (["F_applied"] if plant.amplifier is not None else []))


def _signal_units(cc, kf: float) -> dict:
    """The unit of each recorded signal, ``{u}`` made the run's input unit (None: not declared)."""
    u = input_unit(kf)
    return {n: (cc.signal_units[n].replace("{u}", u) if n in cc.signal_units else None) for n in cc.signal_names}


def _warnings(cc, u_cmd, u_max: float, unit: str) -> tuple:
    """The controller's warnings for this run, then the run's own (:mod:`.run_warnings`)."""
    sat = run_warnings.saturation(u_cmd, u_max, unit)
    return tuple(cc.warnings) + ((sat,) if sat else ())


def assemble(prep: Prepared, li: LoopInputs, outcome: Outcome, *, scenario: str = "", title: str | None = None,
             windows=(), copy_signals: bool = True) -> Result:
    """The :class:`Result` of a run from what the loop recorded (a diverged run's too).

    ``windows``: extra ``(name, t0, t1)`` windows after the reference's own. A diverged run
    keeps its samples up to the failing one, plus a last row at t_{k+1} with the state the
    failing interval reached (the blow-up), so that its metrics show it; its ``info.status``
    and ``info.failure`` say why.
    """
    stage, controller, opt, n, cp = prep.stage, prep.controller, prep.options, prep.n, prep.cp
    ref_obj, t, ref, out = prep.reference, prep.t, prep.ref, li.out
    status, k = outcome.status, outcome.k
    wins: dict = {}
    for w in ref_obj.windows(prep.duration):
        wins.setdefault(w.name, []).append((w.t0, w.t1))
    for name, t0, t1 in windows:
        wins.setdefault(name, []).append((t0, t1))
    failure = None if status == OK else diagnose(prep, li, status, k)
    auto = prep.substeps_auto
    info = RunInfo(
        controller=controller.name, Ts=opt.Ts, substeps=opt.substeps, delay=opt.delay, u_max=li.limits.u_max,
        substeps_auto=None if auto is None else auto.to_dict(),
        resolution=li.sensor.q, kf=float(stage.plant.motor.kf),
        duration=n * opt.Ts if failure is None else (k + 2) * opt.Ts - opt.Ts,
        backend=outcome.backend, sim_wall_s=outcome.wall_s, scenario=scenario,
        title=controller.name if title is None else title, position_state=cp.position_state,
        state_names=_state_names(prep),
        status="ok" if failure is None else f"diverged at t = {failure.time:.6g} s (sample {k}): {failure.reason}",
        failure=failure, signal_units=_signal_units(prep.cc, float(stage.plant.motor.kf)),
        warnings=_warnings(prep.cc, out.u[:n if failure is None else k + 1], li.limits.u_max,
                           input_unit(float(stage.plant.motor.kf))) + run_warnings.accuracy(auto),
    )
    names = prep.cc.signal_names
    if failure is None:
        return Result(
            t=t, ref=ref, state=out.state[:n], y=out.y, v_meas=out.v, u_cmd=out.u, u=out.ua,
            signals={name: out.sig[:, j].copy() if copy_signals else out.sig[:, j] for j, name in enumerate(names)},
            info=info, windows=wins, final_window=ref_obj.final_window(n * opt.Ts), period=ref_obj.period,
        )
    m = k + 2
    xs = li.plant.xs
    out.state[k + 1] = xs
    tl = np.append(t[:k + 1], (k + 1) * opt.Ts)
    refl = np.vstack((ref[:k + 1], ref_obj.evaluate(tl[-1:])))
    nan = np.array([np.nan])
    xm = xs[cp.position_state or X.x]
    yl = float(stage.encoder.quantized(xm)) if np.isfinite(xm) else np.nan
    return Result(
        t=tl, ref=refl, state=out.state[:m].copy(), y=np.append(out.y[:k + 1], yl),
        v_meas=np.append(out.v[:k + 1], nan), u_cmd=np.append(out.u[:k + 1], nan),
        u=np.append(out.ua[:k + 1], nan),
        signals={name: np.append(out.sig[:k + 1, j], nan) for j, name in enumerate(names)},
        info=info, windows=wins, final_window=ref_obj.final_window(info.duration), period=ref_obj.period,
    )
