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

A run has three steps: :func:`prepare` checks it and samples its inputs, :func:`run` passes
them to the loop (as the named bundles of :func:`loop_inputs`), :func:`assemble` builds the
:class:`Result` and its :class:`RunInfo` from what the loop recorded.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

from .. import jit
from .. import validate as V
from ..control.base import CompiledController, ControlContext, Controller
from ..reference.base import COLUMNS as REFERENCE_COLUMNS
from ..reference.base import Reference, rows
from ..plant.kernel import X
from ..plant.stage import Stage
from .options import SimOptions
from .status import NONFINITE_INPUT, NONFINITE_STATE, OK, TRAVEL
from .result import Result
from .run_info import Failure, RunInfo
from ..errors import RunFailed


class StepFailed(RunFailed):
    """A controller's step raised during a run (e.g. a ZeroDivisionError in compiled code); the
    message names the controller and the exception."""


class SimulationDiverged(RuntimeError):
    """A run stopped because a signal became non-finite or left the travel range.

    ``result`` holds the run up to and including the failing sample; ``time`` [s],
    ``sample`` and ``signal`` say when and where (as ``result.info.failure``).
    """

    def __init__(self, message: str, result: Result, time: float, signal: str, sample: int | None = None):
        super().__init__(message)
        self.result = result
        self.time = time
        self.signal = signal
        self.sample = sample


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
            options: SimOptions | None = None, *, sample: bool = True, check_grid: bool = True,
            **kw) -> Prepared:
    """Check a run and compile its parts; with ``sample=False`` only check (no numba, no big arrays).

    ``check_grid=False`` (with ``sample=False``) skips the reference check of :func:`check_reference`,
    for a caller that made it once for several controllers.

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
    if not sample and check_grid:
        _check_grid(ref_obj, n, opt.Ts)
    cc = controller.compile(ControlContext(Ts=opt.Ts, n_samples=n, reference=ref_obj, y0=y0))
    if not isinstance(cc, CompiledController):
        raise ValueError(f"controller {controller.name!r}: compile() returned {type(cc).__name__} "
                         f"{_short(cc)}: accepted is a linmotor.control.base.CompiledController")
    check_step(controller, cc)
    prep = Prepared(stage, controller, ref_obj, opt, float(duration), n, cc, cp)
    if sample:
        prep.t = np.arange(n) * opt.Ts
        prep.ref = _reference_grid(ref_obj, prep.t)
        prep.noise = noise
        prep.vb, prep.va = stage.encoder.velocity_filter(opt.Ts)
        prep.fext = _ext_grid(stage, n, opt)
    return prep


def _short(obj, width: int = 60) -> str:
    r = repr(obj)
    return r if len(r) <= width else r[:width - 3] + "..."


#: the arguments of a controller's step, as a message writes them
STEP_ARGS = "step(k, t, y, v, ref, u_prev, p, s, sig) -> float"


def check_step(controller: Controller, cc: CompiledController) -> None:
    """ValueError naming the controller and numba's reason when a plugin's step does not compile for
    the loop's step signature (:data:`linmotor.sim.loop.STEP_SIGNATURE`), or a plain Python step
    does not take its nine arguments. linmotor's own steps are left to the run: checking them would
    import numba."""
    import inspect

    step = cc.step
    py = getattr(step, "py_func", step)
    module = getattr(py, "__module__", None) or ""
    if module == "linmotor" or module.startswith("linmotor."):
        return
    what = f"controller {controller.name!r}: its step {module}.{getattr(py, '__qualname__', _short(step))}"
    if not callable(step):
        raise ValueError(f"{what} is invalid: accepted is a function {STEP_ARGS}")
    if isinstance(py, type(check_step)):  # a Python function (or a numba dispatcher's)
        try:
            inspect.signature(py).bind(*range(9))
        except TypeError as exc:
            raise ValueError(f"{what} does not take the step's arguments, {STEP_ARGS}: {exc}") from None
    if py is step:
        return  # a plain Python function: the run uses the Python loop
    jit.load()
    from numba.core.registry import CPUDispatcher

    from ..plant.law_call import reason
    from .loop import STEP_SIGNATURE

    disp = jit.resolve(step)
    if not isinstance(disp, CPUDispatcher):
        return
    try:
        disp.compile(STEP_SIGNATURE)
    except Exception as exc:  # noqa: BLE001 - a user's function that does not compile is bad input
        raise ValueError(f"{what} does not compile as {STEP_ARGS}: {reason(exc)}") from None


#: at most this many sample times are evaluated when a run is only checked (a run checks every one)
CHECK_TIMES = 1 << 16


def _reference_name(reference: Reference) -> str:
    """``'ramp' (Ramp)``: the reference's type tag and class (the inner one of an init filter)."""
    from ..components import describe

    inner, via = reference, ""
    while isinstance(getattr(inner, "inner", None), Reference):
        inner, via = inner.inner, " through its init filter"
    return f"{describe('reference', inner)}{via}"


def _reference_grid(reference: Reference, t: np.ndarray) -> np.ndarray:
    """``reference.evaluate(t)`` as a contiguous (n, 4) float array of finite values, else a
    ValueError naming the reference and the first bad time."""
    r = rows(reference, t, _reference_name(reference))
    bad = ~np.isfinite(r)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(f"the trajectory of {_reference_name(reference)} has {REFERENCE_COLUMNS[j]} = "
                         f"{float(r[i, j])!r} at t = {t[i]:.6g} s: accepted is a finite trajectory")
    return np.ascontiguousarray(r)


def check_reference(stage: Stage, reference: Reference, n: int, options: SimOptions) -> None:
    """The ValueError a run of ``n`` samples would raise for ``reference`` (started from the plant's
    initial state): its evaluate must give finite (n, 4) rows at the sample times (see :func:`_check_grid`)."""
    _check_grid(reference.start_from(stage.plant.x0, stage.plant.v0, 0.0), n, options.Ts)


def _check_grid(reference: Reference, n: int, Ts: float) -> None:
    """ValueError naming the reference unless it gives finite (n, 4) rows at the sample times
    ``k Ts``: at most :data:`CHECK_TIMES` of them, evenly spread (then every time up to the first
    bad one found, to name the first bad time). An init filter's inner reference is checked in its
    place: the filter adds a finite free response (and its matrix exponentials need scipy.linalg,
    which a check does not import)."""
    from ..reference.init_filter import InitializationFilter

    while isinstance(reference, InitializationFilter):
        reference = reference.inner
    stride = max(1, -(-n // CHECK_TIMES))
    idx = np.arange(0, n, stride)
    try:
        _reference_grid(reference, idx * Ts)
        if idx[-1] != n - 1:
            _reference_grid(reference, np.array([(n - 1) * Ts]))
    except ValueError:
        if stride == 1:
            raise
        for a in idx:
            _reference_grid(reference, np.arange(a, min(a + stride, n)) * Ts)
        raise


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


@dataclass(frozen=True)
class LoopInputs:
    """Everything the loop reads and writes, in the named bundles of :mod:`linmotor.sim.loop`."""

    step: object        # the controller's step: a compiled dispatcher or a Python function
    control: tuple      # loop.Control
    plant: tuple        # loop.PlantState (its state array is advanced in place)
    sensor: tuple       # loop.Sensor
    limits: tuple       # loop.Limits
    out: tuple          # loop.Record (filled in place)


@dataclass(frozen=True)
class Outcome:
    """How the loop ended: a status code of :mod:`linmotor.sim.status`, the sample it stopped
    at (``n`` when it ran through), the backend that ran and the loop's wall time [s]."""

    status: int
    k: int
    backend: str
    wall_s: float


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


def _step_failed(prep: Prepared, exc: BaseException) -> StepFailed:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return StepFailed(f"controller {prep.controller.name!r}: its step raised {type(exc).__name__}"
                      + (f": {text}" if text else ""))


def _python_step(step, prep: Prepared):
    """A step called by Python returns what the compiled signature would: a float (an exception it
    raises is a :class:`StepFailed` naming the controller)."""

    def call(k, t, y, v, ref, u_prev, p, s, sig):
        try:
            return float(step(k, t, y, v, ref, u_prev, p, s, sig))
        except MemoryError:
            raise
        except Exception as exc:  # noqa: BLE001 - one line naming the controller
            raise _step_failed(prep, exc) from None

    return call


def _labels(scenario, title, windows) -> list:
    """Check the labels given to a run; its extra windows as (name, t0, t1) tuples."""
    if not isinstance(scenario, str):
        raise ValueError(f"scenario = {scenario!r} is invalid: accepted is a string (the scenario's name)")
    if title is not None and not isinstance(title, str):
        raise ValueError(f"title = {title!r} is invalid: accepted is a string, or None for the controller's name")
    bad = ValueError(f"windows = {windows!r} is invalid: accepted is a sequence of (name, t0, t1) with a non-empty "
                     "name and finite t0 < t1 [s], or of linmotor.reference.Window")
    out = []
    for w in windows if isinstance(windows, (list, tuple)) else ():
        try:
            name, t0, t1 = (w.name, w.t0, w.t1) if hasattr(w, "t1") else w
            t0, t1 = float(t0), float(t1)
        except (TypeError, ValueError):
            raise bad from None
        if not (isinstance(name, str) and name and np.isfinite(t0) and np.isfinite(t1) and t0 < t1):
            raise bad
        out.append((name, t0, t1))
    if not isinstance(windows, (list, tuple)):
        raise bad
    return out


def run(prep: Prepared, *, scenario: str = "", title: str | None = None, windows=()) -> Result:
    """Run a prepared simulation (see :func:`prepare`) and assemble its :class:`Result`.

    ``scenario`` and ``title`` label the result (``info.scenario``, ``info.title``: by default
    the controller's name); ``windows``, a sequence of ``(name, t0, t1)`` (or
    :class:`linmotor.reference.Window`), are added to the reference's windows for windowed
    metrics. Raises :class:`SimulationDiverged` (with the partial result) if the run diverges.
    """
    if prep.t is None:
        raise ValueError("prepared = a check-only preparation is invalid: accepted is prepare(..., sample=True)")
    extra = _labels(scenario, title, windows)
    li = loop_inputs(prep)
    from numba.core.registry import CPUDispatcher

    from .loop import python_loop, run_loop

    backend = prep.options.backend
    if backend == "compiled" and not isinstance(li.step, CPUDispatcher):
        backend = "python"  # a plain Python step function cannot be called from compiled code
    wall = time.perf_counter()
    if backend == "compiled":
        try:
            status, k = run_loop(li.step, li.control, li.plant, li.sensor, li.limits, li.out)
        except MemoryError:
            raise
        except Exception as exc:  # noqa: BLE001 - the compiled kernels do not raise: the step did
            raise _step_failed(prep, exc) from None
    else:
        loop = python_loop(_solve_ivp_interval(prep) if backend == "solve_ivp" else None)
        status, k = loop(_python_step(li.step, prep), li.control, li.plant, li.sensor, li.limits, li.out)
    wall = time.perf_counter() - wall
    res = assemble(prep, li, Outcome(int(status), int(k), backend, wall), scenario=scenario, title=title,
                   windows=extra)
    f = res.info.failure
    if f is not None:
        raise SimulationDiverged(
            f"simulation of {res.controller!r} diverged at t = {f.time:.6g} s (sample {f.sample}, signal "
            f"{f.signal}): {f.reason}", res, f.time, f.signal, f.sample)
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


def _nonfinite_law(prep: Prepared, li: LoopInputs, k: int) -> str | None:
    """Which force law returned a non-finite force over the failing interval ``k`` (None: none did).

    The interval is integrated again, in Python around the same compiled kernels, from the state
    the loop recorded at ``t_k``, and every law is asked for its force wherever the integrator
    evaluates the plant: the built-in path pays nothing for it."""
    import types as pytypes

    from ..components import describe
    from ..plant import kernel as K
    from ..plant.forces import LAW, LAW_PARAMS, ForceLaw
    from ..plant.law_call import call_py

    cp = prep.cp
    laws = [(i, t) for i, t in enumerate(prep.stage.plant.forces) if isinstance(t, ForceLaw)]
    if not laws or prep.options.backend == "solve_ivp":
        return None
    rows = [j for j in range(cp.ti.shape[0]) if cp.ti[j, K.TR.code] == LAW]  # in the order of the terms
    lw = LAW_PARAMS.at
    found: list = []

    def probe(x, v):
        if found or not (np.isfinite(x) and np.isfinite(v)):
            return
        for (i, term), j in zip(laws, rows):
            o = int(cp.ti[j, K.TR.offset])
            f = call_py(cp.pf[o + lw.address], x, v, cp.pf, o + lw.params)
            if not np.isfinite(f):
                found.append(f"force law forces[{i}] {describe('force', term)} returned F = {float(f)!r} at x = {x:.6g} m, "
                             f"v = {v:.6g} m/s (a law that raises returns nan)")
                return

    def net_force(x, v, f, s, ti, pf, anc):
        probe(x, v)
        return K.net_force(x, v, f, s, ti, pf, anc)

    def rhs(s, u, fext, ti, pf, ds, anc):
        probe(s[K.X.x], s[K.X.v])
        K.rhs(s, u, fext, ti, pf, ds, anc)

    py = K.rk4_interval.py_func
    interval = pytypes.FunctionType(py.__code__, {**py.__globals__, "net_force": net_force, "rhs": rhs})
    pl, xs = li.plant, li.out.state[k].copy()
    with np.errstate(all="ignore"):
        interval(xs, float(li.out.ua[k]), pl.fext, 2 * pl.nsub * k, pl.nsub, pl.h, cp.ti, cp.pf,
                 np.zeros((K.N_WORK, xs.shape[0])), np.zeros((max(cp.ti.shape[0], 1), K.N_ANCHOR)))
    return found[0] if found else None


def _failure(prep: Prepared, li: LoopInputs, status: int, k: int) -> Failure:
    Ts, tk = prep.options.Ts, float(prep.t[k])
    xs, lim = li.plant.xs, li.limits
    if status == NONFINITE_INPUT:
        return Failure(tk, k, "u", f"controller {prep.controller.name!r} returned u = {li.out.u[k]!r}")
    if status == NONFINITE_STATE:
        law = _nonfinite_law(prep, li, k)
        return Failure(tk, k, "state", f"the plant state became non-finite over [{tk:.6g}, {tk + Ts:.6g}] s"
                       + ("" if law is None else f": {law}"))
    assert status == TRAVEL, status
    return Failure(tk, k, "x", f"position x = {xs[X.x]:.6g} m left the travel range [{lim.x_lo:g}, {lim.x_hi:g}] m "
                               f"over [{tk:.6g}, {tk + Ts:.6g}] s")


def assemble(prep: Prepared, li: LoopInputs, outcome: Outcome, *, scenario: str = "", title: str | None = None,
             windows=()) -> Result:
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
    failure = None if status == OK else _failure(prep, li, status, k)
    info = RunInfo(
        controller=controller.name, Ts=opt.Ts, substeps=opt.substeps, delay=opt.delay, u_max=li.limits.u_max,
        resolution=li.sensor.q, kf=float(stage.plant.motor.kf),
        duration=n * opt.Ts if failure is None else (k + 2) * opt.Ts - opt.Ts,
        backend=outcome.backend, sim_wall_s=outcome.wall_s, scenario=scenario,
        title=controller.name if title is None else title, position_state=cp.position_state,
        state_names=_state_names(prep),
        status="ok" if failure is None else f"diverged at t = {failure.time:.6g} s (sample {k}): {failure.reason}",
        failure=failure,
    )
    names = prep.cc.signal_names
    if failure is None:
        return Result(
            t=t, ref=ref, state=out.state[:n], y=out.y, v_meas=out.v, u_cmd=out.u, u=out.ua,
            signals={name: out.sig[:, j].copy() for j, name in enumerate(names)},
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
