"""Discontinuous projection for parameter adaptation (DCARC paper, eqs (9), (10), (11), (35)).

Continuous time, eqs (9)-(10)::

    theta_hat' = Proj(Gamma tau),   Proj_i(z_i) = 0 if theta_hat_i = theta_i,max and z_i > 0,
                                                 0 if theta_hat_i = theta_i,min and z_i < 0,
                                                 z_i otherwise.

Digital form, eq (35): with ``Theta_i = theta_hat_i(j) + gamma_i * int_{jT}^{(j+1)T} tau_i dt``
the new estimate is ``Theta_i`` clipped to ``[theta_i,min, theta_i,max]``. The clip keeps
property P1 of eq (11) (``theta_min <= theta_hat <= theta_max``) at every sample, for any
adaptation function.

All functions are numba ``@njit`` and work in place on 1-D float arrays.
"""

from __future__ import annotations

import numpy as np
from ..jit import njit

from .. import validate as V


@njit(cache=True)
def proj(theta, z, tmin, tmax, out):
    """Eq (10): ``out_i = Proj_theta_i(z_i)`` (``z = Gamma tau``); returns ``out``."""
    for i in range(theta.shape[0]):
        zi = z[i]
        if theta[i] >= tmax[i] and zi > 0.0:
            out[i] = 0.0
        elif theta[i] <= tmin[i] and zi < 0.0:
            out[i] = 0.0
        else:
            out[i] = zi
    return out


@njit(cache=True, inline="always")
def clip_scalar(x, lo, hi):
    """Eq (35) for one entry: ``hi`` if ``x > hi``, ``lo`` if ``x < lo``, else ``x``."""
    if x > hi:
        return hi
    if x < lo:
        return lo
    return x


@njit(cache=True)
def projected_update(theta, increment, tmin, tmax):
    """Eq (35) in place: ``theta_i <- clip(theta_i + increment_i, theta_i,min, theta_i,max)``.

    ``increment_i = gamma_i * int tau_i dt`` over one sample interval (eq (35), or its
    integration-by-parts form, eq (37)). A NaN increment leaves the entry unchanged, so a
    non-finite adaptation function can never push the estimate out of its bounds.
    """
    for i in range(theta.shape[0]):
        x = theta[i] + increment[i]
        if x != x:  # NaN
            continue
        theta[i] = clip_scalar(x, tmin[i], tmax[i])
    return theta


def check_bounds(theta0, theta_min, theta_max, names=None):
    """Validate theta(0), theta_min, theta_max (Assumption 1, eq (7)); return float arrays.

    Raises ValueError naming the parameter, the entry, the value and what is accepted when
    the lengths differ, an entry is not finite, ``theta_min_i >= theta_max_i`` or
    ``theta0_i`` lies outside ``[theta_min_i, theta_max_i]``.
    """
    tmin = np.array(V.finite_array("theta_min", theta_min), dtype=float)
    n = tmin.shape[0]
    tmax = np.array(V.finite_array("theta_max", theta_max, length=n), dtype=float)
    th0 = np.array(V.finite_array("theta0", theta0, length=n), dtype=float)
    names = list(names) if names is not None else [str(i) for i in range(n)]
    tmin, tmax, th0 = (np.array([float(x) for x in a]) for a in (tmin, tmax, th0))
    for i in range(n):
        if not tmin[i] < tmax[i]:
            raise ValueError(
                f"theta_min[{i}] ({names[i]}) = {float(tmin[i])!r} is invalid: accepted is a number < "
                f"theta_max[{i}] = {float(tmax[i])!r} (eq (7) needs theta_min < theta_max in every entry)"
            )
        if not tmin[i] <= th0[i] <= tmax[i]:
            raise ValueError(
                f"theta0[{i}] ({names[i]}) = {float(th0[i])!r} is invalid: accepted is a number in "
                f"[theta_min[{i}], theta_max[{i}]] = [{float(tmin[i])!r}, {float(tmax[i])!r}]"
            )
    return th0, tmin, tmax
