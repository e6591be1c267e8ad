"""Compiled kernels shared by the world side (sensors) and the controllers: the quantizer and one
step of an IIR filter. Neutral ground: neither side reaches through the other for them."""

from __future__ import annotations

import numpy as np

from .jit import njit


@njit(cache=True)
def quantize(x, q):
    """Round ``x`` to the nearest multiple of ``q`` (``q = 0``: unchanged)."""
    if q == 0.0:
        return x
    return q * np.floor(x / q + 0.5)


@njit(cache=True)
def iir_step(x, b, a, zi):
    """One step of a direct-form-II-transposed IIR filter (``a[0] == 1``); ``zi`` updated in place."""
    n = zi.shape[0]
    y = b[0] * x + (zi[0] if n > 0 else 0.0)
    for i in range(n):
        nxt = zi[i + 1] if i + 1 < n else 0.0
        zi[i] = b[i + 1] * x - a[i + 1] * y + nxt
    return y
