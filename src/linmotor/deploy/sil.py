"""Software in the loop: the simulated closed loop calling the exported C step.

:func:`prepare_c` compiles a scenario's controller for a run (as the simulator does), exports it
(:func:`linmotor.codegen.generate`), builds it (:func:`linmotor.codegen.build.build`) and puts in
place of the numba step a compiled wrapper that calls the C step on the C structs (their memory
held by numpy arrays here, filled by ``NAME_init``); the loop itself is the simulator's
(:func:`linmotor.sim.engine.run`), unchanged. With ``precision = "float64"`` the run is bit for
bit the numba run.
"""

from __future__ import annotations

import copy
import ctypes
import dataclasses

import numpy as np

from ..codegen import PRECISIONS, CModule, generate
from ..codegen.build import Library, build
from ..sim.diagnosis import diverged
from ..sim.engine import SimulationDiverged, prepare, run
from ..sim.result import Result

__all__ = ["CRun", "prepare_c", "run_c"]

_DTYPE = {"float64": np.float64, "float32": np.float32}


@dataclasses.dataclass
class CRun:
    """A prepared run of a controller's C module: the prepared run (its controller compiled by
    numba's side, for the arrays and layouts), the module, its library and the C structs' memory."""

    prep: object
    module: CModule
    library: Library
    params: np.ndarray      # NAME_params, as an array of its precision
    state: np.ndarray       # NAME_state: the state slots, then sig[]


def prepare_c(scenario, controller: str, duration: float | None = None, precision: str = "float64") -> CRun:
    """Check and compile ``controller`` of ``scenario`` for a run and build its C module."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision = {precision!r} is invalid: accepted is one of {', '.join(PRECISIONS)}")
    c = scenario.controller(controller)
    prep = prepare(scenario.stage, c, scenario.reference, duration or scenario.duration, scenario.options)
    module = generate(c, prep.cc, precision=precision, origin=f" from scenario {scenario.name!r}")
    lib = build(module)
    dt = _DTYPE[precision]
    params = np.zeros(module.n_params, dtype=dt)
    state = np.zeros(module.n_state + module.n_signals, dtype=dt)
    ctypes.memmove(params.ctypes.data, ctypes.addressof(ctypes.c_char.in_dll(lib.lib, f"{module.name}_params_default")),
                   params.nbytes)
    init = lib.function("init", None, [ctypes.c_void_p, ctypes.c_void_p])
    init(params.ctypes.data, state.ctypes.data)
    return CRun(prep, module, lib, params, state)


def _wrapper(crun: CRun):
    """A numba step of the loop's signature that calls the C step on ``crun``'s structs."""
    from numba import njit

    from ..sim.loop import STEP_SIGNATURE

    c_step = crun.library.function("sil_step", ctypes.c_double,
                                   [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long, ctypes.c_double,
                                    ctypes.c_double, ctypes.c_double, ctypes.c_void_p, ctypes.c_double,
                                    ctypes.c_void_p])
    pa, sa = crun.params.ctypes.data, crun.state.ctypes.data

    @njit(STEP_SIGNATURE)
    def c_call(k, t, y, v, ref, u_prev, p, s, sig):
        return c_step(pa, sa, k, t, y, v, ref.ctypes.data, u_prev, sig.ctypes.data)

    return c_call


def run_c(scenario, controller: str, duration: float | None = None, precision: str = "float64") -> Result:
    """Run ``controller`` of ``scenario`` with its exported C step in the simulated loop; the
    result's ``info.backend`` is ``c`` (``c-float32`` in single precision)."""
    crun = prepare_c(scenario, controller, duration, precision)
    cc = crun.prep.cc
    step = _wrapper(crun)
    c_cc = copy.copy(cc)  # the same arrays, layouts, names, units and warnings; the C step
    c_cc.step = step
    prep = dataclasses.replace(crun.prep, cc=c_cc)
    c = crun.prep.controller
    backend = "c" if precision == "float64" else "c-float32"
    try:
        res = run(prep, scenario=scenario.name, title=f"{scenario.name}: {c.name}",
                  windows=[(w.name, w.t0, w.t1) for w in scenario.windows])
    except SimulationDiverged as exc:
        raise diverged(_labelled(exc.result, backend)) from None
    return _labelled(res, backend)


def _labelled(res: Result, backend: str) -> Result:
    return dataclasses.replace(res, info=dataclasses.replace(res.info, backend=backend))
