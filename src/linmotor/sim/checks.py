"""The checks a run makes before its first sample, beyond those its parts make of themselves.

Its parts' types, its size (memory and wall time on this machine), its reference (finite (n, 4)
rows at the sample times), its controller's compiled form and step, the labels given to its
result. Each failed check is a ValueError naming the parameter, the value and what is accepted;
none imports numba, except to compile a plugin's step for the loop's signature.
"""

from __future__ import annotations

import os

import numpy as np

from .. import jit
from .. import validate as V
from ..control.base import CompiledController, Controller
from ..plant.stage import Stage
from ..reference.base import COLUMNS as REFERENCE_COLUMNS
from ..reference.base import Reference, rows
from .. import shared
from .options import SimOptions

#: memory a run may take, as a fraction of this machine's physical memory
MEMORY_FRACTION = 0.5
#: longest run accepted: estimated wall time [s] (at ``STEP_COST`` per RK4 substep)
MAX_WALL_S = 24 * 3600.0
#: a generous upper bound of the cost of one RK4 substep with the controller [s]
STEP_COST = 2e-7
#: the arguments of a controller's step, as a message writes them
STEP_ARGS = "step(k, t, y, v, ref, u_prev, p, s, sig) -> float"
#: at most this many sample times are evaluated when a run is only checked (a run checks every one)
CHECK_TIMES = 1 << 16


def check_parts(stage: Stage, controller: Controller, reference: Reference) -> None:
    """ValueError unless the parts of a run are linmotor's own kinds."""
    if not isinstance(stage, Stage):
        raise ValueError(f"stage = {stage!r} is invalid: accepted is a linmotor.Stage")
    if not isinstance(controller, Controller):
        raise ValueError(f"controller = {controller!r} is invalid: accepted is a linmotor Controller")
    if not isinstance(reference, Reference):
        raise ValueError(f"reference = {reference!r} is invalid: accepted is a linmotor Reference")


# ---- size ------------------------------------------------------------------------------------------


def _physical_memory() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8e9


def estimate(stage: Stage, n: int, opt: SimOptions, n_signals: int = 8) -> tuple[float, float]:
    """(bytes, seconds) a run of ``n`` samples needs: recorded arrays, external-force grid, RK4 work."""
    ns = stage.plant.n_states
    per_sample = 8.0 * (ns + 4 + 5 + n_signals + 2)
    sub = 1 if opt.auto else opt.substeps  # 'auto': at least one (checked again once chosen)
    ext = 8.0 * 2 * sub if stage.plant.external.time_varying else 0.0
    return n * (per_sample + ext), n * sub * STEP_COST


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


#: the most samples of a run: far beyond what fits in memory, the bound at which the count is still exact
MAX_SAMPLES = 1e15


def check_timing(stage: Stage, duration: float, opt: SimOptions) -> int:
    """The number of samples of a run, after checking that this machine can hold and run it."""
    V.positive("duration", duration)
    ratio = duration / opt.Ts
    if not ratio < MAX_SAMPLES:  # inf (1e308 / 1e-308) included: refused before it is made an integer
        raise ValueError(f"duration = {duration!r} s is invalid at Ts = {opt.Ts!r} s: the run would have {ratio:.3g} "
                         f"samples, accepted is at most {MAX_SAMPLES:.0e} (shorten the run, or raise Ts)")
    n = int(round(ratio))
    if n < 1:
        raise ValueError(f"Ts = {opt.Ts!r} s is invalid for duration = {duration!r} s: accepted is a sample "
                         "period no longer than the run")
    _check_size(stage, n, opt, duration)
    return n


# ---- the controller --------------------------------------------------------------------------------


def _short(obj, width: int = 60) -> str:
    r = repr(obj)
    return r if len(r) <= width else r[:width - 3] + "..."


def check_compiled(controller: Controller, cc) -> None:
    """ValueError naming the controller unless its ``compile()`` returned a
    :class:`CompiledController` whose step the loop can call (see :func:`check_step`)."""
    if not isinstance(cc, CompiledController):
        raise ValueError(f"controller {controller.name!r}: compile() returned {type(cc).__name__} "
                         f"{_short(cc)}: accepted is a linmotor.control.base.CompiledController")
    check_step(controller, cc)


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


# ---- the reference ---------------------------------------------------------------------------------


def _reference_name(reference: Reference) -> str:
    """``'ramp' (Ramp)``: the reference's type tag and class (the inner one of an init filter)."""
    from ..components import describe

    inner, via = reference, ""
    while isinstance(getattr(inner, "inner", None), Reference):
        inner, via = inner.inner, " through its init filter"
    return f"{describe('reference', inner)}{via}"


def reference_grid(reference: Reference, t: np.ndarray) -> np.ndarray:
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
    initial state): its evaluate must give finite (n, 4) rows at the sample times (see
    :func:`check_trajectory`)."""
    check_trajectory(reference.start_from(stage.plant.x0, stage.plant.v0, 0.0), n, options.Ts)


def check_trajectory(reference: Reference, n: int, Ts: float) -> None:
    """ValueError naming the reference (already started) unless it gives finite (n, 4) rows at the
    sample times ``k Ts``: at most :data:`CHECK_TIMES` of them, evenly spread (then every time up to
    the first bad one found, to name the first bad time). An init filter's inner reference is
    checked in its place: the filter adds a finite free response (and its matrix exponentials need
    scipy.linalg, which a check does not import)."""
    from ..reference.init_filter import InitializationFilter

    while isinstance(reference, InitializationFilter):
        reference = reference.inner
    shared.get("trajectory", (reference, int(n), float(Ts)), lambda: _check_trajectory(reference, n, Ts))


def _check_trajectory(reference: Reference, n: int, Ts: float) -> bool:
    stride = max(1, -(-n // CHECK_TIMES))
    idx = np.arange(0, n, stride)
    try:
        reference_grid(reference, idx * Ts)
        if idx[-1] != n - 1:
            reference_grid(reference, np.array([(n - 1) * Ts]))
    except ValueError:
        if stride == 1:
            raise
        for a in idx:
            reference_grid(reference, np.arange(a, min(a + stride, n)) * Ts)
        raise
    return True


# ---- the labels of the result ----------------------------------------------------------------------


def check_labels(scenario, title, windows) -> list:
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
