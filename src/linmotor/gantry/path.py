"""Two-dimensional paths of a gantry: the desired tool position (x, y) over time, each coordinate
with its analytic derivatives, and the exact contour error of a measured position.

A path gives, for an array of times, the rows ``[p, p', p'', p''']`` of each axis
(:meth:`Path.rows`), the local frame of the desired point (unit tangent, left normal, signed
curvature: :meth:`Path.frame`) and, for measured positions, the contour error: the signed normal
distance to the path (positive to the left of the direction of travel) with the nearest point of
the path (:meth:`Path.contour`). Both paths here are exact: a circle's distance is
``r - |p - c|`` (counter-clockwise; the sign flips clockwise), a polyline's the distance to its
nearest segment.

:class:`PathAxis` is one coordinate of a path as a one-axis :class:`~linmotor.reference.base.Reference`,
so the initialization filter and the engine's checks apply to each axis unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from ..bounds import LENGTH, SPEED
from ..reference.base import Reference, Window, as_times

AXES = ("X", "Y")


def _ramp(t: np.ndarray, speed: float, accel: float | None):
    """Arc length s(t) and its derivatives of a start from rest at constant ``accel`` up to ``speed``
    (``accel`` None: at ``speed`` from t = 0)."""
    z = np.zeros_like(t)
    if accel is None:
        return speed * t, np.full_like(t, speed), z, z
    t1 = speed / accel
    on = t < t1
    s = np.where(on, 0.5 * accel * t * t, 0.5 * speed * t1 + speed * (t - t1))
    ds = np.where(on, accel * t, speed)
    dds = np.where(on, accel, 0.0)
    return s, ds, dds, z


class Path:
    """Base class of the 2-D paths."""

    #: time of one lap [s] once at speed (None: the path is traversed once)
    lap: float | None = None
    #: when the path is at its constant speed [s] (a start ramp ends there)
    steady_from: float = 0.0

    def rows(self, t) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        """The ``(n, 4)`` rows of X and of Y: position, velocity, acceleration, jerk."""
        raise NotImplementedError

    def frame(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        """Unit tangent ``(n, 2)``, left normal ``(n, 2)`` and signed curvature ``(n,)`` [1/m] of the
        path at the desired point of each time."""
        raise NotImplementedError

    def contour(self, x, y) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        """Signed contour error ``(n,)`` [m] (left of the direction of travel positive) and the
        nearest point of the path ``(n, 2)`` for measured positions ``x``, ``y``."""
        raise NotImplementedError

    def corner_points(self) -> np.ndarray:
        """The sharp corners ``(m, 2)`` of the path (none for a smooth path)."""
        return np.zeros((0, 2))

    def start(self) -> tuple[float, float]:
        rx, ry = self.rows(np.zeros(1))
        return float(rx[0, 0]), float(ry[0, 0])

    def axis(self, i: int) -> "PathAxis":
        return PathAxis(self, i)


@dataclass(frozen=True)
class Circle(Path):
    """A circle of ``radius`` [m] about ``center`` [m], started at ``start_angle`` [rad] and run at
    ``speed`` [m/s] counter-clockwise (``direction = "ccw"``) or clockwise; with ``accel`` [m/s^2]
    the tool starts from rest on the circle and speeds up along it at constant tangential
    acceleration (so the desired point never leaves the circle), without it it is at ``speed`` from
    t = 0.

    ``theta(t) = start_angle + sigma s(t)/radius`` (sigma = +1 ccw, -1 cw), ``x = cx + r cos theta``,
    ``y = cy + r sin theta``; every derivative analytic.
    """

    radius: float
    speed: float
    center: tuple = (0.0, 0.0)
    start_angle: float = 0.0
    direction: str = "ccw"
    accel: float | None = None

    def __post_init__(self):
        V.positive("radius", self.radius)
        if self.radius > LENGTH:
            raise ValueError(f"radius = {self.radius!r} is invalid: accepted is a length <= {LENGTH:g} m")
        V.positive("speed", self.speed)
        if self.speed > SPEED:
            raise ValueError(f"speed = {self.speed!r} is invalid: accepted is a speed <= {SPEED:g} m/s")
        c = tuple(float(v) for v in V.finite_array("center", self.center, length=2))
        object.__setattr__(self, "center", c)
        V.finite("start_angle", self.start_angle)
        V.choice("direction", self.direction, ("ccw", "cw"))
        if self.accel is not None:
            V.positive("accel", self.accel)

    @property
    def sigma(self) -> float:
        return 1.0 if self.direction == "ccw" else -1.0

    @property
    def lap(self) -> float:
        return 2.0 * math.pi * self.radius / self.speed

    @property
    def steady_from(self) -> float:
        return 0.0 if self.accel is None else self.speed / self.accel

    def _angle(self, t):
        s, ds, dds, d3s = _ramp(as_times(t), self.speed, self.accel)
        k = self.sigma / self.radius
        return self.start_angle + k * s, k * ds, k * dds, k * d3s

    def rows(self, t):
        th, w, a, j = self._angle(t)
        r = self.radius
        c, s = np.cos(th), np.sin(th)
        rx = np.column_stack((self.center[0] + r * c, -r * s * w, -r * c * w * w - r * s * a,
                              r * s * w ** 3 - 3.0 * r * c * w * a - r * s * j))
        ry = np.column_stack((self.center[1] + r * s, r * c * w, -r * s * w * w + r * c * a,
                              -r * c * w ** 3 - 3.0 * r * s * w * a + r * c * j))
        return rx, ry

    def frame(self, t):
        th = self._angle(t)[0]
        g = self.sigma
        tan = np.column_stack((-g * np.sin(th), g * np.cos(th)))
        nrm = np.column_stack((-tan[:, 1], tan[:, 0]))
        return tan, nrm, np.full(th.shape, g / self.radius)

    def contour(self, x, y):
        dx, dy = np.asarray(x, float) - self.center[0], np.asarray(y, float) - self.center[1]
        d = np.hypot(dx, dy)
        safe = np.where(d > 0.0, d, 1.0)
        ux, uy = np.where(d > 0.0, dx / safe, 1.0), np.where(d > 0.0, dy / safe, 0.0)
        near = np.column_stack((self.center[0] + self.radius * ux, self.center[1] + self.radius * uy))
        return self.sigma * (self.radius - d), near


@dataclass(frozen=True)
class Polyline(Path):
    """Straight segments through ``points`` [m] (a closed path repeats its first point last), each
    run from rest to rest: speed up at ``accel`` [m/s^2] to ``speed`` [m/s], coast, slow down at
    ``accel`` to stop on the next point (a triangular profile where a segment is too short).
    ``corners = "sharp"``: the path keeps its corners and the tool stops at each (exact stop);
    ``laps`` times round a closed path, then it holds its last point.
    """

    points: tuple
    speed: float
    accel: float
    corners: str = "sharp"
    laps: int = 1
    _seg: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
            raise ValueError(f"points = {self.points!r} is invalid: accepted is a list of at least 2 [x, y] pairs of "
                             "finite numbers [m]")
        lengths = np.hypot(*np.diff(pts, axis=0).T)
        if np.any(lengths <= 0.0):
            i = int(np.argmax(lengths <= 0.0))
            raise ValueError(f"points[{i + 1}] = {pts[i + 1].tolist()!r} is invalid: it repeats points[{i}]; "
                             "accepted are consecutive points that differ")
        object.__setattr__(self, "points", tuple(tuple(p) for p in pts.tolist()))
        V.positive("speed", self.speed)
        V.positive("accel", self.accel)
        V.choice("corners", self.corners, ("sharp",))
        V.integer("laps", self.laps, minimum=1)
        closed = bool(np.all(pts[0] == pts[-1]))
        if self.laps > 1 and not closed:
            raise ValueError(f"laps = {self.laps!r} is invalid for an open path: accepted is 1, or a closed path "
                             "(last point = first point)")
        v, a = self.speed, self.accel
        dur = np.where(lengths >= v * v / a, lengths / v + v / a, 2.0 * np.sqrt(lengths / a))
        starts = np.concatenate(([0.0], np.cumsum(dur)))
        object.__setattr__(self, "_seg", (pts, lengths, dur, starts))

    @property
    def lap(self) -> float | None:
        return float(self._seg[3][-1]) if self.laps > 1 else None

    @property
    def total(self) -> float:
        """Time to run the whole path, every lap [s]."""
        return float(self._seg[3][-1]) * self.laps

    def _along(self, t):
        """Segment index, arc length along it and its derivatives at each time."""
        pts, lengths, dur, starts = self._seg
        lap_t = starts[-1]
        t = as_times(t)
        done = t >= lap_t * self.laps
        tl = np.where(done, lap_t, np.mod(np.minimum(t, lap_t * self.laps), lap_t))
        tl = np.where(done, lap_t, tl)
        i = np.clip(np.searchsorted(starts, tl, side="right") - 1, 0, len(lengths) - 1)
        tau = tl - starts[i]
        L, D = lengths[i], dur[i]
        a = self.accel
        vp = np.minimum(self.speed, np.sqrt(L * a))   # peak speed of the segment
        t1 = vp / a
        acc_ph, dec_ph = tau < t1, tau > D - t1
        s = np.where(acc_ph, 0.5 * a * tau ** 2, np.where(dec_ph, L - 0.5 * a * (D - tau) ** 2,
                                                           0.5 * vp * t1 + vp * (tau - t1)))
        ds = np.where(acc_ph, a * tau, np.where(dec_ph, a * (D - tau), vp))
        dds = np.where(acc_ph, a, np.where(dec_ph, -a, 0.0))
        s = np.where(done, L, s)
        ds = np.where(done, 0.0, ds)
        dds = np.where(done, 0.0, dds)
        return i, s, ds, dds

    def _unit(self, i):
        pts, lengths = self._seg[0], self._seg[1]
        d = pts[i + 1] - pts[i]
        return d / lengths[i][:, None]

    def rows(self, t):
        i, s, ds, dds = self._along(t)
        u = self._unit(i)
        p0 = self._seg[0][i]
        z = np.zeros_like(s)
        rx = np.column_stack((p0[:, 0] + s * u[:, 0], ds * u[:, 0], dds * u[:, 0], z))
        ry = np.column_stack((p0[:, 1] + s * u[:, 1], ds * u[:, 1], dds * u[:, 1], z))
        return rx, ry

    def frame(self, t):
        i = self._along(t)[0]
        u = self._unit(i)
        return u, np.column_stack((-u[:, 1], u[:, 0])), np.zeros(len(i))

    def contour(self, x, y):
        pts, lengths = self._seg[0], self._seg[1]
        p = np.column_stack((np.asarray(x, float), np.asarray(y, float)))
        best = np.full(len(p), np.inf)
        signed = np.zeros(len(p))
        near = np.zeros_like(p)
        for j in range(len(lengths)):
            a, u = pts[j], (pts[j + 1] - pts[j]) / lengths[j]
            w = p - a
            s = np.clip(w @ u, 0.0, lengths[j])
            q = a + s[:, None] * u
            d = np.hypot(*(p - q).T)
            side = np.sign(u[0] * w[:, 1] - u[1] * w[:, 0])
            take = d < best
            best = np.where(take, d, best)
            signed = np.where(take, np.where(side < 0, -d, d), signed)
            near[take] = q[take]
        return signed, near

    def corner_points(self):
        pts = self._seg[0]
        closed = bool(np.all(pts[0] == pts[-1]))
        inner = pts[1:-1]
        return np.vstack((inner, pts[:1])) if closed else inner


class Parametric(Path):
    """A smooth closed curve r(theta), theta in [0, 2 pi), run at the constant angular rate that gives
    the mean ``speed`` over a lap (``omega = 2 pi speed / perimeter``), optionally from rest with the
    start ramp ``accel`` (theta speeds up at ``omega accel / speed``); ``direction`` ``"ccw"`` runs theta
    up, ``"cw"`` down. Subclasses give :meth:`curve`: r and its first three theta-derivatives.

    Its contour error is the distance to the nearest point of the curve sampled at
    :data:`SAMPLES` points per lap, refined by projection on the chords beside the four nearest samples (the
    chord's sagitta kappa h^2 / 8 is below 1e-11 m at the sizes here).
    """

    SAMPLES = 1 << 16

    def curve(self, th):  # pragma: no cover - abstract
        """(x and its theta-derivatives 1 to 3) and (y and its): two tuples of arrays."""
        raise NotImplementedError

    def _check(self):
        object.__setattr__(self, "center", tuple(float(v) for v in V.finite_array("center", self.center, length=2)))
        V.positive("speed", self.speed)
        if self.speed > SPEED:
            raise ValueError(f"speed = {self.speed!r} is invalid: accepted is a speed <= {SPEED:g} m/s")
        V.choice("direction", self.direction, ("ccw", "cw"))
        V.finite("start_angle", self.start_angle)
        if self.accel is not None:
            V.positive("accel", self.accel)

    @property
    def sigma(self) -> float:
        return 1.0 if self.direction == "ccw" else -1.0

    @property
    def perimeter(self) -> float:
        th = np.linspace(0.0, 2.0 * math.pi, self.SAMPLES + 1)
        (x, _, _, _), (y, _, _, _) = self.curve(th)
        return float(np.sum(np.hypot(np.diff(x), np.diff(y))))

    @property
    def lap(self) -> float:
        return self.perimeter / self.speed

    @property
    def steady_from(self) -> float:
        return 0.0 if self.accel is None else self.speed / self.accel

    def _angle(self, t):
        w = 2.0 * math.pi / self.lap
        a = None if self.accel is None else w * self.accel / self.speed
        s, ds, dds, d3s = _ramp(as_times(t), w, a)
        g = self.sigma
        return self.start_angle + g * s, g * ds, g * dds, g * d3s

    def rows(self, t):
        th, w, a, j = self._angle(t)
        out = []
        for c, c1, c2, c3 in self.curve(th):
            out.append(np.column_stack((c, c1 * w, c2 * w * w + c1 * a, c3 * w ** 3 + 3.0 * c2 * w * a + c1 * j)))
        return out[0], out[1]

    def frame(self, t):
        th = self._angle(t)[0]
        (_, dx, ddx, _), (_, dy, ddy, _) = self.curve(th)
        g = self.sigma
        nv = np.hypot(dx, dy)
        tan = np.column_stack((g * dx / nv, g * dy / nv))
        return tan, np.column_stack((-tan[:, 1], tan[:, 0])), g * (dx * ddy - dy * ddx) / nv ** 3

    def contour(self, x, y):
        from scipy.spatial import cKDTree

        n = self.SAMPLES
        th = np.arange(n) * (2.0 * math.pi / n)
        (cx, _, _, _), (cy, _, _, _) = self.curve(th)
        pts = np.column_stack((cx, cy))
        p = np.column_stack((np.asarray(x, float), np.asarray(y, float)))
        nearest = cKDTree(pts).query(p, k=4)[1]  # four: where the curve crosses itself, both branches
        best = np.full(len(p), np.inf)
        signed = np.zeros(len(p))
        near = np.zeros_like(p)
        g = self.sigma
        for j0, j1 in [((i - 1) % n, i) for i in nearest.T] + [(i, (i + 1) % n) for i in nearest.T]:
            a, b = pts[j0], pts[j1]
            u = b - a
            ln = np.hypot(u[:, 0], u[:, 1])
            u = u / ln[:, None]
            w = p - a
            s = np.clip(np.sum(w * u, axis=1), 0.0, ln)
            q = a + s[:, None] * u
            d = np.hypot(*(p - q).T)
            side = g * np.sign(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])  # theta runs up from a to b
            take = d < best
            best = np.where(take, d, best)
            signed = np.where(take, np.where(side < 0, -d, d), signed)
            near[take] = q[take]
        return signed, near


@dataclass(frozen=True)
class Ellipse(Parametric):
    """An ellipse of semi-axes ``a`` (along x) and ``b`` (along y) [m] about ``center``:
    ``x = cx + a cos theta``, ``y = cy + b sin theta``."""

    a: float
    b: float
    speed: float
    center: tuple = (0.0, 0.0)
    start_angle: float = 0.0
    direction: str = "ccw"
    accel: float | None = None

    def __post_init__(self):
        V.positive("a", self.a)
        V.positive("b", self.b)
        self._check()

    def curve(self, th):
        c, s = np.cos(th), np.sin(th)
        a, b = self.a, self.b
        return ((self.center[0] + a * c, -a * s, -a * c, a * s), (self.center[1] + b * s, b * c, -b * s, -b * c))


@dataclass(frozen=True)
class Figure8(Parametric):
    """A figure-eight (lemniscate of Gerono) of half-width ``a`` [m] about ``center``:
    ``x = cx + a sin theta``, ``y = cy + (a/2) sin 2 theta`` (it crosses itself at the centre)."""

    a: float
    speed: float
    center: tuple = (0.0, 0.0)
    start_angle: float = 0.0
    direction: str = "ccw"
    accel: float | None = None

    def __post_init__(self):
        V.positive("a", self.a)
        self._check()

    def curve(self, th):
        s, c = np.sin(th), np.cos(th)
        s2, c2 = np.sin(2 * th), np.cos(2 * th)
        a = self.a
        return ((self.center[0] + a * s, a * c, -a * s, -a * c),
                (self.center[1] + 0.5 * a * s2, a * c2, -2.0 * a * s2, -4.0 * a * c2))


@dataclass(frozen=True, eq=False)
class PathAxis(Reference):
    """Coordinate ``index`` (0: X, 1: Y) of a 2-D path as a one-axis reference."""

    path: Path
    index: int

    def __post_init__(self):
        if not isinstance(self.path, Path):
            raise ValueError(f"path = {self.path!r} is invalid: accepted is a gantry Path")
        if self.index not in (0, 1) or isinstance(self.index, bool):
            raise ValueError(f"index = {self.index!r} is invalid: accepted is 0 (X) or 1 (Y)")

    @property
    def period(self) -> float | None:
        return self.path.lap if self.path.steady_from == 0.0 else None

    def evaluate(self, t) -> np.ndarray:
        return self.path.rows(as_times(t))[self.index]

    def windows(self, duration: float) -> list[Window]:
        t0 = self.path.steady_from
        return [Window("constant_speed", t0, duration)] if 0.0 < t0 < duration else []
