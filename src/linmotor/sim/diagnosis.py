"""Why a run stopped: the :class:`Failure` of a diverged run, and the exceptions a run raises.

A run that diverged (a non-finite command, a non-finite plant state, a position outside the travel
range) is a :class:`SimulationDiverged` carrying the partial result; a controller's step that
raised is a :class:`StepFailed`. For a non-finite plant state :func:`diagnose` asks the force laws
of the plant which of them returned a non-finite force over the failing interval.
"""

from __future__ import annotations

import numpy as np

from ..errors import RunFailed
from ..plant.kernel import X
from .prepared import LoopInputs, Prepared
from .result import Result
from .run_info import Failure
from .status import NONFINITE_INPUT, NONFINITE_STATE, TRAVEL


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


def step_failed(controller: str, exc: BaseException) -> StepFailed:
    """The :class:`StepFailed` of a step of the controller named ``controller`` that raised ``exc``."""
    text = str(exc).splitlines()[0] if str(exc) else ""
    return StepFailed(f"controller {controller!r}: its step raised {type(exc).__name__}"
                      + (f": {text}" if text else ""))


def diverged(res: Result) -> SimulationDiverged:
    """The :class:`SimulationDiverged` of a result whose ``info.failure`` is set."""
    f = res.info.failure
    return SimulationDiverged(
        f"simulation of {res.controller!r} diverged at t = {f.time:.6g} s (sample {f.sample}, signal "
        f"{f.signal}): {f.reason}", res, f.time, f.signal, f.sample)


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


def diagnose(prep: Prepared, li: LoopInputs, status: int, k: int) -> Failure:
    """Where and why the loop stopped with ``status`` (not OK) at sample ``k``."""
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
