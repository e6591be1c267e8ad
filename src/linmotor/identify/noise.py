"""Covariance of the motion estimates from the position sensor's noise, propagated through the
estimator (docs/identify.md, *Intervals*).

The regression of :mod:`linmotor.identify.motion` is built from the measured position
y = x + n (n: the encoder's white noise and quantization error). The model holds exactly for
the true x, so to first order in n the equation error on the fitted rows is e = -S G n with

    G n = M D^2 L n + B D L n + L[c(x) n],     c(x) = sum_h (a_h ds_h/dx + b_h dc_h/dx)

(L the zero-phase low-pass, D the numpy.gradient derivative, S the row selection, s_h, c_h the
cogging basis of eq (3)). The estimator theta = (X^T X)^-1 X^T y is linear in e, so

    cov(theta) = sigma^2 (X^T X)^-1 W^T W (X^T X)^-1,    W = G^T S^T X,

with G^T = (M D^2 L - B D L + c L) on the interior of the log (L of sosfiltfilt is a symmetric
convolution there and the central difference is antisymmetric; the fitted rows stay clear of
both ends). This uses the real structure of e: M L[n''] has its power near the cut-off and
almost none at the low frequencies where the viscous, Coulomb and bias regressors live, which
the standard s^2 (X^T X)^-1 (a flat spectrum) cannot know.

sigma^2 comes from the log itself: the third difference of white noise has variance 20 sigma^2,
and a stage's motion contributes Ts^3 x''' to it, negligible at a controller's sample rate.
"""

from __future__ import annotations

import numpy as np

from .cogging import basis


def sensor_noise_variance(x, rows) -> float:
    """sigma^2 [m^2] of white position noise from the third difference of ``x`` over the boolean
    mask ``rows`` (each difference needs its four samples inside the mask)."""
    x = np.asarray(x, float)
    d3 = np.diff(x, 3)
    m = rows[3:] & rows[:-3]
    if not m.any():
        return 0.0
    return float(np.mean(d3[m] ** 2) / 20.0)


def _slope(x, theta, names, pitch, harmonics) -> np.ndarray:
    """c(x): the derivative of the fitted cogging term with respect to position."""
    c = np.zeros(x.size)
    if pitch is None:
        return c
    w = 2 * np.pi / float(pitch)
    B = basis(x, float(pitch), range(1, harmonics + 1))
    for h in range(1, harmonics + 1):
        a, b = theta[names.index(f"a{h}")], theta[names.index(f"b{h}")]
        s, co = B[:, 2 * h - 2], B[:, 2 * h - 1]
        c += h * w * (a * co - b * s)
    return c


def propagated_covariance(X, theta, names, info, sigma2: float):
    """(cov, predicted RMS of the equation error) from position noise of variance ``sigma2``.

    ``X`` are the fitted rows of :func:`linmotor.identify.motion.regression`, ``info`` its
    info dict (the filter, Ts, the row indices, the measured position, pitch, harmonics).
    """
    L, Ts, idx, x = info["filter"], info["Ts"], info["rows"], info["x"]
    names = list(names)
    M, B = theta[names.index("mass")], theta[names.index("viscous")]
    c = _slope(x, theta, names, info["pitch"], info["harmonics"])

    def Gt(z):
        Lz = L(z)
        dLz = np.gradient(Lz, Ts)
        return M * np.gradient(dLz, Ts) - B * dLz + c * Lz

    n = x.size
    W = np.empty((n, X.shape[1]))
    z = np.zeros(n)
    for j in range(X.shape[1]):
        z[:] = 0.0
        z[idx] = X[:, j]
        W[:, j] = Gt(z)
    Xi = np.linalg.pinv(X.T @ X)
    cov = sigma2 * (Xi @ (W.T @ W) @ Xi)
    # the equation error one row carries: ||G^T delta_t||^2 sigma^2, the LTI part exactly
    # (a unit sample mid-log) and the cogging term with the mean of c^2 over the rows
    d = np.zeros(n)
    d[n // 2] = 1.0
    h = L(d)
    dh = np.gradient(h, Ts)
    lti = M * np.gradient(dh, Ts) - B * dh
    e2 = sigma2 * (float(lti @ lti) + float(np.mean(c[idx] ** 2)) * float(h @ h))
    return cov, float(np.sqrt(e2))
