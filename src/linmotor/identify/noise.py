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

Quantization is not white noise. At a nearly constant speed v the quantization error of an
encoder of step q is a sawtooth whose sampled (aliased) frequency is frac(v Ts / q) / Ts: near
a whole number of counts per sample it falls inside the filter's pass band, where D^2 L
amplifies it far beyond what q^2/12 spread evenly up to Nyquist predicts. Its share of the
equation error is therefore computed rather than assumed (:func:`quantization_prediction`):
the log's smoothed motion L[x] is quantized again with the log's step q (at random sub-step
offsets, with the white noise the log shows beyond q^2/12 added before the quantizer, as a
sensor does), and the resulting measurement error is passed through G on the fitted rows.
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


def quantum(x) -> float | None:
    """The position quantum of a log: the smallest nonzero step, if the steps are its multiples."""
    d = np.abs(np.diff(np.asarray(x, float)))
    d = d[d > 0]
    if d.size == 0:
        return None
    q = float(d.min())
    ratio = d / q
    if np.all(np.abs(ratio - np.round(ratio)) < 1e-3):
        return float(f"{q:.3g}")
    return None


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


def forward_error(n, theta, names, info) -> np.ndarray:
    """G n: the equation error (every sample) that a measurement error ``n`` [m] of the position
    causes in the regression of :func:`linmotor.identify.motion.regression` with parameters ``theta``."""
    L, Ts = info["filter"], info["Ts"]
    names = list(names)
    M, B = theta[names.index("mass")], theta[names.index("viscous")]
    c = _slope(info["x"], theta, names, info["pitch"], info["harmonics"])
    Ln = L(n)
    dLn = np.gradient(Ln, Ts)
    return M * np.gradient(dLn, Ts) + B * dLn + L(c * n)


#: re-quantizations of the smoothed motion averaged by :func:`quantization_prediction`
DRAWS = 8


def quantization_prediction(theta, names, info, q: float, sigma2: float, draws: int = DRAWS,
                            seed: int = 0) -> tuple[float, float]:
    """(predicted RMS of the equation error on the fitted rows, white-noise variance [m^2]) for a
    position quantized with step ``q`` [m] whose third difference shows the variance ``sigma2``.

    The measurement error ``Q(x + c + n_w) - (x + c)`` is formed on the log's smoothed motion
    x = L[x_log] at ``draws`` random offsets c in [0, q) (numpy.random.default_rng(seed)) and mapped
    through :func:`forward_error`. The white noise n_w (variance sigma_w^2) is the part of
    ``sigma2`` that quantization does not explain: sigma_w^2 starts at sigma2 minus the third-
    difference variance of the quantized motion alone and is corrected twice by the difference
    between ``sigma2`` and the third-difference variance of the synthetic measurement (0 for a
    noise-free encoder; sigma2 - q^2/12 once the noise dithers the quantizer).
    """
    L, x, idx, moving = info["filter"], info["x"], info["rows"], info["moving"]
    xs = L(x)
    offsets = np.random.default_rng(seed).uniform(0.0, q, int(draws))

    def errors(sw2):
        sw = float(np.sqrt(max(sw2, 0.0)))
        for i, c in enumerate(offsets):
            z = xs + c
            if sw > 0.0:   # the same noise sequence for a draw at every sw (the correction converges)
                z = z + sw * np.random.default_rng([seed, i]).standard_normal(x.size)
            yield q * np.round(z / q) - (xs + c)

    def third(sw2):  # the estimator of sensor_noise_variance on the synthetic measurements
        return float(np.mean([sensor_noise_variance(n, moving) for n in errors(sw2)]))

    sw2 = max(sigma2 - third(0.0), 0.0)
    for _ in range(2):
        if sw2 == 0.0:
            break
        sw2 = max(sw2 + sigma2 - third(sw2), 0.0)
    acc = 0.0
    for n in errors(sw2):
        e = forward_error(n, theta, names, info)[idx]
        acc += float(np.mean(e * e))
    return float(np.sqrt(acc / draws)), sw2
