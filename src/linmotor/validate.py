"""Parameter checks shared by every component.

Every check raises :class:`ValueError` whose message names the parameter, the bad value
and what is accepted, e.g. ``mass = -1.0 is invalid: accepted is a finite number > 0``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


def _fail(name: str, value, accepted: str):
    raise ValueError(f"{name} = {value!r} is invalid: accepted is {accepted}")


def finite(name: str, value) -> float:
    """A finite real number (a boolean or a string is not a number)."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        _fail(name, value, "a finite real number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        _fail(name, value, "a finite real number")
    if not math.isfinite(v):
        _fail(name, value, "a finite real number")
    return v


def positive(name: str, value) -> float:
    """A finite number > 0."""
    v = finite(name, value)
    if not v > 0.0:
        _fail(name, value, "a finite number > 0")
    return v


def nonnegative(name: str, value) -> float:
    """A finite number >= 0."""
    v = finite(name, value)
    if not v >= 0.0:
        _fail(name, value, "a finite number >= 0")
    return v


def in_range(name: str, value, lo: float, hi: float, *, lo_open=False, hi_open=False) -> float:
    """A finite number in [lo, hi] (or open at either end)."""
    v = finite(name, value)
    ok_lo = v > lo if lo_open else v >= lo
    ok_hi = v < hi if hi_open else v <= hi
    if not (ok_lo and ok_hi):
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        _fail(name, value, f"a finite number in {left}{lo:g}, {hi:g}{right}")
    return v


def integer(name: str, value, minimum: int = 0) -> int:
    """An integer >= minimum."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            _fail(name, value, f"an integer >= {minimum}")
    if value < minimum:
        _fail(name, value, f"an integer >= {minimum}")
    return int(value)


def finite_array(name: str, value, *, ndim: int = 1, length: int | None = None) -> np.ndarray:
    """A float array of finite entries (copied, read-only)."""
    try:
        a = np.array(value, dtype=float)
        if np.asarray(value).dtype.kind in "bUSO" and np.asarray(value).size:
            raise TypeError
    except (TypeError, ValueError, OverflowError):
        _fail(name, value, f"a {ndim}-D array of finite numbers")
    if a.ndim != ndim:
        _fail(name, value, f"a {ndim}-D array of finite numbers")
    if length is not None and a.shape[0] != length:
        _fail(name, value, f"an array of {length} finite numbers (got {a.shape[0]})")
    if not np.all(np.isfinite(a)):
        _fail(name, value, f"a {ndim}-D array of finite numbers")
    a.setflags(write=False)
    return a


def boolean(name: str, value) -> bool:
    """True or False (a number or a string such as "no" is not a boolean)."""
    if not isinstance(value, (bool, np.bool_)):
        _fail(name, value, "true or false")
    return bool(value)


def choice(name: str, value, options: Iterable[str]) -> str:
    """One of a fixed set of strings."""
    opts = list(options)
    if value not in opts:
        _fail(name, value, "one of " + ", ".join(repr(o) for o in opts))
    return value
