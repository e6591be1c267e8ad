"""The controllers' continuous friction shape S_f (DCARC paper, Section III.A)."""

from __future__ import annotations

import numpy as np
from ..jit import njit


@njit(cache=True, inline="always")
def sf(v, gain):
    """S_f(v) = (2/pi) arctan(gain * v); the DCARC paper uses gain = 1000 s/m."""
    return 0.6366197723675814 * np.arctan(gain * v)


@njit(cache=True, inline="always")
def dsf(v, gain):
    """dS_f/dv."""
    gv = gain * v
    return 0.6366197723675814 * gain / (1.0 + gv * gv)
