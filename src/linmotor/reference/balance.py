"""Diagonal balancing of a small square matrix by powers of two (LAPACK ``dgebal``, ``JOB = 'S'``).

``scipy.linalg.matrix_balance(a, permute=False, separate=True)`` calls LAPACK's ``dgebal`` with
``JOB = 'S'``; importing ``scipy.linalg`` costs a run's start-up about as much as importing numba,
and the initialization filter needs only this one routine on a 3x3 matrix. :func:`balance` is the
same algorithm (LAPACK 3.5 and later: 2-norms of the row and column without the permutation
step), step for step, so it returns the same scaling factors and the same balanced matrix (every
factor is a power of two, every scaling exact); tests/unit/test_balance.py compares it with
scipy's on the filters' matrices and on random ones.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["balance"]

_RADIX = 2.0
_FACTOR = 0.95
_SFMIN1 = np.finfo(float).tiny / np.finfo(float).eps  # LAPACK dlamch('S') / dlamch('P')
_SFMAX1 = 1.0 / _SFMIN1
_SFMIN2 = _SFMIN1 * _RADIX
_SFMAX2 = 1.0 / _SFMIN2


def _norm2(x: np.ndarray) -> float:
    """The 2-norm without overflow or underflow of the squares (as LAPACK's dnrm2)."""
    return math.hypot(*x.tolist())


def balance(a) -> tuple[np.ndarray, np.ndarray]:
    """``(b, scale)``: ``b = D^-1 a D`` with ``D = diag(scale)``, each ``scale[i]`` a power of two
    chosen so that row and column ``i`` of ``b`` have about the same 2-norm (``dgebal``, ``JOB = 'S'``).

    Raises ValueError for a matrix that is not square or has a non-finite entry.
    """
    b = np.array(a, dtype=float)
    if b.ndim != 2 or b.shape[0] != b.shape[1]:
        raise ValueError(f"a matrix of shape {b.shape} is invalid: accepted is a square matrix")
    if not np.all(np.isfinite(b)):
        raise ValueError("a matrix with a non-finite entry is invalid: accepted is finite entries")
    n = b.shape[0]
    scale = np.ones(n)
    noconv = True
    while noconv:
        noconv = False
        for i in range(n):
            c = _norm2(b[:, i])
            r = _norm2(b[i, :])
            ca = float(np.max(np.abs(b[:, i])))
            ra = float(np.max(np.abs(b[i, :])))
            if c == 0.0 or r == 0.0:
                continue
            if not math.isfinite(c + ca + r + ra):
                raise ValueError("a matrix whose row or column norm overflows is invalid: accepted is norms "
                                 "below the largest float")
            g = r / _RADIX
            f = 1.0
            s = c + r
            while c < g and max(f, c, ca) < _SFMAX2 and min(r, g, ra) > _SFMIN2:
                f *= _RADIX
                c *= _RADIX
                ca *= _RADIX
                r /= _RADIX
                g /= _RADIX
                ra /= _RADIX
            g = c / _RADIX
            while g >= r and max(r, ra) < _SFMAX2 and min(f, c, g, ca) > _SFMIN2:
                f /= _RADIX
                c /= _RADIX
                g /= _RADIX
                ca /= _RADIX
                r *= _RADIX
                ra *= _RADIX
            if c + r >= _FACTOR * s:
                continue
            if f < 1.0 and scale[i] < 1.0 and f * scale[i] <= _SFMIN1:
                continue
            if f > 1.0 and scale[i] > 1.0 and scale[i] >= _SFMAX1 / f:
                continue
            scale[i] *= f
            noconv = True
            b[i, :] *= 1.0 / f
            b[:, i] *= f
    return b, scale
