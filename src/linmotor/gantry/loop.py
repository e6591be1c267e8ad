"""The sampled-data loop of a two-axis gantry: both axes sampled and driven at the same instants.

Each axis runs exactly the one-axis loop of :mod:`linmotor.sim.loop` (the same bundles, the same
order of operations, the same kernels), so an axis whose inputs match a one-axis run gives its
result bit for bit. At every sample instant t_k = k*Ts:

  1. each encoder samples its axis (quantizer, backward-difference velocity, its filter);
  2. each axis's controller computes its input u_i from its own measurements and reference;
  3. with a contour loop (:mod:`linmotor.gantry.contour`), its correction is added to each input
     along the path normal (``u_i += -m_i n_i u_c``);
  4. each actuator saturates (and delays) its input and each plant is integrated over the interval.

The run stops at the first sample where an axis fails (non-finite input or state, travel).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import types

from .. import jit
from ..jit import njit

jit.load()

from ..kernels import iir_step, quantize  # noqa: E402
from ..plant.kernel import N_ANCHOR, N_WORK, X, rk4_interval, sensed_index  # noqa: E402
from ..sim.loop import CONTROL, LIMITS, PLANT, RECORD, SENSOR, STEP_SIGNATURE  # noqa: E402
from ..sim.status import NONFINITE_INPUT, NONFINITE_STATE, OK, TRAVEL  # noqa: E402
from .contour_law import CP, CS, FR, N_FRAME  # noqa: E402,F401

_a = types.float64[::1]
_m = types.float64[:, ::1]

Coupling = namedtuple("Coupling", ("p", "s", "frame", "rec"), module=__name__)
Coupling.__doc__ = ("The contour loop: its parameters (contour_law.PARAMS), its state, the path frame of each "
                    "sample (n, N_FRAME) and its record (n, 3): eps_hat, u_c along X, u_c along Y.")
COUPLING = types.NamedTuple((_a, _a, _m, _m), Coupling)

_F = types.FunctionType(STEP_SIGNATURE)
LOOP_SIGNATURE = types.UniTuple(types.int64, 3)(_F, _F, CONTROL, CONTROL, PLANT, PLANT, SENSOR, SENSOR, LIMITS,
                                                 LIMITS, RECORD, RECORD, COUPLING)


@njit(cache=True)
def _sense(k, xs, isens, noise, q, vb, va, zi, y_prev, Ts):
    """The encoder of one axis at sample k (as the one-axis loop): (y, v)."""
    noisy = noise.shape[0] > 1
    xm = xs[isens] + noise[k] if noisy else xs[isens]
    y = quantize(xm, q)
    vd = 0.0 if k == 0 else (y - y_prev) / Ts
    if zi.shape[0] > 0:
        vd = iir_step(vd, vb, va, zi)
    return y, vd


@njit(LOOP_SIGNATURE, cache=True)
def run_gantry(step_x, step_y, cx, cy, px, py, sx, sy, lx, ly, ox, oy, cpl):
    """Run both axes' closed loops; returns (status, sample index of the failure or n, failing axis)."""
    n = cx.ref.shape[0]
    nsx, nsy = px.xs.shape[0], py.xs.shape[0]
    work_x, work_y = np.zeros((N_WORK, nsx)), np.zeros((N_WORK, nsy))
    anc_x = np.zeros((max(px.ti.shape[0], 1), N_ANCHOR))
    anc_y = np.zeros((max(py.ti.shape[0], 1), N_ANCHOR))
    zi_x = np.zeros(max(sx.vb.shape[0], sx.va.shape[0]) - 1)
    zi_y = np.zeros(max(sy.vb.shape[0], sy.va.shape[0]) - 1)
    sig_x, sig_y = np.zeros(ox.sig.shape[1]), np.zeros(oy.sig.shape[1])
    Ts_x, Ts_y = px.h * px.nsub, py.h * py.nsub
    is_x, is_y = sensed_index(px.ti, px.pf), sensed_index(py.ti, py.pf)
    cp, cs, fr, crec = cpl.p, cpl.s, cpl.frame, cpl.rec
    coupled = cp[CP.on] > 0.5
    yp_x, yp_y = 0.0, 0.0
    ua_x, ua_y = 0.0, 0.0
    up_x, up_y = 0.0, 0.0
    for k in range(n):
        for j in range(nsx):
            ox.state[k, j] = px.xs[j]
        for j in range(nsy):
            oy.state[k, j] = py.xs[j]
        y_x, v_x = _sense(k, px.xs, is_x, sx.noise, sx.q, sx.vb, sx.va, zi_x, yp_x, Ts_x)
        y_y, v_y = _sense(k, py.xs, is_y, sy.noise, sy.q, sy.vb, sy.va, zi_y, yp_y, Ts_y)
        yp_x, yp_y = y_x, y_y
        u_x = step_x(k, k * Ts_x, y_x, v_x, cx.ref[k], ua_x, cx.p, cx.s, sig_x)
        u_y = step_y(k, k * Ts_y, y_y, v_y, cy.ref[k], ua_y, cy.p, cy.s, sig_y)
        if coupled:
            # the contour error estimated in the path's frame at the desired point (contour_law)
            dx, dy = y_x - cx.ref[k, 0], y_y - cy.ref[k, 0]
            e_n = fr[k, FR.nx] * dx + fr[k, FR.ny] * dy
            e_t = fr[k, FR.tx] * dx + fr[k, FR.ty] * dy
            eps = e_n - 0.5 * fr[k, FR.kappa] * e_t * e_t
            cs[CS.integral] += cp[CP.Ts] * eps
            de = 0.0 if k == 0 else (eps - cs[CS.eps_prev]) / cp[CP.Ts]
            cs[CS.eps_prev] = eps
            uc = cp[CP.kp] * eps + cp[CP.ki] * cs[CS.integral] + cp[CP.kd] * de
            cux = -cp[CP.mass_x] * fr[k, FR.nx] * uc
            cuy = -cp[CP.mass_y] * fr[k, FR.ny] * uc
            crec[k, 0] = eps
            crec[k, 1] = cux
            crec[k, 2] = cuy
            u_x += cux
            u_y += cuy
        ox.y[k], ox.v[k], ox.u[k] = y_x, v_x, u_x
        oy.y[k], oy.v[k], oy.u[k] = y_y, v_y, u_y
        for j in range(sig_x.shape[0]):
            ox.sig[k, j] = sig_x[j]
        for j in range(sig_y.shape[0]):
            oy.sig[k, j] = sig_y[j]
        if not np.isfinite(u_x):
            return NONFINITE_INPUT, k, 0
        if not np.isfinite(u_y):
            return NONFINITE_INPUT, k, 1
        us_x = min(max(u_x, -lx.u_max), lx.u_max)
        us_y = min(max(u_y, -ly.u_max), ly.u_max)
        if lx.delay == 0:
            ua_x = us_x
        else:
            ua_x = up_x
            up_x = us_x
        if ly.delay == 0:
            ua_y = us_y
        else:
            ua_y = up_y
            up_y = us_y
        ox.ua[k] = ua_x
        oy.ua[k] = ua_y
        rk4_interval(px.xs, ua_x, px.fext, 2 * px.nsub * k, px.nsub, px.h, px.ti, px.pf, work_x, anc_x)
        rk4_interval(py.xs, ua_y, py.fext, 2 * py.nsub * k, py.nsub, py.h, py.ti, py.pf, work_y, anc_y)
        for j in range(nsx):
            if not np.isfinite(px.xs[j]):
                return NONFINITE_STATE, k, 0
        for j in range(nsy):
            if not np.isfinite(py.xs[j]):
                return NONFINITE_STATE, k, 1
        if px.xs[X.x] < lx.x_lo or px.xs[X.x] > lx.x_hi:
            return TRAVEL, k, 0
        if py.xs[X.x] < ly.x_lo or py.xs[X.x] > ly.x_hi:
            return TRAVEL, k, 1
    return OK, n, -1
