"""The initialization filter's uniform-grid factorization against one exponential per time."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from linmotor.reference import InitializationFilter, Sinusoid
from linmotor.reference.init_filter import _uniform_step, expm_times, free_response

DCARC = Sinusoid(0.15, 5.0, phase=-math.pi / 2, offset=0.15)


@pytest.mark.parametrize("beta", [(150.0, 7500.0, 125000.0), (30.0, 300.0, 1000.0), (12.0, 100.0, 400.0)])
@pytest.mark.parametrize("t", [np.arange(50500) * 2e-4, np.arange(3001) * 1e-4 + 0.3, np.linspace(0, 1.2, 1201)])
def test_uniform_grid_equals_direct(beta, t):
    f = InitializationFilter(DCARC, beta, y0=0.02, v0=0.5, a0=-3.0)
    a, e0 = f.companion(), f.initial_error()
    assert _uniform_step(t) is not None
    fast = free_response(a, t, e0)
    direct = expm_times(a, t) @ e0
    # rounding of one extra 3x3 product, relative to the size of exp(a t) e0 over the grid
    scale = np.max(np.abs(np.vstack([direct, [e0]])), axis=0)
    assert np.all(np.abs(fast - direct) <= 1e-12 * scale)
    sub = slice(None, None, max(1, t.size // 200))
    exact = np.array([scipy.linalg.expm(a * ti) @ e0 for ti in t[sub]])
    assert np.all(np.abs(fast[sub] - exact) <= 1e-12 * scale)


def test_irregular_times_take_the_direct_path():
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0, 2.0, 500))
    assert _uniform_step(t) is None
    f = InitializationFilter(DCARC).start_from(0.0, 0.0)
    np.testing.assert_array_equal(f.error(t)[:, :3], expm_times(f.companion(), t) @ f.initial_error())
