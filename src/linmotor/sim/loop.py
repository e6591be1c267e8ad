"""The compiled sampled-data loop (see docs/timing.md for the exact timing).

At every sample instant t_k = k*Ts:
  1. the encoder samples the plant: y_k = quantize(x(t_k) + n_k), v_k = filtered backward difference
     (x: the motor side, or the load side of a flexible mode with ``sensor = "load"``);
  2. the controller computes u_k from (y_k, v_k, ref_k, u_applied_{k-1});
  3. the actuator saturates it; with ``delay = 0`` the saturated u_k is held (ZOH) over
     [t_k, t_{k+1}), with ``delay = 1`` it is held over [t_{k+1}, t_{k+2}) (one-sample
     computation delay; u = 0 over the first interval);
  4. the plant is integrated over the interval by ``nsub`` RK4 steps.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types

from ..plant.kernel import rk4_interval, sensed_index
from ..kernels import iir_step, quantize

from .status import NONFINITE_INPUT, NONFINITE_STATE, OK, TRAVEL  # noqa: F401


# The controller's step is passed as a first-class function of a fixed signature
# (STEP_SIGNATURE), so numba compiles and caches this loop once for every controller: a step
# argument typed by its dispatcher would make the on-disk cache key per process and never hit.
_f = types.float64
_a = types.float64[::1]
_m = types.float64[:, ::1]
_i = types.int64
STEP_SIGNATURE = _f(_i, _f, _f, _f, _a, _f, _a, _a, _a)
LOOP_SIGNATURE = types.UniTuple(_i, 2)(
    types.FunctionType(STEP_SIGNATURE), _a, _a, _a, types.int64[:, ::1], _a, _i, _f, _a, _a, _f, _a, _a, _m,
    _f, _i, _f, _f, _m, _a, _a, _a, _a, _m,
)


@njit(LOOP_SIGNATURE, cache=True)
def run_loop(step, p, s, xs, ti, pf, nsub, h, fext, noise, q, vb, va, ref,
             u_max, delay, x_lo, x_hi, out_state, out_y, out_v, out_u, out_ua, out_sig):
    """Run the closed loop; returns (status, sample index of the failure or n)."""
    n = ref.shape[0]
    ns = xs.shape[0]
    work = np.zeros((5, ns))
    anc = np.zeros((max(ti.shape[0], 1), 3))
    nz = max(vb.shape[0], va.shape[0]) - 1
    zi = np.zeros(nz)
    sig = np.zeros(out_sig.shape[1])
    noisy = noise.shape[0] > 1
    filtered = nz > 0
    Ts = h * nsub
    isens = sensed_index(ti, pf)  # 0 (motor side) unless a flexible mode's encoder is on the load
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
        rk4_interval(xs, u_applied, fext, 2 * nsub * k, nsub, h, ti, pf, work, anc)
        for j in range(ns):
            if not np.isfinite(xs[j]):
                return NONFINITE_STATE, k
        if xs[0] < x_lo or xs[0] > x_hi:
            return TRAVEL, k
    return OK, n
