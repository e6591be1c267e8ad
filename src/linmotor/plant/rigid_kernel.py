"""The sample interval of the common plant, its force terms known when the run starts.

Every built-in scenario's plant is rigid (state ``[x, v]``), under a constant external force,
with harmonic cogging and Karnopp friction (:mod:`linmotor.plant.forces`). For such a plant
(one harmonic row and/or one Karnopp row, in the table's order) :func:`rigid_params` gathers,
once per run, the numbers the right-hand side reads into one small array of fixed layout
(:data:`RIGID_TERMS`), and :func:`rigid_interval` integrates an interval with the terms written
out: no term table read and branched on at every force evaluation, no array index computed
from a table offset. Its operations are those of :func:`linmotor.plant.kernel.rk4_interval`'s
scalar path in the same order (``set_anchors``, ``_sincos_near``, ``_harmonics``, the Karnopp
branch of ``net_force``), so both give the same numbers bit for bit
[test_rigid_kernel: ``test_specialized_interval_bit_identical_to_table``]. Any other plant
(no terms of these kinds only, bristle or load-side states, a time-varying external force)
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

# Taylor coefficients of sin and cos (those of linmotor.plant.kernel)
_S3, _S5, _S7, _S9, _S11 = -1 / 6, 1 / 120, -1 / 5040, 1 / 362880, -1 / 39916800
_C2, _C4, _C6, _C8, _C10 = -1 / 2, 1 / 24, -1 / 720, 1 / 40320, -1 / 3628800


@njit(**_JIT)
def rigid_params(ti, pf, fext, ns):
    """The :data:`RIGID_TERMS` array of a rigid plant (``ns == 2``, constant ``fext``) whose table
    holds one harmonic row with at least one harmonic and/or one Karnopp row after it, else an
    empty array (the generic interval)."""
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
        if nh < 1:
            return none
    rp = np.zeros(R.ab + PAIR * nh)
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


@njit(**_JIT)
def rigid_interval(x, v, u, nsub, h, rp):
    """Position and velocity after one sample interval of ``nsub`` RK4 steps of length ``h`` from
    ``x, v`` under the input ``u`` (``rp`` from :func:`rigid_params`).

    The four stages of a step share one evaluation of the force (stage ``st`` at ``xe, ve``), so
    that the terms' code appears once."""
    m = rp[R.m]
    im = rp[R.im]
    b = rp[R.b]
    fe = rp[R.fe]
    ku = rp[R.kf] * u
    has_h = rp[R.has_h] > 0.5
    w = rp[R.w]
    nh = int(rp[R.nh])
    xa = x
    sa = 0.0
    ca = 0.0
    if has_h:  # the anchor of the interval (set_anchors)
        sa = np.sin(w * x)
        ca = np.cos(w * x)
    has_k = rp[R.has_k] > 0.5
    fc = rp[R.fc]
    fs = rp[R.fs]
    vs = rp[R.vs]
    kb = rp[R.kb]
    dv = rp[R.dv]
    tau = rp[R.tau]
    fstat = rp[R.fstat]
    hh = 0.5 * h
    for _ in range(nsub):
        a1 = a2 = a3 = 0.0
        v2 = v3 = 0.0
        xe = x
        ve = v
        for st in range(4):
            f = ku + fe - b * ve
            if has_h:  # _sincos_near, then _harmonics
                d = w * (xe - xa)
                if abs(d) < 0.1:
                    d2 = d * d
                    sd = d * (1.0 + d2 * (_S3 + d2 * (_S5 + d2 * (_S7 + d2 * (_S9 + d2 * _S11)))))
                    cd = 1.0 + d2 * (_C2 + d2 * (_C4 + d2 * (_C6 + d2 * (_C8 + d2 * _C10))))
                    s1 = sa * cd + ca * sd
                    c1 = ca * cd - sa * sd
                else:
                    s1 = np.sin(w * xe)
                    c1 = np.cos(w * xe)
                s = s1
                c = c1
                fh = rp[R.ab] * s + rp[R.ab + 1] * c
                for i in range(1, nh):
                    s, c = s * c1 + c * s1, c * c1 - s * s1
                    fh += rp[R.ab + PAIR * i] * s + rp[R.ab + 1 + PAIR * i] * c
                f -= fh
            if has_k:  # Karnopp, last: it balances the other forces
                if abs(ve) > dv:
                    fr = fc + kb * abs(ve)
                    if fs != 0.0:
                        r = ve / vs
                        fr += fs * np.exp(-r * r)
                    f -= fr if ve > 0.0 else -fr
                else:
                    need = f + m * ve / tau
                    if need > fstat:
                        need = fstat
                    elif need < -fstat:
                        need = -fstat
                    f -= need
            a = f * im
            if st == 0:
                a1 = a
                xe = x + hh * v
                ve = v + hh * a1
                v2 = ve
            elif st == 1:
                a2 = a
                xe = x + hh * v2
                ve = v + hh * a2
                v3 = ve
            elif st == 2:
                a3 = a
                xe = x + h * v3
                ve = v + h * a3
            else:
                x += h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + ve)
                v += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a)
    return x, v
