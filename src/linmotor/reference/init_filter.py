"""Trajectory-initialization filter of the DCARC paper, eq. (23).

``y_d''' + b1 y_d'' + b2 y_d' + b3 y_d = y_r''' + b1 y_r'' + b2 y_r' + b3 y_r`` with
``y_d(0), y_d'(0), y_d''(0)`` set to the plant's initial state. The error
``eps = y_d - y_r`` obeys the homogeneous ODE ``eps''' + b1 eps'' + b2 eps' + b3 eps = 0``,
so ``y_d = y_r + eps`` with ``eps`` the free response ``exp(A t) eps(0)`` of the companion
matrix ``A``; it is evaluated exactly (to rounding) by a matrix exponential.

On a uniform time grid ``t_k = t_0 + k h`` (the engine's sample times) the exponentials
factor: with ``k = j B + i``, ``exp(A t_k) = exp(A (t_0 + j B h)) exp(A i h)``, so about
``2 sqrt(n)`` matrix exponentials and one 3x3 product per time replace ``n`` exponentials
(the same values to rounding: one extra matrix product per time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from linmotor import validate
from linmotor.components import register, spec
from linmotor.reference.base import Reference, Window, as_times

_CHUNK = 1 << 15  # times per batched matrix exponential
_TAYLOR_ORDER = 16  # ||B|| <= 1/2 after scaling: truncation 0.5^17/17! ~ 2e-20


def expm_times(a: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``exp(a * tau_i)`` for every ``tau_i >= 0``: an ``(n, m, m)`` array.

    Batched scaling and squaring: ``a`` is first balanced by an exact power-of-two
    diagonal similarity, then each ``a tau_i`` is scaled by ``2**-s_i`` to 1-norm
    <= 1/2, exponentiated by a Taylor polynomial of order 16 (Horner form) and squared
    ``s_i`` times. Valid for any ``a`` (no eigendecomposition, so defective matrices such
    as a triple pole are fine).
    """
    m = a.shape[0]
    import scipy.linalg  # imported here: it is slow to import and only a run needs it

    a, (scale, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    norm = np.abs(a).sum(axis=0).max()
    scaled = np.maximum(norm * tau, 0.5)
    s = np.maximum(np.ceil(np.log2(scaled / 0.5)), 0.0).astype(int)
    order = np.argsort(s, kind="stable")
    s_sorted = s[order]
    b = (tau[order] / 2.0 ** s_sorted)[:, None, None] * a
    eye = np.eye(m)
    e = eye + b / _TAYLOR_ORDER
    for k in range(_TAYLOR_ORDER - 1, 0, -1):
        e = eye + (b @ e) / k
    for k in range(int(s_sorted.max(initial=0))):
        i0 = np.searchsorted(s_sorted, k, side="right")  # rows still to be squared
        e[i0:] = e[i0:] @ e[i0:]
    out = np.empty_like(e)
    out[order] = e * scale[:, None] / scale[None, :]  # undo the balancing a -> S^-1 a S
    return out


def _uniform_step(t: np.ndarray) -> float | None:
    """The step ``h`` if ``t`` is ``t_0 + k h`` to within a few ulps of ``max |t|``, else None."""
    n = t.size
    if n < 64:
        return None
    h = (t[-1] - t[0]) / (n - 1)
    if not h > 0.0:
        return None
    tol = 8.0 * np.finfo(float).eps * max(abs(float(t[0])), abs(float(t[-1])))
    if np.max(np.abs(t - (t[0] + np.arange(n) * h))) > tol:
        return None
    return float(h)


def free_response(a: np.ndarray, t: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """``exp(a t_i) x0`` for every ``t_i >= 0``: an ``(n, m)`` array.

    A uniform grid is factored into ``exp(a (t_0 + j B h)) (exp(a i h) x0)`` with
    ``B = ceil(sqrt(n))``; any other set of times gets one exponential each.
    """
    h = _uniform_step(t)
    if h is None:
        out = np.empty((t.size, a.shape[0]))
        for i in range(0, t.size, _CHUNK):  # bounded memory for long time grids
            out[i : i + _CHUNK] = expm_times(a, t[i : i + _CHUNK]) @ x0
        return out
    n = t.size
    nb = int(math.ceil(math.sqrt(n)))
    nj = -(-n // nb)
    fine = expm_times(a, np.arange(nb) * h) @ x0                     # (B, m): exp(a i h) x0
    coarse = expm_times(a, t[0] + np.arange(nj) * (nb * h))          # (J, m, m)
    return (coarse @ fine.T).transpose(0, 2, 1).reshape(nj * nb, a.shape[0])[:n]


def _optional_finite(name: str, value):
    return None if value is None else validate.finite(name, value)


def _init_filter(inner, beta):
    if len(beta) != 3:
        raise ValueError(f"beta = {list(beta)!r} is invalid: accepted is 3 numbers")
    return InitializationFilter(inner, beta=tuple(beta))


@register("init_filter", "init_filter", factory=_init_filter)
@dataclass(frozen=True)
class InitializationFilter(Reference):
    """Third-order trajectory-initialization filter around an inner reference.

    Parameters
    ----------
    inner : Reference
        The actual reference ``y_r``.
    beta : tuple of 3 floats, optional
        ``(b1, b2, b3)`` of ``s^3 + b1 s^2 + b2 s + b3`` [1/s, 1/s^2, 1/s^3]; must be
        Hurwitz (``b1 > 0``, ``b3 > 0``, ``b1 b2 > b3``). Default ``(150, 7500, 125000)``
        (DCARC paper: triple pole at -50 rad/s).
    y0, v0, a0 : float or None, optional
        Initial position [m], velocity [m/s], acceleration [m/s^2] of ``y_d``, normally
        the plant's (see :meth:`start_from`). ``None`` means "start on the reference"
        for that component (zero initial error).

    Notes
    -----
    ``y_d = y_r + eps`` exactly, ``eps`` being the free response of eq. (23)'s error
    dynamics; the jerk is ``y_r''' - b1 eps'' - b2 eps' - b3 eps``. If ``y_r`` has
    acceleration jumps (trapezoidal moves) this is the distributional solution of (23):
    ``y_d''`` jumps with ``y_r''``. Times must be >= 0 (the filter starts at t = 0).
    """

    inner: Reference = field(metadata=spec(scenario=False))
    # the bound keeps the Hurwitz test b1 b2 > b3 from overflowing (poles up to ~1e5 rad/s give
    # coefficients up to ~1e15)
    beta: tuple = field(default=(150.0, 7500.0, 125000.0),
                        metadata=spec(item=float, item_limit={"gt": 0.0, "le": 1e15}))
    y0: float | None = field(default=None, metadata=spec("m", scenario=False))
    v0: float | None = field(default=None, metadata=spec("m/s", scenario=False))
    a0: float | None = field(default=None, metadata=spec("m/s^2", scenario=False))

    def __post_init__(self):
        if not isinstance(self.inner, Reference):
            raise ValueError(f"inner = {self.inner!r} is invalid: accepted is a Reference")
        b = tuple(float(x) for x in validate.finite_array("beta", self.beta, length=3))
        if not (b[0] > 0.0 and b[2] > 0.0 and b[0] * b[1] > b[2]):
            raise ValueError(
                f"beta = {self.beta!r} is invalid: accepted is a Hurwitz (b1, b2, b3) with "
                "b1 > 0, b3 > 0 and b1*b2 > b3"
            )
        object.__setattr__(self, "beta", b)
        for name in ("y0", "v0", "a0"):
            object.__setattr__(self, name, _optional_finite(name, getattr(self, name)))

    # -- delegation -------------------------------------------------------------------
    @property
    def period(self) -> float | None:
        """The inner reference's period."""
        return self.inner.period

    @property
    def repeat_period(self) -> float | None:
        """The inner reference's repeat period."""
        return self.inner.repeat_period

    def repeat_travel(self) -> float | None:
        """The inner reference's travel per repetition (the filter's transient has died out)."""
        return self.inner.repeat_travel()

    def windows(self, duration: float) -> list[Window]:
        """The inner reference's windows."""
        return self.inner.windows(duration)

    def final_window(self, duration: float) -> tuple[float, float]:
        """The inner reference's final window."""
        return self.inner.final_window(duration)

    # -- filter -----------------------------------------------------------------------
    def start_from(self, x0: float, v0: float, a0: float = 0.0) -> "InitializationFilter":
        """Return a copy with ``y0``, ``v0``, ``a0`` set from the plant state where None."""
        fill = {"y0": x0, "v0": v0, "a0": a0}
        fill = {k: validate.finite(k, v) for k, v in fill.items() if getattr(self, k) is None}
        return replace(self, **fill)

    def _inner(self, t: np.ndarray) -> np.ndarray:
        """The inner reference at times ``t``: an (n, 4) array, else a ValueError naming it."""
        from linmotor.components import describe

        from .base import rows

        return rows(self.inner, t, describe("reference", self.inner))

    def initial_error(self) -> np.ndarray:
        """``eps(0) = (y0, v0, a0) - (y_r, y_r', y_r'')(0)``, 0 for components left None."""
        r0 = self._inner(np.zeros(1))[0, :3]
        given = (self.y0, self.v0, self.a0)
        return np.array([0.0 if g is None else g - r for g, r in zip(given, r0)])

    def companion(self) -> np.ndarray:
        """Companion matrix ``A`` of the error dynamics, state ``[eps, eps', eps'']``."""
        b1, b2, b3 = self.beta
        return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-b3, -b2, -b1]])

    def error(self, t) -> np.ndarray:
        """``(n, 4)`` array of ``eps = y_d - y_r`` and its first three derivatives."""
        t = as_times(t)
        if np.any(t < 0.0):
            raise ValueError(f"t = {float(t.min())!r} is invalid: accepted is times >= 0")
        b1, b2, b3 = self.beta
        e0 = self.initial_error()
        out = np.zeros((t.size, 4))
        if not np.any(e0):
            return out
        out[:, :3] = free_response(self.companion(), t, e0)
        out[:, 3] = -(b3 * out[:, 0] + b2 * out[:, 1] + b1 * out[:, 2])
        return out

    def evaluate(self, t) -> np.ndarray:
        """Return an ``(n, 4)`` array: position, velocity, acceleration, jerk of ``y_d``."""
        t = as_times(t)
        err = self.error(t)
        return self._inner(t) + err
