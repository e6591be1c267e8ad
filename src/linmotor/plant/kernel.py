"""Compiled plant: the right-hand side of the equation of motion and the RK4 interval.

The plant is encoded as a float vector ``pf`` and an integer term table ``ti`` (rows of
``(type code, offset into pf, state index)``) by :meth:`linmotor.plant.Plant.compile`. The codes are
:data:`linmotor.plant.codes.KERNEL_CODES`; a row's parameters start at its offset, laid out by the
term's :class:`~linmotor.layout.Layout` (``pf[o + K.fc]``; declared in forces.py and dynamics.py). A
:class:`~linmotor.plant.forces.ForceLaw` row calls the law's own compiled function (law_call.py);
an unknown code raises.
State vector: ``s = [x, v, z_1, ...]`` (position [m], velocity [m/s], LuGre bristle states [m]),
then, with a flexible mode, ``[x_2, v_2]`` of the load side and, with a current loop, the applied
force ``F`` [N] (:mod:`linmotor.plant.dynamics`). ``x, v`` are the motor side's; the header's
mass is the mass the input force accelerates (the motor side's ``m_1`` with a flexible mode).
"""

from __future__ import annotations

import numpy as np
from ..jit import njit

from ..layout import Layout
from . import law_call
from .dynamics import AMPLIFIER, AMPLIFIER_PARAMS, FLEXIBLE, FLEXIBLE_PARAMS
from .forces import (CUBIC, HARMONIC, HARMONIC_PAIR, HARMONICS, KARNOPP, KARNOPP_PARAMS, LAW, LAW_PARAMS, LUGRE, LUGRE_PARAMS, SMOOTH,
                     SMOOTH_FRICTION, TABLE, TABLE_PARAMS)

#: the head of pf: the mass the input force accelerates [kg], kf [N/V], the viscous B [N/(m/s)]
PLANT_HEADER = Layout("PlantHeader", "m_total", "kf", "viscous")
M_TOTAL, KF, VISCOUS = PLANT_HEADER.at
HEADER = PLANT_HEADER.size
#: a row of the term table ti: type code, offset of the term's parameters in pf, its first state
TERM_ROW = Layout("TermRow", "code", "offset", "state")
TR = TERM_ROW.at
#: the head of the state vector: the motor side's position [m] and velocity [m/s]
STATE_HEAD = Layout("PlantStateHead", "x", "v")
X = STATE_HEAD.at
#: a flexible mode's load-side states, from the row's first state: position [m], velocity [m/s]
LOAD_SIDE = Layout("LoadSide", "x2", "v2")
LS = LOAD_SIDE.at
#: a harmonic term's anchor row: x_a, sin(w x_a), cos(w x_a)
ANCHOR = Layout("Anchor", "x", "sin", "cos")
AN = ANCHOR.at
#: the rows of the RK4 scratch array: the four stage derivatives and the trial state
RK4_WORK = Layout("RK4Work", "k1", "k2", "k3", "k4", "trial")
W = RK4_WORK.at
N_WORK, N_ANCHOR = RK4_WORK.size, ANCHOR.size

# each term's parameter layout (declared beside the term; numba folds the indices to constants)
H = HARMONICS.at
T = TABLE_PARAMS.at
HP = HARMONIC_PAIR.at
CB = CUBIC.at
PAIR, SEGMENT = HARMONIC_PAIR.size, CUBIC.size  # plain ints: numba folds them
SM = SMOOTH.at
K = KARNOPP_PARAMS.at
LG = LUGRE_PARAMS.at
LW = LAW_PARAMS.at
FX = FLEXIBLE_PARAMS.at
AM = AMPLIFIER_PARAMS.at


_JIT = dict(cache=True, error_model="numpy")

# Taylor coefficients of sin and cos
_S3, _S5, _S7, _S9, _S11 = -1 / 6, 1 / 120, -1 / 5040, 1 / 362880, -1 / 39916800
_C2, _C4, _C6, _C8, _C10 = -1 / 2, 1 / 24, -1 / 720, 1 / 40320, -1 / 3628800


@njit(inline="always", **_JIT)
def _sincos_near(x, w, anc, j):
    """sin(w x), cos(w x) from the anchor (x_a, sin(w x_a), cos(w x_a)) of term j.

    Within one sample interval the mover moves little, so d = w (x - x_a) is small and
    sin d, cos d come from their Taylor series (truncation below 1e-20 for |d| < 0.1);
    farther away the libm functions are called. Both are exact to rounding.
    """
    d = w * (x - anc[j, AN.x])
    if abs(d) < 0.1:
        d2 = d * d
        sd = d * (1.0 + d2 * (_S3 + d2 * (_S5 + d2 * (_S7 + d2 * (_S9 + d2 * _S11)))))
        cd = 1.0 + d2 * (_C2 + d2 * (_C4 + d2 * (_C6 + d2 * (_C8 + d2 * _C10))))
        sa = anc[j, AN.sin]
        ca = anc[j, AN.cos]
        return sa * cd + ca * sd, ca * cd - sa * sd
    return np.sin(w * x), np.cos(w * x)


@njit(inline="always", **_JIT)
def _harmonics(x, pf, o, anc, j):
    w = pf[o + H.w]
    n = int(pf[o + H.n])
    ab = o + H.ab
    s1, c1 = _sincos_near(x, w, anc, j)
    s = s1
    c = c1
    f = pf[ab + HP.a] * s + pf[ab + HP.b] * c
    for h in range(1, n):
        s, c = s * c1 + c * s1, c * c1 - s * s1
        f += pf[ab + HP.a + PAIR * h] * s + pf[ab + HP.b + PAIR * h] * c
    return f


@njit(**_JIT)
def set_anchors(x, ti, pf, anc):
    """Anchor the harmonic terms' sin/cos at position x (once per sample interval)."""
    for j in range(ti.shape[0]):
        if ti[j, TR.code] == HARMONIC:
            w = pf[ti[j, TR.offset] + H.w]
            anc[j, AN.x] = x
            anc[j, AN.sin] = np.sin(w * x)
            anc[j, AN.cos] = np.cos(w * x)


@njit(**_JIT)
def _table(x, pf, o):
    x0 = pf[o + T.x0]
    per = pf[o + T.period]
    n = int(pf[o + T.n])
    k0 = o + T.data  # knots (n + 1), then 4 coefficients per interval
    c0 = k0 + n + 1
    xr = x0 + (x - x0) % per
    lo = 0
    hi = n
    while hi - lo > 1:  # bisection on the knots
        mid = (lo + hi) // 2
        if pf[k0 + mid] <= xr:
            lo = mid
        else:
            hi = mid
    d = xr - pf[k0 + lo]
    c = c0 + SEGMENT * lo
    return pf[c + CB.c0] + d * (pf[c + CB.c1] + d * (pf[c + CB.c2] + d * pf[c + CB.c3]))


@njit(inline="always", **_JIT)
def _stribeck(v, pf, o):
    f = pf[o + K.fc] + pf[o + K.b] * abs(v)
    if pf[o + K.fs] != 0.0:
        r = v / pf[o + K.vs]
        f += pf[o + K.fs] * np.exp(-r * r)
    return f


@njit(inline="always", **_JIT)
def bristle_rate(v, z, pf, o):
    """LuGre z' = v - |v| z / g(v), g(v) = (fc + fs exp(-(v/vs)^2)) / sigma0."""
    r = v / pf[o + LG.vs]
    g = (pf[o + LG.fc] + pf[o + LG.fs] * np.exp(-r * r)) / pf[o + LG.sigma0]
    return v - abs(v) * z / g


@njit(inline="always", **_JIT)
def net_force(x, v, f, s, ti, pf, anc):
    """Net force [N]: ``f`` (input and external force) minus every force term.

    Reads bristle states from ``s`` (their rates come from :func:`bristle_rate`).
    """
    m = pf[M_TOTAL]
    for j in range(ti.shape[0]):
        code = ti[j, TR.code]
        o = ti[j, TR.offset]
        if code == HARMONIC:
            f -= _harmonics(x, pf, o, anc, j)
        elif code == TABLE:
            f -= _table(x, pf, o)
        elif code == SMOOTH_FRICTION:
            # b |v| sgn(v) = b v is smooth already: only the Coulomb-Stribeck part is smoothed
            # (b |v| tanh(v / v_eps) would put a kink in dF/dv at v = 0 and cost RK4 its order)
            fr = pf[o + SM.fc]
            if pf[o + SM.fs] != 0.0:
                r = v / pf[o + SM.vs]
                fr += pf[o + SM.fs] * np.exp(-r * r)
            f -= fr * np.tanh(v / pf[o + SM.v_eps]) + pf[o + SM.b] * v
        elif code == LUGRE:
            z = s[ti[j, TR.state]]
            f -= pf[o + LG.sigma0] * z + pf[o + LG.sigma1] * bristle_rate(v, z, pf, o) + pf[o + LG.sigma2] * v
        elif code == FLEXIBLE or code == AMPLIFIER:
            continue  # dynamics rows (see rhs), not force terms
        elif code == KARNOPP:  # always last: it balances the net force of all other terms
            if abs(v) > pf[o + K.dv]:
                fr = _stribeck(v, pf, o)
                f -= fr if v > 0.0 else -fr
            else:
                need = f + m * v / pf[o + K.tau_stick]
                fstat = pf[o + K.fc] + pf[o + K.fs]
                if need > fstat:
                    need = fstat
                elif need < -fstat:
                    need = -fstat
                f -= need
        elif code == LAW:  # a registered term's own compiled force function (forces.ForceLaw)
            f -= law_call.call(pf[o + LW.address], x, v, pf, o + LW.params)
        else:
            raise ValueError("unknown force-term code in the plant's term table (see Plant.compile)")
    return f


@njit(**_JIT)
def rhs(s, u, fext, ti, pf, ds, anc):
    """Write ds/dt of the plant state ``s`` under input ``u`` [V] and external force ``fext`` [N]."""
    v = s[X.v]
    il = -1
    ia = -1
    for j in range(ti.shape[0]):
        if ti[j, TR.code] == FLEXIBLE:
            il = j
        elif ti[j, TR.code] == AMPLIFIER:
            ia = j
    if ia < 0:
        f = pf[KF] * u + fext - pf[VISCOUS] * v
    else:  # current loop: F' = w_c (kf u - F), the applied force F is a state
        i = ti[ia, TR.state]
        f = s[i] + fext - pf[VISCOUS] * v
        ds[i] = pf[ti[ia, TR.offset] + AM.omega] * (pf[KF] * u - s[i])
    if il >= 0:  # two-mass mode: spring k and damper c from the load side [x_2, v_2] (pf: m_2, k, c)
        o = ti[il, TR.offset]
        i = ti[il, TR.state]
        fs = pf[o + FX.k] * (s[i + LS.x2] - s[X.x]) + pf[o + FX.c] * (s[i + LS.v2] - v)
        f += fs
        ds[i + LS.x2] = s[i + LS.v2]
        ds[i + LS.v2] = -fs / pf[o + FX.m2]
    f = net_force(s[X.x], v, f, s, ti, pf, anc)
    for j in range(ti.shape[0]):
        if ti[j, TR.code] == LUGRE:
            i = ti[j, TR.state]
            ds[i] = bristle_rate(v, s[i], pf, ti[j, TR.offset])
    ds[X.x] = v
    ds[X.v] = f / pf[M_TOTAL]


@njit(inline="always", **_JIT)
def _ext_force(fext, f0, i):
    """External force at the start, middle and end of substep ``i`` (length-1 ``fext``: constant)."""
    if fext.shape[0] == 1:
        return fext[0], fext[0], fext[0]
    j = f0 + 2 * i
    return fext[j], fext[j + 1], fext[j + 2]


@njit(**_JIT)
def rk4_interval(s, u, fext, f0, nsub, h, ti, pf, work, anc):
    """Advance ``s`` in place over one sample interval by ``nsub`` RK4 steps of length ``h``.

    ``fext`` holds the external force at the half-substep grid of this interval starting at
    index ``f0`` (``fext[f0 + 2*i]`` at substep start, ``+1`` mid, ``+2`` end); a length-1
    ``fext`` means a constant force. ``work`` is (5, n) scratch, ``anc`` (n_terms, 3) scratch.
    """
    n = s.shape[0]
    set_anchors(s[X.x], ti, pf, anc)
    if n == 2:  # no bristle states: scalar RK4 in registers
        x = s[X.x]
        v = s[X.v]
        ku = pf[KF] * u
        b = pf[VISCOUS]
        im = 1.0 / pf[M_TOTAL]
        dum = work[W.k1]
        for i in range(nsub):
            fa, fb, fc = _ext_force(fext, f0, i)
            a1 = net_force(x, v, ku + fa - b * v, dum, ti, pf, anc) * im
            x2 = x + 0.5 * h * v
            v2 = v + 0.5 * h * a1
            a2 = net_force(x2, v2, ku + fb - b * v2, dum, ti, pf, anc) * im
            x3 = x + 0.5 * h * v2
            v3 = v + 0.5 * h * a2
            a3 = net_force(x3, v3, ku + fb - b * v3, dum, ti, pf, anc) * im
            x4 = x + h * v3
            v4 = v + h * a3
            a4 = net_force(x4, v4, ku + fc - b * v4, dum, ti, pf, anc) * im
            x += h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        s[X.x] = x
        s[X.v] = v
        return
    k1 = work[W.k1]
    k2 = work[W.k2]
    k3 = work[W.k3]
    k4 = work[W.k4]
    tmp = work[W.trial]
    for i in range(nsub):
        fa, fb, fc = _ext_force(fext, f0, i)
        rhs(s, u, fa, ti, pf, k1, anc)
        for j in range(n):
            tmp[j] = s[j] + 0.5 * h * k1[j]
        rhs(tmp, u, fb, ti, pf, k2, anc)
        for j in range(n):
            tmp[j] = s[j] + 0.5 * h * k2[j]
        rhs(tmp, u, fb, ti, pf, k3, anc)
        for j in range(n):
            tmp[j] = s[j] + h * k3[j]
        rhs(tmp, u, fc, ti, pf, k4, anc)
        for j in range(n):
            s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(**_JIT)
def sensed_index(ti, pf):
    """Index in the state vector of the position the encoder reads (0: the motor side)."""
    for j in range(ti.shape[0]):
        if ti[j, TR.code] == FLEXIBLE and pf[ti[j, TR.offset] + FX.sensor] > 0.5:
            return ti[j, TR.state]
    return X.x


def rhs_py(ti, pf):
    """A ``f(t, s, u, fext)`` wrapper of the compiled right-hand side for scipy integrators."""

    anc = np.zeros((max(ti.shape[0], 1), N_ANCHOR))
    anc[:, AN.x] = np.nan  # no anchor: every sin/cos from libm

    def f(t, s, u, fext):
        ds = np.empty_like(s)
        rhs(np.ascontiguousarray(s, dtype=np.float64), float(u), float(fext), ti, pf, ds, anc)
        return ds

    return f


@njit(**_JIT)
def interval_end_positions(states, u, fext, nsub, Ts, ti, pf, pos):
    """The motor side's position and state ``pos`` (the position the encoder reads) at the end of
    every sample interval of a recorded run, each interval integrated by ``nsub`` RK4 steps from the
    recorded state ``states[k]`` under the recorded input ``u[k]`` (``fext``: the external-force grid
    of that step count): a (K, 2) array."""
    ns = states.shape[1]
    work = np.zeros((N_WORK, ns))
    anc = np.zeros((max(ti.shape[0], 1), N_ANCHOR))
    s = np.empty(ns)
    h = Ts / nsub
    out = np.empty((u.shape[0], 2))
    for k in range(u.shape[0]):
        for j in range(ns):
            s[j] = states[k, j]
        rk4_interval(s, u[k], fext, 2 * nsub * k, nsub, h, ti, pf, work, anc)
        out[k, 0] = s[X.x]
        out[k, 1] = s[pos]
    return out


@njit(**_JIT)
def largest_position_difference(a, b):
    """max_k of the larger of |a[k, 0] - b[k, 0]| and |a[k, 1] - b[k, 1]| (end positions of two step
    counts, :func:`interval_end_positions`); a NaN counts as the largest."""
    err = 0.0
    for k in range(a.shape[0]):
        d = max(abs(a[k, 0] - b[k, 0]), abs(a[k, 1] - b[k, 1]))
        if not d <= err:
            err = d
    return err
