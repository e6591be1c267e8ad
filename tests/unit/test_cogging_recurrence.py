"""The compiled cogging force (one sin/cos of the fundamental per evaluation, from the per-interval
anchor, and the higher harmonics by the angle-addition recurrence) against the direct series
sum_h a_h sin(h w x) + b_h cos(h w x), evaluated with numpy, over 1e6 evaluations along a moving
mover: the recurrence restarts from the fundamental at every evaluation, so its rounding cannot
accumulate along the run."""

from __future__ import annotations

import numpy as np
import pytest

from linmotor.jit import njit
from linmotor.plant import CoggingHarmonics, Motor, Plant
from linmotor.plant import kernel as K

N_EVAL = 1_000_000


@njit(cache=True)  # cached beside the package's kernels, under the digest of the code it calls
def _forces_along(xs, every, ti, pf):
    """The kernel's cogging force at every position of ``xs``, the anchor set at the first position
    of each group of ``every`` (as the loop sets it once per sample interval)."""
    anc = np.zeros((ti.shape[0], K.N_ANCHOR))
    dum = np.zeros(2)
    out = np.empty(xs.shape[0])
    for i in range(xs.shape[0]):
        if i % every == 0:
            K.set_anchors(xs[i], ti, pf, anc)
        out[i] = -K.net_force(xs[i], 0.0, 0.0, dum, ti, pf, anc)
    return out


@pytest.mark.parametrize("step", [2.5e-6, 4e-4], ids=["near-anchor-taylor", "far-libm"])
def test_recurrence_equals_direct_evaluation_over_1e6_steps(step):
    """A 5-harmonic cogging (the DCARC paper's amplitudes at kf = 69) along 1e6 stage positions that
    sweep back and forth over several pitches: within 1e-12 N of the direct series everywhere."""
    cog = CoggingHarmonics(0.05, tuple(np.array([0.02, 0.04, 0.03, 0.006, 0.004]) * 69.0), (0.3, 1.0, 2.0, 0.7, 1.9))
    cp = Plant(Motor(1.0), (cog,)).compile()
    k = np.arange(N_EVAL)
    # RK4-stage-like positions: a sinusoidal sweep of +-0.15 m plus the step between evaluations,
    # the anchor reset every 8 evaluations (2 substeps x 4 stages)
    xs = 0.15 + 0.15 * np.sin(2e-5 * k) + step * (k % 8)
    got = _forces_along(xs, 8, cp.ti, cp.pf)
    want = cog.force(xs)  # one libm sin per harmonic
    err = np.abs(got - want)
    assert err.max() <= 1e-12, (err.max(), int(err.argmax()))
    # and the error does not grow along the run: the last tenth is no worse than 10x the first
    tenth = N_EVAL // 10
    assert err[-tenth:].max() <= max(10 * err[:tenth].max(), 1e-14)
