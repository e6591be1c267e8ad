"""Force terms acting on the mover: cogging (detent), friction and external forces.

Every term is a frozen description. Cogging and friction terms are *resisting* forces:
the plant subtracts them, ``M x'' = kf u - B x' - sum(F_term) + F_ext``, which is the sign
convention of both papers (DCARC eq (1): ``M x'' = u - F``; PADOB eq (1): ``- F_det - F_fric``).
:class:`ExternalForce` is an applied force and is added.

Each term knows how to encode itself for the compiled plant kernel
(:mod:`linmotor.plant.kernel`) as a type code, a float parameter vector and a number of
internal states (LuGre has one bristle state).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import validate as V

# term type codes of the compiled kernel
HARMONIC, TABLE, SMOOTH_FRICTION, LUGRE, KARNOPP = 0, 1, 2, 3, 4
#: the force-term codes the compiled kernel has a branch for
FORCE_CODES = frozenset((HARMONIC, TABLE, SMOOTH_FRICTION, LUGRE, KARNOPP))


class ForceTerm:
    """Base class of resisting force terms."""

    n_states = 0

    def encode(self) -> tuple[int, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.n_states)


@dataclass(frozen=True)
class CoggingHarmonics(ForceTerm):
    """Cogging (detent) force as a harmonic series of the position.

    ``F(x) = sum_i A_i sin(2 pi h_i x / pitch + phi_i)``.

    Parameters
    ----------
    pitch : float
        Magnet pitch P [m] (the fundamental spatial period), > 0.
    amplitudes : sequence of float
        Amplitudes A_i [N], one per harmonic.
    phases : sequence of float, optional
        Phases phi_i [rad]; zeros by default.
    harmonics : sequence of int, optional
        Harmonic numbers h_i; 1, 2, ..., n by default.
    """

    pitch: float
    amplitudes: tuple
    phases: tuple | None = None
    harmonics: tuple | None = None

    def __post_init__(self):
        V.positive("pitch", self.pitch)
        amp = V.finite_array("amplitudes", self.amplitudes)
        n = amp.shape[0]
        if n == 0:
            raise ValueError("amplitudes = [] is invalid: accepted is at least one harmonic")
        ph = np.zeros(n) if self.phases is None else V.finite_array("phases", self.phases, length=n)
        if self.harmonics is None:
            hs = np.arange(1, n + 1)
        else:
            hs = np.asarray(self.harmonics)
            if hs.shape != (n,) or not all(float(h).is_integer() and h >= 1 for h in hs):
                raise ValueError(
                    f"harmonics = {self.harmonics!r} is invalid: accepted is {n} integers >= 1"
                )
            hs = hs.astype(int)
        object.__setattr__(self, "amplitudes", tuple(float(a) for a in amp))
        object.__setattr__(self, "phases", tuple(float(p) for p in ph))
        object.__setattr__(self, "harmonics", tuple(int(h) for h in hs))

    def force(self, x, v=None):
        """Force [N] at positions ``x`` (vectorized)."""
        x = np.asarray(x, dtype=float)
        w = 2 * np.pi / self.pitch
        return sum(a * np.sin(h * w * x + p) for a, p, h in zip(self.amplitudes, self.phases, self.harmonics))

    def encode(self):
        # kernel layout: [w, hmax, a_1, b_1, ..., a_hmax, b_hmax] with
        # A sin(hwx + phi) = a sin(hwx) + b cos(hwx), a = A cos phi, b = A sin phi;
        # the kernel generates sin/cos of h*w*x by angle addition from sin/cos of w*x.
        hmax = max(self.harmonics)
        ab = np.zeros((hmax, 2))
        for a, p, h in zip(self.amplitudes, self.phases, self.harmonics):
            ab[h - 1, 0] += a * np.cos(p)
            ab[h - 1, 1] += a * np.sin(p)
        return HARMONIC, np.concatenate(([2 * np.pi / self.pitch, hmax], ab.ravel()))


@dataclass(frozen=True)
class CoggingTable(ForceTerm):
    """Cogging force from a measured table, periodic in position and interpolated.

    Parameters
    ----------
    positions : sequence of float
        Strictly increasing positions [m] of the measurements.
    forces : sequence of float
        Measured force [N] at each position.
    period : float, optional
        Spatial period [m]; by default the table spans one period and its last point
        repeats the first (``positions[-1] - positions[0]``).
    method : {'cubic', 'linear'}
        Periodic cubic spline (smooth force, default) or linear interpolation.
    """

    positions: tuple
    forces: tuple
    period: float | None = None
    method: str = "cubic"

    def __post_init__(self):
        xp = V.finite_array("positions", self.positions)
        fp = V.finite_array("forces", self.forces, length=xp.shape[0])
        if xp.shape[0] < 3:
            raise ValueError(f"positions = {self.positions!r} is invalid: accepted is at least 3 points")
        if np.any(np.diff(xp) <= 0):
            i = int(np.argmax(np.diff(xp) <= 0))
            raise ValueError(
                f"positions = {self.positions!r} is invalid: accepted is strictly increasing "
                f"positions (positions[{i + 1}] = {xp[i + 1]!r} <= positions[{i}] = {xp[i]!r})"
            )
        V.choice("method", self.method, ("cubic", "linear"))
        if self.period is None:
            per = xp[-1] - xp[0]
            if not np.isclose(fp[-1], fp[0], rtol=1e-9, atol=1e-12 * max(1.0, np.max(np.abs(fp)))):
                raise ValueError(
                    f"forces = {self.forces!r} is invalid: without a period the table must span one "
                    f"period, so forces[-1] must equal forces[0] (got {fp[-1]!r} and {fp[0]!r})"
                )
            xs, fs = xp, fp.copy()
            fs[-1] = fs[0]
        else:
            per = V.positive("period", self.period)
            if xp[-1] - xp[0] >= per:
                raise ValueError(
                    f"period = {self.period!r} is invalid: accepted is a period longer than the "
                    f"table's span {xp[-1] - xp[0]!r} (give one period of points without repeating the first)"
                )
            xs, fs = np.append(xp, xp[0] + per), np.append(fp, fp[0])
        object.__setattr__(self, "positions", tuple(float(a) for a in xp))
        object.__setattr__(self, "forces", tuple(float(a) for a in fp))
        object.__setattr__(self, "_knots", (xs, fs, float(per)))

    def _coefficients(self) -> np.ndarray:
        """Per-interval polynomial coefficients c0..c3 in powers of (x - x_i)."""
        xs, fs, _ = self._knots
        if self.method == "cubic":
            from scipy.interpolate import CubicSpline

            c = CubicSpline(xs, fs, bc_type="periodic").c  # shape (4, n): c[0] * dx^3 ...
            return np.column_stack((c[3], c[2], c[1], c[0]))
        slope = np.diff(fs) / np.diff(xs)
        return np.column_stack((fs[:-1], slope, np.zeros_like(slope), np.zeros_like(slope)))

    def force(self, x, v=None):
        """Force [N] at positions ``x`` (vectorized)."""
        xs, _, per = self._knots
        x = np.asarray(x, dtype=float)
        xr = xs[0] + np.mod(x - xs[0], per)
        i = np.clip(np.searchsorted(xs, xr, side="right") - 1, 0, len(xs) - 2)
        c = self._coefficients()[i]
        d = xr - xs[i]
        return c[..., 0] + d * (c[..., 1] + d * (c[..., 2] + d * c[..., 3]))

    def encode(self):
        # kernel layout: [x0, period, n, knots(n+1), coeffs(n*4)]
        xs, _, per = self._knots
        n = len(xs) - 1
        return TABLE, np.concatenate(([xs[0], per, n], xs, self._coefficients().ravel()))


def _stribeck(v, fc, fs, vs, b):
    v = np.asarray(v, dtype=float)
    return fc + fs * np.exp(-((v / vs) ** 2)) + b * np.abs(v)


@dataclass(frozen=True)
class Friction(ForceTerm):
    """Static friction with the Stribeck form of the PADOB paper.

    ``F(v) = (fc + fs * exp(-(v/vs)^2) + b*|v|) * sgn(v)``. Pure Coulomb friction is
    ``Friction(fc=...)``.

    The discontinuous sign is treated in one of two documented ways:

    ``model='karnopp'`` (default)
        Karnopp stick-slip: for ``|v| > dv`` the force is the Stribeck form above. Inside
        the zero-velocity band ``|v| <= dv`` the mover sticks: friction balances the net
        applied force up to the break-away level ``fc + fs`` and, in addition, relaxes the
        residual band velocity to zero with time constant ``tau_stick`` (so a stuck mover
        does not creep). Keep ``dv`` below the slowest motion of interest.
    ``model='smooth'``
        ``sgn(v)`` replaced by ``tanh(v / v_eps)``: continuous, steep for small ``v_eps``.
        The viscous part ``b*|v|*sgn(v) = b*v`` is smooth already and is kept as ``b*v``
        (so the force is infinitely differentiable and RK4 keeps its fourth order).

    Parameters
    ----------
    fc : float
        Coulomb level [N], >= 0.
    fs : float
        Stribeck excess [N], >= 0 (break-away force is ``fc + fs``).
    vs : float
        Stribeck velocity [m/s], > 0.
    b : float
        Coefficient of the ``b*|v|*sgn(v)`` term [N/(m/s)], >= 0.
    model : {'karnopp', 'smooth'}
    dv : float
        Karnopp zero-velocity band [m/s], > 0.
    tau_stick : float
        Karnopp stick relaxation time constant [s], > 0.
    v_eps : float
        Smoothing velocity of the 'smooth' model [m/s], > 0.
    """

    fc: float
    fs: float = 0.0
    vs: float = 0.1
    b: float = 0.0
    model: str = "karnopp"
    dv: float = 1e-5
    tau_stick: float = 1e-4
    v_eps: float = 1e-4

    def __post_init__(self):
        V.nonnegative("fc", self.fc)
        V.nonnegative("fs", self.fs)
        V.positive("vs", self.vs)
        V.nonnegative("b", self.b)
        V.choice("model", self.model, ("karnopp", "smooth"))
        V.positive("dv", self.dv)
        V.positive("tau_stick", self.tau_stick)
        V.positive("v_eps", self.v_eps)

    def force(self, x, v):
        """Slip friction force [N] at velocities ``v`` (vectorized; sticking not modelled here)."""
        v = np.asarray(v, dtype=float)
        if self.model == "smooth":  # b |v| sgn(v) = b v needs no smoothing
            return _stribeck(v, self.fc, self.fs, self.vs, 0.0) * np.tanh(v / self.v_eps) + self.b * v
        return _stribeck(v, self.fc, self.fs, self.vs, self.b) * np.sign(v)

    def encode(self):
        if self.model == "smooth":
            return SMOOTH_FRICTION, np.array([self.fc, self.fs, self.vs, self.b, self.v_eps])
        return KARNOPP, np.array([self.fc, self.fs, self.vs, self.b, self.dv, self.tau_stick])


@dataclass(frozen=True)
class LuGre(ForceTerm):
    """LuGre dynamic friction (Canudas de Wit et al., 1995), bristle state integrated with the plant.

    ``z' = v - |v| z / g(v)``, ``g(v) = (fc + fs exp(-(v/vs)^2)) / sigma0``,
    ``F = sigma0 z + sigma1 z' + sigma2 v``.

    Parameters
    ----------
    sigma0 : float
        Bristle stiffness [N/m], > 0.
    sigma1 : float
        Bristle damping [N/(m/s)], >= 0.
    sigma2 : float
        Viscous coefficient [N/(m/s)], >= 0.
    fc, fs, vs : float
        Coulomb level [N] > 0, Stribeck excess [N] >= 0, Stribeck velocity [m/s] > 0.
    """

    sigma0: float
    sigma1: float
    sigma2: float
    fc: float
    fs: float = 0.0
    vs: float = 0.01
    n_states = 1

    def __post_init__(self):
        V.positive("sigma0", self.sigma0)
        V.nonnegative("sigma1", self.sigma1)
        V.nonnegative("sigma2", self.sigma2)
        V.positive("fc", self.fc)
        V.nonnegative("fs", self.fs)
        V.positive("vs", self.vs)

    def encode(self):
        return LUGRE, np.array([self.sigma0, self.sigma1, self.sigma2, self.fc, self.fs, self.vs])


@dataclass(frozen=True)
class SineStep:
    """``amplitude sin(2 pi frequency t + phase) + step (t >= step_time)`` [N], a picklable f(t)."""

    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    step: float = 0.0
    step_time: float = 0.0

    def __post_init__(self):
        for n in ("amplitude", "phase", "step", "step_time"):
            V.finite(n, getattr(self, n))
        V.nonnegative("frequency", self.frequency)

    def __call__(self, t):
        t = np.asarray(t, float)
        return self.amplitude * np.sin(2 * np.pi * self.frequency * t + self.phase) + self.step * (t >= self.step_time)


@dataclass(frozen=True)
class ExternalForce:
    """Applied external force [N] acting in +x: a constant bias plus a function of time.

    ``func`` takes an array of times [s] and returns the force [N] at each (vectorized);
    the engine samples it on its integration grid before the run.
    """

    bias: float = 0.0
    func: Callable | None = field(default=None, compare=False)

    def __post_init__(self):
        V.finite("bias", self.bias)
        if self.func is not None and not callable(self.func):
            raise ValueError(f"func = {self.func!r} is invalid: accepted is a callable f(t) or None")

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Force at times ``t`` (array); checks the function's output."""
        f = np.full(t.shape, float(self.bias))
        if self.func is not None:
            g = np.asarray(self.func(t), dtype=float)
            if g.shape != t.shape:
                g = np.broadcast_to(g, t.shape) if g.ndim == 0 else np.array([self.func(ti) for ti in t], float)
            if not np.all(np.isfinite(g)):
                i = int(np.argmax(~np.isfinite(g)))
                raise ValueError(
                    f"external force func returned {g[i]!r} at t = {t[i]!r} s: accepted is a finite force"
                )
            f = f + g
        return f

    @property
    def time_varying(self) -> bool:
        return self.func is not None
