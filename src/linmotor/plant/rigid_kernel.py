"""The sample interval of the common plant, its force terms known when the run starts.

Every built-in scenario's plant is rigid (state ``[x, v]``), under a constant external force,
with harmonic cogging and Karnopp friction (:mod:`linmotor.plant.forces`). For such a plant
(one harmonic row of at most :data:`MAX_RIGID_HARMONICS` harmonics and/or one Karnopp row, in the
table's order) :func:`rigid_params` gathers,
once per run, the numbers the right-hand side reads into one small array of fixed layout
(:data:`RIGID_TERMS`), and :func:`rigid_interval` integrates an interval with the terms written
out: no term table read and branched on at every force evaluation, no array index computed
from a table offset. Its operations are those of :func:`linmotor.plant.kernel.rk4_interval`'s
scalar path in the same order (``set_anchors``, ``_sincos_near``, ``_harmonics``, the Karnopp
branch of ``net_force``), so both give the same numbers bit for bit
[test_rigid_kernel: ``test_specialized_interval_bit_identical_to_table``]. Any other plant
(terms of other kinds, more harmonics, bristle or load-side states, a time-varying external force)
gets an empty array, and the loop runs the generic table interval.
"""

from __future__ import annotations

import numpy as np

from ..jit import njit
from ..layout import Block, Layout
from .forces import HARMONIC, HARMONIC_PAIR, HARMONICS, KARNOPP, KARNOPP_PARAMS
from .kernel import KF, M_TOTAL, TR, VISCOUS

#: the numbers of the rigid right-hand side: the header (mass, its inverse, kf, viscous B), the
#: external force, the cogging term (on: 1.0; w, number of harmonics, then a_1, b_1, a_2, ... in
#: ``ab``) and the Karnopp term (on: 1.0; fc, fs, vs, b, dv, tau_stick and fc + fs)
RIGID_TERMS = Layout("RigidTerms", "m", "im", "kf", "b", "fe", "has_h", "w", "nh", "has_k", "fc", "fs", "vs", "kb",
                     "dv", "tau", "fstat", Block("ab"), header=False)
R = RIGID_TERMS.at
H = HARMONICS.at
K = KARNOPP_PARAMS.at
PAIR = HARMONIC_PAIR.size

_JIT = dict(cache=True, error_model="numpy")
#: the most harmonics of the cogging term the written-out interval holds (more: the term table)
MAX_RIGID_HARMONICS = 8

# Taylor coefficients of sin and cos (those of linmotor.plant.kernel)
_S3, _S5, _S7, _S9, _S11 = -1 / 6, 1 / 120, -1 / 5040, 1 / 362880, -1 / 39916800
_C2, _C4, _C6, _C8, _C10 = -1 / 2, 1 / 24, -1 / 720, 1 / 40320, -1 / 3628800


@njit(**_JIT)
def rigid_params(ti, pf, fext, ns):
    """The :data:`RIGID_TERMS` array of a rigid plant (``ns == 2``, constant ``fext``) whose table
    holds one harmonic row of 1 to :data:`MAX_RIGID_HARMONICS` harmonics and/or one Karnopp row
    after it, else an empty array (the generic interval)."""
    none = np.zeros(0)
    if ns != 2 or fext.shape[0] != 1:
        return none
    oh = -1
    ok = -1
    for j in range(ti.shape[0]):
        code = ti[j, TR.code]
        if code == HARMONIC and oh < 0 and ok < 0:
            oh = ti[j, TR.offset]
        elif code == KARNOPP and ok < 0:
            ok = ti[j, TR.offset]
        else:
            return none
    nh = 0
    if oh >= 0:
        nh = int(pf[oh + H.n])
        if nh < 1 or nh > MAX_RIGID_HARMONICS:
            return none
    rp = np.zeros(R.ab + PAIR * MAX_RIGID_HARMONICS)
    rp[R.m] = pf[M_TOTAL]
    rp[R.im] = 1.0 / pf[M_TOTAL]
    rp[R.kf] = pf[KF]
    rp[R.b] = pf[VISCOUS]
    rp[R.fe] = fext[0]
    if oh >= 0:
        rp[R.has_h] = 1.0
        rp[R.w] = pf[oh + H.w]
        rp[R.nh] = nh
        for i in range(PAIR * nh):
            rp[R.ab + i] = pf[oh + H.ab + i]
    if ok >= 0:
        rp[R.has_k] = 1.0
        rp[R.fc] = pf[ok + K.fc]
        rp[R.fs] = pf[ok + K.fs]
        rp[R.vs] = pf[ok + K.vs]
        rp[R.kb] = pf[ok + K.b]
        rp[R.dv] = pf[ok + K.dv]
        rp[R.tau] = pf[ok + K.tau_stick]
        rp[R.fstat] = pf[ok + K.fc] + pf[ok + K.fs]
    return rp


@njit(inline="always", **_JIT)
def _force(x, v, f, xa, sa, ca, w, nh, ab, has_k, kp):
    """``f`` minus the cogging force at ``x`` (``nh`` harmonics, none: 0; ``ab`` their a_1, b_1,
    ..., zero-padded) and the Karnopp friction at ``v`` (``kp``: m, fc, fs, vs, b, dv, tau_stick,
    fc + fs): ``net_force``'s operations for these terms, in its order. Scalars and tuples only:
    an array argument of an inlined function costs a reference count at every evaluation."""
    a1, b1, a2, b2, a3, b3, a4, b4, a5, b5, a6, b6, a7, b7, a8, b8 = ab
    m, fc, fs, vs, kb, dv, tau, fstat = kp
    if nh > 0:  # _sincos_near, then _harmonics
        d = w * (x - xa)
        if abs(d) < 0.1:
            d2 = d * d
            sd = d * (1.0 + d2 * (_S3 + d2 * (_S5 + d2 * (_S7 + d2 * (_S9 + d2 * _S11)))))
            cd = 1.0 + d2 * (_C2 + d2 * (_C4 + d2 * (_C6 + d2 * (_C8 + d2 * _C10))))
            s1 = sa * cd + ca * sd
            c1 = ca * cd - sa * sd
        else:
            s1 = np.sin(w * x)
            c1 = np.cos(w * x)
        s = s1
        c = c1
        fh = a1 * s + b1 * c
        if nh > 1:
            s, c = s * c1 + c * s1, c * c1 - s * s1
            fh += a2 * s + b2 * c
            if nh > 2:
                s, c = s * c1 + c * s1, c * c1 - s * s1
                fh += a3 * s + b3 * c
                if nh > 3:
                    s, c = s * c1 + c * s1, c * c1 - s * s1
                    fh += a4 * s + b4 * c
                    if nh > 4:
                        s, c = s * c1 + c * s1, c * c1 - s * s1
                        fh += a5 * s + b5 * c
                        if nh > 5:
                            s, c = s * c1 + c * s1, c * c1 - s * s1
                            fh += a6 * s + b6 * c
                            if nh > 6:
                                s, c = s * c1 + c * s1, c * c1 - s * s1
                                fh += a7 * s + b7 * c
                                if nh > 7:
                                    s, c = s * c1 + c * s1, c * c1 - s * s1
                                    fh += a8 * s + b8 * c
        f -= fh
    if has_k:  # Karnopp, last: it balances the other forces
        if abs(v) > dv:
            fr = fc + kb * abs(v)
            if fs != 0.0:
                r = v / vs
                fr += fs * np.exp(-r * r)
            f -= fr if v > 0.0 else -fr
        else:
            need = f + m * v / tau
            if need > fstat:
                need = fstat
            elif need < -fstat:
                need = -fstat
            f -= need
    return f


@njit(**_JIT)
def rigid_interval(x, v, u, nsub, h, rp):
    """Position and velocity after one sample interval of ``nsub`` RK4 steps of length ``h`` from
    ``x, v`` under the input ``u`` (``rp`` from :func:`rigid_params`)."""
    m = rp[R.m]
    im = rp[R.im]
    b = rp[R.b]
    fe = rp[R.fe]
    ku = rp[R.kf] * u
    w = rp[R.w]
    nh = int(rp[R.nh]) if rp[R.has_h] > 0.5 else 0
    xa = x
    sa = 0.0
    ca = 0.0
    if nh > 0:  # the anchor of the interval (set_anchors)
        sa = np.sin(w * x)
        ca = np.cos(w * x)
    c = R.ab  # the coefficients, zero beyond the term's own
    ab = (rp[c], rp[c + 1], rp[c + 2], rp[c + 3], rp[c + 4], rp[c + 5], rp[c + 6], rp[c + 7],
          rp[c + 8], rp[c + 9], rp[c + 10], rp[c + 11], rp[c + 12], rp[c + 13], rp[c + 14], rp[c + 15])
    has_k = rp[R.has_k] > 0.5
    kp = (m, rp[R.fc], rp[R.fs], rp[R.vs], rp[R.kb], rp[R.dv], rp[R.tau], rp[R.fstat])
    for _ in range(nsub):
        f1 = _force(x, v, ku + fe - b * v, xa, sa, ca, w, nh, ab, has_k, kp)
        a1_ = f1 * im
        x2 = x + 0.5 * h * v
        v2 = v + 0.5 * h * a1_
        f2 = _force(x2, v2, ku + fe - b * v2, xa, sa, ca, w, nh, ab, has_k, kp)
        a2_ = f2 * im
        x3 = x + 0.5 * h * v2
        v3 = v + 0.5 * h * a2_
        f3 = _force(x3, v3, ku + fe - b * v3, xa, sa, ca, w, nh, ab, has_k, kp)
        a3_ = f3 * im
        x4 = x + h * v3
        v4 = v + h * a3_
        f4 = _force(x4, v4, ku + fe - b * v4, xa, sa, ca, w, nh, ab, has_k, kp)
        a4_ = f4 * im
        x += h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v += h / 6.0 * (a1_ + 2.0 * a2_ + 2.0 * a3_ + a4_)
    return x, v
