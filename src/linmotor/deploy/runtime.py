"""A controller for hardware in the loop: the exported C step behind ``step(y, t)``.

``ctrl = lm.runtime(scenario, "DCARC1")`` builds the controller's C module (as
:func:`linmotor.deploy.sil.prepare_c`) with the harness of :file:`codegen/c/harness.c`, which does
in C what the simulated loop does around the step (:func:`linmotor.sim.loop.run_loop`): the
backward-difference velocity of the measured positions and its filter, the reference row of the
sample (the reference sampled on the scenario's grid beforehand), the saturation and the
computation delay of the applied input. ``ctrl.step(y, t)`` is one ctypes call on memory
allocated once: no array is made per call. Fed a simulated run's measured positions at
``t_k = k Ts`` it gives that run's inputs bit for bit.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .sil import prepare_c

__all__ = ["Runtime", "runtime"]


class _RT(ctypes.Structure):
    """The harness's ``NAME_runtime`` struct (codegen/c/harness.c), field for field."""

    _fields_ = [("p", ctypes.c_void_p), ("s", ctypes.c_void_p), ("ref", ctypes.c_void_p), ("n", ctypes.c_long),
                ("k", ctypes.c_long), ("Ts", ctypes.c_double), ("vb", ctypes.c_void_p), ("va", ctypes.c_void_p),
                ("zi", ctypes.c_void_p), ("nz", ctypes.c_long), ("u_max", ctypes.c_double), ("delay", ctypes.c_long),
                ("y_prev", ctypes.c_double), ("u_applied", ctypes.c_double), ("u_pending", ctypes.c_double),
                ("u_cmd", ctypes.c_double), ("v", ctypes.c_double), ("status", ctypes.c_long)]


class Runtime:
    """The compiled controller of one scenario, one sample per :meth:`step` (see the module's text).

    Attributes: ``Ts`` (the sample period [s], as the loop computes it), ``n`` (samples of the
    reference held), ``k`` (the next sample), ``u_cmd`` (the last commanded input, before
    saturation), ``v`` (the last velocity estimate [m/s]), ``module`` (the C module).
    """

    def __init__(self, scenario, controller: str, duration: float | None = None, precision: str = "float64"):
        crun = prepare_c(scenario, controller, duration, precision)
        prep = crun.prep
        self.module = crun.module
        self.name = prep.controller.name
        self._crun = crun
        self._init = crun.library.function("init", None, [ctypes.c_void_p, ctypes.c_void_p])
        self._step = crun.library.function("runtime_step", ctypes.c_double,
                                           [ctypes.c_void_p, ctypes.c_double, ctypes.c_double])
        self._ref = np.ascontiguousarray(prep.ref, dtype=np.float64)
        nz = max(prep.vb.shape[0], prep.va.shape[0]) - 1
        self._vb = np.ascontiguousarray(prep.vb, dtype=np.float64)
        self._va = np.ascontiguousarray(prep.va, dtype=np.float64)
        self._zi = np.zeros(max(nz, 1))
        opt = prep.options
        rt = _RT()
        rt.p, rt.s, rt.ref = crun.params.ctypes.data, crun.state.ctypes.data, self._ref.ctypes.data
        rt.n = self._ref.shape[0]
        rt.Ts = float(opt.Ts / opt.substeps) * int(opt.substeps)  # the loop's Ts = h * nsub
        rt.vb, rt.va, rt.zi, rt.nz = self._vb.ctypes.data, self._va.ctypes.data, self._zi.ctypes.data, nz
        rt.u_max = float(prep.stage.actuator.u_max)
        rt.delay = int(opt.delay)
        self._rt = rt
        self._addr = ctypes.addressof(rt)
        self._n_state = crun.module.n_state
        self.reset()

    def reset(self) -> None:
        """Back to the state before the first sample (``NAME_init``, velocity filter, inputs, k = 0)."""
        self._init(self._crun.params.ctypes.data, self._crun.state.ctypes.data)
        rt = self._rt
        rt.k, rt.status = 0, 0
        rt.y_prev = rt.u_applied = rt.u_pending = rt.u_cmd = rt.v = 0.0
        self._zi[:] = 0.0

    def step(self, y: float, t: float) -> float:
        """The input to apply [V or N, saturated at the actuator's limit] for the measured position
        ``y`` [m] at time ``t`` [s] (``t_k = k Ts``); ValueError after the reference's last sample."""
        u = self._step(self._addr, y, t)
        if u != u and self._rt.status:
            raise ValueError(f"sample k = {self._rt.k} is invalid: accepted are samples 0 to {self._rt.n - 1}, the "
                             f"reference held for this runtime (give runtime(..., duration=) a longer run)")
        return u

    @property
    def Ts(self) -> float:
        return self._rt.Ts

    @property
    def n(self) -> int:
        return self._rt.n

    @property
    def k(self) -> int:
        return self._rt.k

    @property
    def u_cmd(self) -> float:
        return self._rt.u_cmd

    @property
    def v(self) -> float:
        return self._rt.v

    @property
    def state(self) -> dict:
        """The controller's state by name (its state layout's slots; blocks as arrays)."""
        lay = self._crun.prep.cc.state_layout
        return lay.unpack(self._crun.state[:self._n_state].astype(np.float64))

    @property
    def signals(self) -> dict:
        """The signals of the last step by name (as a run records them)."""
        sig = self._crun.state[self._n_state:]
        return {nm: float(sig[i]) for i, nm in enumerate(self.module.signal_names)}

    def __repr__(self):
        return f"<Runtime {self.name} ({self.module.precision}): sample {self.k} of {self.n}, Ts = {self.Ts:g} s>"


def runtime(scenario, controller: str, *, duration: float | None = None, precision: str = "float64") -> Runtime:
    """The :class:`Runtime` of ``controller`` of ``scenario`` (a Scenario, or a scenario's name or path),
    its reference held for ``duration`` [s] (default: the scenario's)."""
    if not hasattr(scenario, "controller"):
        from ..scenarios import load

        scenario = load(str(scenario))
    return Runtime(scenario, controller, duration, precision)
