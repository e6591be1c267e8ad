"""The sampled-data loop, one source for every backend (see docs/timing.md for the exact timing).

At every sample instant t_k = k*Ts:
  1. the encoder samples the plant: y_k = quantize(x(t_k) + n_k), v_k = filtered backward difference
     (x: the motor side, or the load side of a flexible mode with ``sensor = "load"``);
  2. the controller computes u_k from (y_k, v_k, ref_k, u_applied_{k-1});
  3. the actuator saturates it; with ``delay = 0`` the saturated u_k is held (ZOH) over
     [t_k, t_{k+1}), with ``delay = 1`` it is held over [t_{k+1}, t_{k+2}) (one-sample
     computation delay; u = 0 over the first interval);
  4. the plant is integrated over the interval by ``nsub`` RK4 steps.

:func:`run_loop` is compiled by numba; :func:`python_loop` gives its own source
(``run_loop.py_func``) to run in Python, for a controller whose step is a plain Python function
(the kernels it calls stay compiled), optionally with another integrator of one interval in
place of ``rk4_interval`` (the ``solve_ivp`` backend).

The loop's inputs and outputs travel in five named bundles (:class:`Control`,
:class:`PlantState`, :class:`Sensor`, :class:`Limits`, :class:`Record`), each a namedtuple of
one fixed numba type, so that no two numbers can be swapped by position: the engine builds
them in one place (``linmotor.sim.engine.loop_inputs``).
"""

from __future__ import annotations

import types as _pytypes
from collections import namedtuple

import numpy as np
from numba import types

from .. import jit
from ..jit import njit

jit.load()  # the kernels below are dispatchers, also for the Python backend (run_loop.py_func)

from ..plant.kernel import N_ANCHOR, N_WORK, X, rk4_interval, sensed_index  # noqa: E402
from ..plant.rigid_kernel import rigid_interval, rigid_params  # noqa: E402
from ..kernels import iir_step, quantize  # noqa: E402

from .status import NONFINITE_INPUT, NONFINITE_STATE, OK, TRAVEL  # noqa: E402,F401

_f = types.float64
_a = types.float64[::1]
_m = types.float64[:, ::1]
_i = types.int64


def _bundle(name: str, doc: str, **fields):
    """A namedtuple class and its numba type (fields: name -> numba type, in order)."""
    cls = namedtuple(name, tuple(fields), module=__name__)
    cls.__doc__ = doc
    tys = tuple(fields.values())
    if all(t == tys[0] for t in tys):
        return cls, types.NamedUniTuple(tys[0], len(tys), cls)
    return cls, types.NamedTuple(tys, cls)


Control, CONTROL = _bundle(
    "Control", "The controller's parameter and state arrays and the reference samples it follows, (n, 4).",
    p=_a, s=_a, ref=_m)
PlantState, PLANT = _bundle(
    "PlantState", "The plant: state (advanced in place), term table, parameters, external force grid, "
                  "RK4 substeps per sample and their length h [s].",
    xs=_a, ti=types.int64[:, ::1], pf=_a, fext=_a, nsub=_i, h=_f)
Sensor, SENSOR = _bundle(
    "Sensor", "The encoder: noise per sample (length 1: none), resolution q [m], velocity filter b, a.",
    noise=_a, q=_f, vb=_a, va=_a)
Limits, LIMITS = _bundle(
    "Limits", "Saturation u_max, computation delay (0 or 1 sample), travel range [x_lo, x_hi] [m].",
    u_max=_f, delay=_i, x_lo=_f, x_hi=_f)
Record, RECORD = _bundle(
    "Record", "Outputs, one row per sample: state (one row more), y, v_meas, u_cmd, u applied, signals.",
    state=_m, y=_a, v=_a, u=_a, ua=_a, sig=_m)

# The controller's step is passed as a first-class function of a fixed signature
# (STEP_SIGNATURE), so numba compiles and caches this loop once for every controller: a step
# argument typed by its dispatcher would make the on-disk cache key per process and never hit.
# (numba converts a dispatcher to a function type only as a top-level argument, not inside a
# namedtuple: the step is the one argument outside the bundles.)
STEP_SIGNATURE = _f(_i, _f, _f, _f, _a, _f, _a, _a, _a)
LOOP_SIGNATURE = types.UniTuple(_i, 2)(types.FunctionType(STEP_SIGNATURE), CONTROL, PLANT, SENSOR, LIMITS, RECORD)


@njit(LOOP_SIGNATURE, cache=True)
def run_loop(step, control, plant, sensor, limits, out):
    """Run the closed loop; returns (status, sample index of the failure or n)."""
    p, s, ref = control.p, control.s, control.ref
    xs, ti, pf, fext, nsub, h = plant.xs, plant.ti, plant.pf, plant.fext, plant.nsub, plant.h
    noise, q, vb, va = sensor.noise, sensor.q, sensor.vb, sensor.va
    u_max, delay, x_lo, x_hi = limits.u_max, limits.delay, limits.x_lo, limits.x_hi
    out_state, out_y, out_v, out_u, out_ua, out_sig = out.state, out.y, out.v, out.u, out.ua, out.sig
    n = ref.shape[0]
    ns = xs.shape[0]
    work = np.zeros((N_WORK, ns))
    anc = np.zeros((max(ti.shape[0], 1), N_ANCHOR))
    nz = max(vb.shape[0], va.shape[0]) - 1
    zi = np.zeros(nz)
    sig = np.zeros(out_sig.shape[1])
    noisy = noise.shape[0] > 1
    filtered = nz > 0
    Ts = h * nsub
    isens = sensed_index(ti, pf)  # 0 (motor side) unless a flexible mode's encoder is on the load
    rp = rigid_params(ti, pf, fext, ns)  # the common plant's terms written out (empty: the table)
    rigid = rp.shape[0] > 0
    y_prev = 0.0
    u_applied = 0.0
    u_pending = 0.0
    for k in range(n):
        for j in range(ns):
            out_state[k, j] = xs[j]
        xm = xs[isens] + noise[k] if noisy else xs[isens]
        y = quantize(xm, q)
        vd = 0.0 if k == 0 else (y - y_prev) / Ts
        if filtered:
            vd = iir_step(vd, vb, va, zi)
        y_prev = y
        u = step(k, k * Ts, y, vd, ref[k], u_applied, p, s, sig)
        out_y[k] = y
        out_v[k] = vd
        out_u[k] = u
        for j in range(sig.shape[0]):
            out_sig[k, j] = sig[j]
        if not np.isfinite(u):
            return NONFINITE_INPUT, k
        us = min(max(u, -u_max), u_max)
        if delay == 0:
            u_applied = us
        else:
            u_applied = u_pending
            u_pending = us
        out_ua[k] = u_applied
        if rigid:
            xs[X.x], xs[X.v] = rigid_interval(xs[X.x], xs[X.v], u_applied, nsub, h, rp)
        else:
            rk4_interval(xs, u_applied, fext, 2 * nsub * k, nsub, h, ti, pf, work, anc)
        for j in range(ns):
            if not np.isfinite(xs[j]):
                return NONFINITE_STATE, k
        if xs[X.x] < x_lo or xs[X.x] > x_hi:
            return TRAVEL, k
    return OK, n


def python_loop(interval=None, specialize=True):
    """:func:`run_loop`'s own source, to be run by Python (same arguments, same order of operations).

    ``interval`` replaces ``rk4_interval`` (same arguments: ``s, u, fext, f0, nsub, h, ti, pf,
    work, anc``; it advances ``s`` in place over the sample interval starting at substep
    ``f0 / 2``) for every plant, the rigid one too; the other kernels it calls are the compiled
    ones. ``specialize=False`` runs every plant through ``rk4_interval`` (the term table).
    """
    f = run_loop.py_func
    if interval is None and specialize:
        return f
    glb = {**f.__globals__, "rigid_params": _no_rigid_params}
    if interval is not None:
        glb["rk4_interval"] = interval
    return _pytypes.FunctionType(f.__code__, glb, f.__name__, f.__defaults__, f.__closure__)


def _no_rigid_params(ti, pf, fext, ns):
    """No plant is the rigid one: every interval through the term table."""
    return np.zeros(0)
