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


@dataclass(frozen=True)
class Blended(Path):
    """Straight segments through ``points`` [m] with each inner corner replaced by the circular arc of
    ``radius`` [m] tangent to both its segments, run at constant ``speed`` [m/s] along the whole path
    with one speed-up from rest at ``accel`` [m/s^2] at its start and one slow-down to rest at its end
    (``corners = "blended"``). The tool's normal acceleration on an arc is speed^2 / radius.

    Rows from the arc length s(t): ``p' = s' t``, ``p'' = s'' t + s'^2 kappa n``,
    ``p''' = s''' t + 3 s' s'' kappa n - s'^3 kappa^2 t`` (t, n: unit tangent and left normal; kappa: the
    signed curvature, 0 on a segment). Its contour error is exact: the distance to the nearest segment
    or arc.
    """

    points: tuple
    speed: float
    accel: float
    radius: float
    _pieces: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
            raise ValueError(f"points = {self.points!r} is invalid: accepted is a list of at least 2 [x, y] pairs of "
                             "finite numbers [m]")
        V.positive("speed", self.speed)
        V.positive("accel", self.accel)
        V.positive("radius", self.radius)
        object.__setattr__(self, "points", tuple(tuple(p) for p in pts.tolist()))
        d = np.diff(pts, axis=0)
        lengths = np.hypot(d[:, 0], d[:, 1])
        if np.any(lengths <= 0.0):
            i = int(np.argmax(lengths <= 0.0))
            raise ValueError(f"points[{i + 1}] = {pts[i + 1].tolist()!r} is invalid: it repeats points[{i}]; "
                             "accepted are consecutive points that differ")
        u = d / lengths[:, None]
        # each inner corner: turn angle, tangent length R tan(turn / 2), turn sign
        cut = np.zeros(len(pts))
        turns = []
        for i in range(1, len(pts) - 1):
            cross = u[i - 1, 0] * u[i, 1] - u[i - 1, 1] * u[i, 0]
            ang = math.atan2(cross, float(u[i - 1] @ u[i]))
            if abs(abs(ang) - math.pi) < 1e-9:
                raise ValueError(f"points[{i}] = {pts[i].tolist()!r} is invalid: the path turns back on itself there; "
                                 "accepted is a corner of less than 180 degrees")
            cut[i] = self.radius * math.tan(abs(ang) / 2.0)
            turns.append(ang)
        pieces = []  # (kind, start point, unit tangent or centre, length, sign, start angle)
        for i in range(len(lengths)):
            a, b = cut[i], cut[i + 1]
            if a + b > lengths[i] + 1e-12:
                raise ValueError(f"radius = {self.radius!r} is invalid for points[{i}]..points[{i + 1}]: the arcs at "
                                 f"both ends need {a + b:.6g} m of a {lengths[i]:.6g} m segment; accepted is a smaller "
                                 "radius")
            p0 = pts[i] + a * u[i]
            if lengths[i] - a - b > 0.0:
                pieces.append(("line", p0, u[i], lengths[i] - a - b, 0.0, 0.0))
            if i + 1 < len(pts) - 1 and turns[i] != 0.0:
                ang = turns[i]
                g = 1.0 if ang > 0 else -1.0
                start = pts[i + 1] - b * u[i]
                n = np.array([-u[i, 1], u[i, 0]]) * g  # towards the centre
                c = start + self.radius * n
                phi0 = math.atan2(start[1] - c[1], start[0] - c[0])
                pieces.append(("arc", c, None, self.radius * abs(ang), g, phi0))
        s0 = np.concatenate(([0.0], np.cumsum([p[3] for p in pieces])))
        object.__setattr__(self, "_pieces", (tuple(pieces), s0))

    @property
    def length(self) -> float:
        return float(self._pieces[1][-1])

    @property
    def steady_from(self) -> float:
        return min(self.speed, math.sqrt(self.length * self.accel)) / self.accel

    @property
    def total(self) -> float:
        """Time to run the path [s]."""
        L, v, a = self.length, self.speed, self.accel
        return L / v + v / a if L >= v * v / a else 2.0 * math.sqrt(L / a)

    def _s(self, t):
        L, a = self.length, self.accel
        vp = min(self.speed, math.sqrt(L * a))
        t1, T = vp / a, self.total
        t = np.clip(as_times(t), 0.0, T)
        acc_ph, dec_ph = t < t1, t > T - t1
        s = np.where(acc_ph, 0.5 * a * t * t, np.where(dec_ph, L - 0.5 * a * (T - t) ** 2, 0.5 * vp * t1 + vp * (t - t1)))
        ds = np.where(acc_ph, a * t, np.where(dec_ph, a * (T - t), vp))
        dds = np.where(acc_ph, a, np.where(dec_ph, -a, 0.0))
        return np.clip(s, 0.0, L), ds, dds

    def _at(self, s):
        """Position, unit tangent, signed curvature at arc lengths s."""
        pieces, s0 = self._pieces
        j = np.clip(np.searchsorted(s0, s, side="right") - 1, 0, len(pieces) - 1)
        pos, tan, kap = np.zeros((len(s), 2)), np.zeros((len(s), 2)), np.zeros(len(s))
        for k, (kind, p0, u, length, g, phi0) in enumerate(pieces):
            m = j == k
            if not np.any(m):
                continue
            r = s[m] - s0[k]
            if kind == "line":
                pos[m] = p0 + r[:, None] * u
                tan[m] = u
            else:
                phi = phi0 + g * r / self.radius
                pos[m] = p0 + self.radius * np.column_stack((np.cos(phi), np.sin(phi)))
                tan[m] = g * np.column_stack((-np.sin(phi), np.cos(phi)))
                kap[m] = g / self.radius
        return pos, tan, kap

    def rows(self, t):
        s, ds, dds = self._s(t)
        pos, tan, kap = self._at(s)
        nrm = np.column_stack((-tan[:, 1], tan[:, 0]))
        vel = ds[:, None] * tan
        acc = dds[:, None] * tan + (ds * ds * kap)[:, None] * nrm
        jerk = (3.0 * ds * dds * kap)[:, None] * nrm - (ds ** 3 * kap * kap)[:, None] * tan
        rx = np.column_stack((pos[:, 0], vel[:, 0], acc[:, 0], jerk[:, 0]))
        ry = np.column_stack((pos[:, 1], vel[:, 1], acc[:, 1], jerk[:, 1]))
        return rx, ry

    def frame(self, t):
        _, tan, kap = self._at(self._s(t)[0])
        return tan, np.column_stack((-tan[:, 1], tan[:, 0])), kap

    def corner_points(self):
        """The middle of each blended corner's arc."""
        out = []
        for kind, c, _, length, g, phi0 in self._pieces[0]:
            if kind == "arc":
                phi = phi0 + g * 0.5 * length / self.radius
                out.append(c + self.radius * np.array([math.cos(phi), math.sin(phi)]))
        return np.array(out).reshape(-1, 2)

    def contour(self, x, y):
        p = np.column_stack((np.asarray(x, float), np.asarray(y, float)))
        best = np.full(len(p), np.inf)
        signed = np.zeros(len(p))
        near = np.zeros_like(p)
        for kind, p0, u, length, g, phi0 in self._pieces[0]:
            if kind == "line":
                w = p - p0
                s = np.clip(w @ u, 0.0, length)
                q = p0 + s[:, None] * u
                side = np.sign(u[0] * w[:, 1] - u[1] * w[:, 0])
            else:
                w = p - p0
                ang = np.arctan2(w[:, 1], w[:, 0])
                rel = np.mod(g * (ang - phi0), 2.0 * math.pi)  # along the arc from its start
                span = length / self.radius
                rel = np.where(rel <= span, rel, np.where(rel - span < 2.0 * math.pi - rel, span, 0.0))
                phi = phi0 + g * rel
                q = p0 + self.radius * np.column_stack((np.cos(phi), np.sin(phi)))
                side = g * np.sign(self.radius - np.hypot(w[:, 0], w[:, 1]))  # inside is left of a left turn
            d = np.hypot(*(p - q).T)
            take = d < best
            best = np.where(take, d, best)
            signed = np.where(take, np.where(side < 0, -d, d), signed)
            near[take] = q[take]
        return signed, near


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


def nearest_on_polyline(pts: np.ndarray, p: np.ndarray, closed: bool):
    """Signed distance (left of the direction pts run in positive) and nearest point of ``p`` on the
    polyline through ``pts``: the chords beside the four nearest vertices (a k-d tree, scipy)."""
    from scipy.spatial import cKDTree

    n = len(pts)
    nearest = cKDTree(pts).query(p, k=min(4, n))[1].reshape(len(p), -1)
    best = np.full(len(p), np.inf)
    signed = np.zeros(len(p))
    near = np.zeros_like(p)
    pairs = []
    for i in nearest.T:
        if closed:
            pairs += [((i - 1) % n, i), (i, (i + 1) % n)]
        else:
            pairs += [(np.maximum(i - 1, 0), np.maximum(i, 1)), (np.minimum(i, n - 2), np.minimum(i + 1, n - 1))]
    for j0, j1 in pairs:
        a, b = pts[j0], pts[j1]
        u = b - a
        ln = np.hypot(u[:, 0], u[:, 1])
        ok = ln > 0.0
        u = np.where(ok[:, None], u / np.where(ok, ln, 1.0)[:, None], 0.0)
        w = p - a
        s = np.clip(np.sum(w * u, axis=1), 0.0, ln)
        q = a + s[:, None] * u
        d = np.hypot(*(p - q).T)
        side = np.sign(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])
        take = d < best
        best = np.where(take, d, best)
        signed = np.where(take, np.where(side < 0, -d, d), signed)
        near[take] = q[take]
    return signed, near


@dataclass(frozen=True)
class TablePath(Path):
    """A path from a CSV table with the header ``t, x, y`` [s, m, m]: each coordinate the quintic
    interpolating spline of its column (scipy's ``make_interp_spline``, k = 5: continuous jerk), its
    derivatives the spline's; after the last row the tool rests at the last point (the table must
    end at rest: its speed there below 0.1 % of its peak). Its contour error is the distance to the
    nearest point of the spline curve sampled at 32 points per row interval (at most 2^18 points),
    refined on the chords beside the four nearest samples."""

    file: str
    _spl: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self):
        from scipy.interpolate import make_interp_spline

        from ..files import read_text

        text = read_text(self.file, "a CSV table of t, x, y", 256 * 1024**2)
        lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
        head = [h.strip() for h in lines[0].split(",")] if lines else []
        if head != ["t", "x", "y"]:
            raise ValueError(f"file = {self.file!r}: header {head!r} is invalid: accepted is t, x, y")
        try:
            data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
        except ValueError as exc:
            raise ValueError(f"file = {self.file!r}: {exc}: accepted are rows of three numbers") from None
        if data.ndim != 2 or data.shape[0] < 6 or data.shape[1] != 3 or not np.all(np.isfinite(data)):
            raise ValueError(f"file = {self.file!r}: {len(data)} rows are invalid: accepted are at least 6 rows of "
                             "three finite numbers")
        t = data[:, 0]
        if t[0] != 0.0 or np.any(np.diff(t) <= 0.0):
            raise ValueError(f"file = {self.file!r}: t is invalid: accepted is t starting at 0 and increasing")
        sx, sy = make_interp_spline(t, data[:, 1], k=5), make_interp_spline(t, data[:, 2], k=5)
        tt = np.linspace(0.0, t[-1], min(32 * (len(t) - 1) + 1, 1 << 18))
        vx, vy = sx(tt, 1), sy(tt, 1)
        peak = float(np.max(np.hypot(vx, vy))) or 1.0
        if math.hypot(vx[-1], vy[-1]) > 1e-3 * peak:
            raise ValueError(f"file = {self.file!r}: its last row is invalid: the path ends at "
                             f"{math.hypot(vx[-1], vy[-1]):.4g} m/s; accepted is a table that ends at rest")
        object.__setattr__(self, "_spl", (sx, sy, float(t[-1]), np.column_stack((sx(tt), sy(tt))),
                                          np.column_stack((vx, vy))))

    @property
    def end(self) -> float:
        return self._spl[2]

    def rows(self, t):
        sx, sy, end = self._spl[:3]
        t = np.minimum(as_times(t), end)
        rest = as_times(t) >= end
        out = []
        for s in (sx, sy):
            r = np.column_stack([s(t, j) for j in range(4)])
            r[rest, 1:] = 0.0
            out.append(r)
        return out[0], out[1]

    def frame(self, t):
        sx, sy, end, pts, vel = self._spl
        tt = np.minimum(as_times(t), end)
        dx, dy, ddx, ddy = sx(tt, 1), sy(tt, 1), sx(tt, 2), sy(tt, 2)
        nv = np.hypot(dx, dy)
        slow = nv <= 1e-9
        # at rest: the direction the path leaves or reaches this point in
        i = np.clip(np.searchsorted(np.linspace(0.0, end, len(pts)), tt), 1, len(pts) - 1)
        chord = pts[i] - pts[i - 1]
        dx, dy = np.where(slow, chord[:, 0], dx), np.where(slow, chord[:, 1], dy)
        nv2 = np.hypot(dx, dy)
        nv2 = np.where(nv2 > 0.0, nv2, 1.0)
        tan = np.column_stack((dx / nv2, dy / nv2))
        kappa = np.where(slow, 0.0, (dx * ddy - dy * ddx) / np.where(slow, 1.0, nv) ** 3)
        return tan, np.column_stack((-tan[:, 1], tan[:, 0])), kappa

    def contour(self, x, y):
        p = np.column_stack((np.asarray(x, float), np.asarray(y, float)))
        return nearest_on_polyline(self._spl[3], p, closed=False)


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
