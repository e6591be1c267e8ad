"""The dual-drive (H-frame) gantry: two parallel Y motors joined by the X beam, and its loop.

The beam (mass ``beam_mass`` with X's stator, yaw inertia ``yaw_inertia`` about its centre) is held at
its ends by the movers of Y1 (at -L/2 along X) and Y2 (at +L/2), L = ``rail_spacing``; the X carriage
(its mover and payload, m_c) rides on it at x_c = x - ``x_mid`` from the centre. With the beam's
translation y = (y1 + y2)/2 and yaw phi = (y2 - y1)/L (small), the kinetic energy is
``M y'^2/2 + S y' phi' + J phi'^2/2`` with

    M = m_1 + m_2 + m_beam + m_c,   S = m_c x_c,   J = J_beam + (m_1 + m_2) (L/2)^2 + m_c x_c^2,

and the yaw is held by the stiffness ``yaw_stiffness`` k_phi of the guides (potential k_phi phi^2/2).
Each mover's net force F_i (its input, viscous, cogging, friction and external force, the one-axis
kernel's :func:`~linmotor.plant.kernel.net_force`) does work at its own coordinate y_i, so in
q = (y1, y2)

    M_q q'' = (F_1 + k_phi phi / L, F_2 - k_phi phi / L),
    M_q = M a a^T + S (a b^T + b a^T) + J b b^T,  a = (1/2, 1/2),  b = (-1/L, 1/L).

x_c is held at its value at the start of each sample interval (the terms in x_c' are left out).
X's own motion along the beam is the one-axis plant of its axis.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import types

from .. import jit
from ..jit import njit

jit.load()

from ..kernels import iir_step, quantize  # noqa: E402
from ..plant.kernel import KF, N_ANCHOR, N_WORK, VISCOUS, X, net_force, rk4_interval, set_anchors  # noqa: E402
from ..sim.loop import CONTROL, LIMITS, PLANT, RECORD, SENSOR, STEP_SIGNATURE  # noqa: E402
from ..sim.status import NONFINITE_INPUT, NONFINITE_STATE, OK, TRAVEL  # noqa: E402
from .contour_law import CP, CS, FR, HF, SY  # noqa: E402
from .loop import COUPLING  # noqa: E402

_a = types.float64[::1]
Frame = namedtuple("Frame", ("p", "sync"), module=__name__)
Frame.__doc__ = "The H-frame: its parameters (contour_law.HFRAME) and the synchronization loop's (contour_law.SYNC)."
FRAME = types.NamedUniTuple(_a, 2, Frame)

_F = types.FunctionType(STEP_SIGNATURE)
LOOP_SIGNATURE = types.UniTuple(types.int64, 3)(_F, _F, _F, CONTROL, CONTROL, CONTROL, PLANT, PLANT, PLANT, SENSOR,
                                                 SENSOR, SENSOR, LIMITS, LIMITS, LIMITS, RECORD, RECORD, RECORD,
                                                 COUPLING, FRAME)


@njit(cache=True)
def _accel(y1, v1, y2, v2, f1, f2, p1, p2, hf, xc, anc1, anc2, dum):
    """(y1'', y2'') of the coupled beam."""
    F1 = net_force(y1, v1, f1 - p1.pf[VISCOUS] * v1, dum, p1.ti, p1.pf, anc1)
    F2 = net_force(y2, v2, f2 - p2.pf[VISCOUS] * v2, dum, p2.ti, p2.pf, anc2)
    L = hf[HF.rail_spacing]
    phi = (y2 - y1) / L
    q1 = F1 + hf[HF.yaw_stiffness] * phi / L
    q2 = F2 - hf[HF.yaw_stiffness] * phi / L
    M = hf[HF.mass]
    S = hf[HF.carriage_mass] * xc
    J = hf[HF.inertia] + hf[HF.carriage_mass] * xc * xc
    # M_q = M a a^T + S (a b^T + b a^T) + J b b^T with a = (1/2, 1/2), b = (-1/L, 1/L)
    m11 = 0.25 * M - S / L + J / (L * L)
    m22 = 0.25 * M + S / L + J / (L * L)
    m12 = 0.25 * M - J / (L * L)
    det = m11 * m22 - m12 * m12
    return (m22 * q1 - m12 * q2) / det, (m11 * q2 - m12 * q1) / det


@njit(cache=True)
def rk4_frame(s1, s2, u1, u2, p1, p2, hf, xc, nsub, h, anc1, anc2, dum):
    """Advance both Y movers' states (y, v) over one sample interval by ``nsub`` RK4 steps."""
    set_anchors(s1[X.x], p1.ti, p1.pf, anc1)
    set_anchors(s2[X.x], p2.ti, p2.pf, anc2)
    f1 = p1.pf[KF] * u1 + p1.fext[0]
    f2 = p2.pf[KF] * u2 + p2.fext[0]
    y1, v1, y2, v2 = s1[X.x], s1[X.v], s2[X.x], s2[X.v]
    for _ in range(nsub):
        a1, b1 = _accel(y1, v1, y2, v2, f1, f2, p1, p2, hf, xc, anc1, anc2, dum)
        a2, b2 = _accel(y1 + 0.5 * h * v1, v1 + 0.5 * h * a1, y2 + 0.5 * h * v2, v2 + 0.5 * h * b1, f1, f2, p1, p2,
                        hf, xc, anc1, anc2, dum)
        a3, b3 = _accel(y1 + 0.5 * h * (v1 + 0.5 * h * a1), v1 + 0.5 * h * a2, y2 + 0.5 * h * (v2 + 0.5 * h * b1),
                        v2 + 0.5 * h * b2, f1, f2, p1, p2, hf, xc, anc1, anc2, dum)
        a4, b4 = _accel(y1 + h * (v1 + 0.5 * h * a2), v1 + h * a3, y2 + h * (v2 + 0.5 * h * b2), v2 + h * b3, f1, f2,
                        p1, p2, hf, xc, anc1, anc2, dum)
        w1, w2, w3 = v1 + 0.5 * h * a1, v1 + 0.5 * h * a2, v1 + h * a3
        z1, z2, z3 = v2 + 0.5 * h * b1, v2 + 0.5 * h * b2, v2 + h * b3
        y1 += h / 6.0 * (v1 + 2.0 * w1 + 2.0 * w2 + w3)
        y2 += h / 6.0 * (v2 + 2.0 * z1 + 2.0 * z2 + z3)
        v1 += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        v2 += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
    s1[X.x], s1[X.v], s2[X.x], s2[X.v] = y1, v1, y2, v2


@njit(cache=True)
def _sense(k, xs, noise, q, vb, va, zi, y_prev, Ts):
    noisy = noise.shape[0] > 1
    xm = xs[0] + noise[k] if noisy else xs[0]
    y = quantize(xm, q)
    vd = 0.0 if k == 0 else (y - y_prev) / Ts
    if zi.shape[0] > 0:
        vd = iir_step(vd, vb, va, zi)
    return y, vd


@njit(cache=True)
def _limit(u, lim, pending):
    """(applied input, new pending input) after saturation and delay."""
    us = min(max(u, -lim.u_max), lim.u_max)
    if lim.delay == 0:
        return us, pending
    return pending, us


@njit(LOOP_SIGNATURE, cache=True)
def run_hframe(sx, s1, s2, cx, c1, c2, px, p1, p2, ex, e1, e2, lx, l1, l2, ox, o1, o2, cpl, frame):
    """Run X, Y1 and Y2; returns (status, sample of the failure or n, failing axis 0/1/2 or -1)."""
    n = cx.ref.shape[0]
    work = np.zeros((N_WORK, px.xs.shape[0]))
    anc_x = np.zeros((max(px.ti.shape[0], 1), N_ANCHOR))
    anc1 = np.zeros((max(p1.ti.shape[0], 1), N_ANCHOR))
    anc2 = np.zeros((max(p2.ti.shape[0], 1), N_ANCHOR))
    dum = np.zeros(2)
    zx = np.zeros(max(ex.vb.shape[0], ex.va.shape[0]) - 1)
    z1 = np.zeros(max(e1.vb.shape[0], e1.va.shape[0]) - 1)
    z2 = np.zeros(max(e2.vb.shape[0], e2.va.shape[0]) - 1)
    gx, g1, g2 = np.zeros(ox.sig.shape[1]), np.zeros(o1.sig.shape[1]), np.zeros(o2.sig.shape[1])
    Ts = px.h * px.nsub
    hf, sy = frame.p, frame.sync
    cp, cs, fr, crec = cpl.p, cpl.s, cpl.frame, cpl.rec
    coupled = cp[CP.on] > 0.5
    ypx = yp1 = yp2 = 0.0
    uax = ua1 = ua2 = 0.0
    upx = up1 = up2 = 0.0
    for k in range(n):
        for j in range(px.xs.shape[0]):
            ox.state[k, j] = px.xs[j]
        o1.state[k, 0], o1.state[k, 1] = p1.xs[0], p1.xs[1]
        o2.state[k, 0], o2.state[k, 1] = p2.xs[0], p2.xs[1]
        yx, vx = _sense(k, px.xs, ex.noise, ex.q, ex.vb, ex.va, zx, ypx, Ts)
        y1, v1 = _sense(k, p1.xs, e1.noise, e1.q, e1.vb, e1.va, z1, yp1, Ts)
        y2, v2 = _sense(k, p2.xs, e2.noise, e2.q, e2.vb, e2.va, z2, yp2, Ts)
        ypx, yp1, yp2 = yx, y1, y2
        ux = sx(k, k * Ts, yx, vx, cx.ref[k], uax, cx.p, cx.s, gx)
        u1 = s1(k, k * Ts, y1, v1, c1.ref[k], ua1, c1.p, c1.s, g1)
        u2 = s2(k, k * Ts, y2, v2, c2.ref[k], ua2, c2.p, c2.s, g2)
        if sy[SY.on] > 0.5:  # synchronization: drive the measured yaw y2 - y1 to zero
            us = sy[SY.mass] * (sy[SY.kp] * (y2 - y1) + sy[SY.kd] * (v2 - v1))
            u1 += us
            u2 -= us
        if coupled:  # the contour loop of the gantry (linmotor.gantry.loop), Y's part on both drives
            yy = 0.5 * (y1 + y2)
            dx, dy = yx - cx.ref[k, 0], yy - c1.ref[k, 0]
            e_n = fr[k, FR.nx] * dx + fr[k, FR.ny] * dy
            e_t = fr[k, FR.tx] * dx + fr[k, FR.ty] * dy
            eps = e_n - 0.5 * fr[k, FR.kappa] * e_t * e_t
            cs[CS.integral] += cp[CP.Ts] * eps
            de = 0.0 if k == 0 else (eps - cs[CS.eps_prev]) / cp[CP.Ts]
            cs[CS.eps_prev] = eps
            uc = cp[CP.kp] * eps + cp[CP.ki] * cs[CS.integral] + cp[CP.kd] * de
            cux = -cp[CP.mass_x] * fr[k, FR.nx] * uc
            cuy = -cp[CP.mass_y] * fr[k, FR.ny] * uc
            crec[k, 0], crec[k, 1], crec[k, 2] = eps, cux, cuy
            ux += cux
            u1 += cuy
            u2 += cuy
        ox.y[k], ox.v[k], ox.u[k] = yx, vx, ux
        o1.y[k], o1.v[k], o1.u[k] = y1, v1, u1
        o2.y[k], o2.v[k], o2.u[k] = y2, v2, u2
        for j in range(gx.shape[0]):
            ox.sig[k, j] = gx[j]
        for j in range(g1.shape[0]):
            o1.sig[k, j] = g1[j]
        for j in range(g2.shape[0]):
            o2.sig[k, j] = g2[j]
        if not np.isfinite(ux):
            return NONFINITE_INPUT, k, 0
        if not np.isfinite(u1):
            return NONFINITE_INPUT, k, 1
        if not np.isfinite(u2):
            return NONFINITE_INPUT, k, 2
        uax, upx = _limit(ux, lx, upx)
        ua1, up1 = _limit(u1, l1, up1)
        ua2, up2 = _limit(u2, l2, up2)
        ox.ua[k], o1.ua[k], o2.ua[k] = uax, ua1, ua2
        xc = px.xs[X.x] - hf[HF.x_mid]
        rk4_interval(px.xs, uax, px.fext, 2 * px.nsub * k, px.nsub, px.h, px.ti, px.pf, work, anc_x)
        rk4_frame(p1.xs, p2.xs, ua1, ua2, p1, p2, hf, xc, p1.nsub, p1.h, anc1, anc2, dum)
        for j in range(px.xs.shape[0]):
            if not np.isfinite(px.xs[j]):
                return NONFINITE_STATE, k, 0
        if not (np.isfinite(p1.xs[0]) and np.isfinite(p1.xs[1])):
            return NONFINITE_STATE, k, 1
        if not (np.isfinite(p2.xs[0]) and np.isfinite(p2.xs[1])):
            return NONFINITE_STATE, k, 2
        if px.xs[X.x] < lx.x_lo or px.xs[X.x] > lx.x_hi:
            return TRAVEL, k, 0
        if p1.xs[X.x] < l1.x_lo or p1.xs[X.x] > l1.x_hi:
            return TRAVEL, k, 1
        if p2.xs[X.x] < l2.x_lo or p2.xs[X.x] > l2.x_hi:
            return TRAVEL, k, 2
    return OK, n, -1
