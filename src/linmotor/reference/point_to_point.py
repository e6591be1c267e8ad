"""Back-and-forth point-to-point moves: trapezoidal or jerk-limited (S-curve) profiles.

One *move* is a rest-to-rest motion over ``|distance|``. The profile is a table of
segments, each a cubic ``p0 + v0 dt + a0 dt^2/2 + j dt^3/6`` on ``[t_k, t_{k+1})``;
evaluation is a single :func:`numpy.searchsorted` plus a vectorized polynomial.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from linmotor import validate
from linmotor.bounds import ACCEL, LENGTH_LIMIT, MAX_MOVE_TIME, MAX_REPEATS, SPEED
from linmotor.components import register, spec
from linmotor.reference.base import Reference, Window, as_times


def _nonzero(name: str, value) -> float:
    v = validate.finite(name, value)
    if v == 0.0:
        raise ValueError(f"{name} = {value!r} is invalid: accepted is a finite number != 0")
    return v


def _trapezoid(d: float, v: float, a: float):
    """Durations, start accelerations and jerks of a trapezoidal move over ``d > 0``."""
    if d >= v * v / a:  # cruises at v
        ta, tv = v / a, d / v - v / a
    else:  # triangular: peak velocity sqrt(d a) < v
        ta, tv = math.sqrt(d / a), 0.0
    return [ta, tv, ta], [a, 0.0, -a], [0.0, 0.0, 0.0]


def _scurve(d: float, v: float, a: float, j: float):
    """Durations, start accelerations and jerks of a 7-segment S-curve over ``d > 0``.

    ``tj`` is one jerk phase, ``ta`` the whole acceleration phase, ``tv`` the cruise.
    """
    if v * j >= a * a:  # a is reached on the way to v
        tj, ta = a / j, a / j + v / a
    else:  # v is reached before a: peak acceleration sqrt(v j)
        tj = math.sqrt(v / j)
        ta = 2.0 * tj
    if d >= v * ta:  # cruises at v; accel + decel cover v * ta
        tv = d / v - ta
    elif d >= 2.0 * a**3 / j**2:  # no cruise, a reached: vp^2/a + vp tj = d
        tj, tv = a / j, 0.0
        vp = 2.0 * d / (tj + math.sqrt(tj * tj + 4.0 * d / a))
        ta = tj + vp / a
    else:  # no cruise, a not reached: pure jerk phases, d = 2 j tj^3
        tj, tv = (d / (2.0 * j)) ** (1.0 / 3.0), 0.0
        ta = 2.0 * tj
    ap, tc = j * tj, max(ta - 2.0 * tj, 0.0)
    durations = [tj, tc, tj, tv, tj, tc, tj]
    acc0 = [0.0, ap, ap, 0.0, 0.0, -ap, -ap]
    jerk = [j, 0.0, -j, 0.0, -j, 0.0, j]
    return durations, acc0, jerk


def _move_table(durations, acc0, jerk):
    """Integrate one move from rest at 0: segment (start, p0, v0, a0, j), cruise, move time."""
    rows, tau, p, v, cruise = [], 0.0, 0.0, 0.0, None
    for dur, a0, jk in zip(durations, acc0, jerk):
        if dur > 0.0:
            rows.append((tau, p, v, a0, jk))
            if a0 == 0.0 and jk == 0.0:
                cruise = (tau, tau + dur)
            p += v * dur + a0 * dur**2 / 2.0 + jk * dur**3 / 6.0
            v += a0 * dur + jk * dur**2 / 2.0
            tau += dur
    return np.array(rows), cruise, tau


def _eval_table(table: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Evaluate a segment table (rows t_start, p0, v0, a0, j) at times ``t >= table[0, 0]``."""
    k = np.searchsorted(table[:, 0], t, side="right") - 1
    dt = t - table[k, 0]
    p0, v0, a0, j = table[k, 1], table[k, 2], table[k, 3], table[k, 4]
    return np.column_stack(
        (
            p0 + dt * (v0 + dt * (a0 / 2.0 + dt * j / 6.0)),
            v0 + dt * (a0 + dt * j / 2.0),
            a0 + dt * j,
            j,
        )
    )


@register("reference", "point_to_point")
@dataclass(frozen=True)
class PointToPoint(Reference):
    """Back-and-forth rest-to-rest moves between ``start`` and ``start + distance``.

    Timeline: rest at ``start`` for ``start_delay``, then ``repeats`` cycles of
    [move to ``start + distance``, dwell, move back to ``start``, dwell], then rest at
    ``start`` forever (and for ``t < 0``).

    Parameters
    ----------
    distance : float
        Signed travel of each move [m], finite and != 0.
    v_max : float
        Velocity limit [m/s], > 0.
    a_max : float
        Acceleration limit [m/s^2], > 0.
    j_max : float or None, optional
        Jerk limit [m/s^3], > 0. ``None`` (default) gives a trapezoidal velocity profile
        (piecewise-constant acceleration; its jerk is impulsive and reported as 0),
        otherwise a 7-segment jerk-limited S-curve.
    start : float, optional
        Start (and return) position [m], finite. Default 0.
    dwell : float, optional
        Rest after every move [s], >= 0. Default 0.
    repeats : int, optional
        Number of out-and-back cycles, integer >= 1. Default 1.
    start_delay : float, optional
        Rest at ``start`` before the first move [s], >= 0. Default 0.

    Attributes
    ----------
    move_time : float
        Duration of one move [s].
    cycle_time : float
        Duration of one out-and-back cycle, ``2 (move_time + dwell)`` [s].
    duration_total : float
        Time at which the last cycle ends, ``start_delay + repeats * cycle_time`` [s].
    v_peak, a_peak : float
        Peak velocity and acceleration magnitudes actually reached (<= the limits; below
        them for short moves with triangular profiles).

    Notes
    -----
    Every move covers exactly ``distance``: the rest segments hold exactly ``start`` and
    ``start + distance``. ``period`` is None (the motion rests before the first cycle and after
    the last, so the per-period metrics do not apply); ``repeat_period`` is ``cycle_time``, the
    period over which the cycles repeat (PADOB learns over it).
    """

    # checked in __post_init__ (distance != 0 has its own message); limit: a scenario's bounds
    distance: float = field(metadata=spec("m", limit=LENGTH_LIMIT))
    v_max: float = field(metadata=spec("m/s", gt=0.0, limit={"le": SPEED}))
    a_max: float = field(metadata=spec("m/s^2", gt=0.0, limit={"le": ACCEL}))
    j_max: float | None = field(default=None, metadata=spec("m/s^3", gt=0.0, limit={"le": 1e9}))
    start: float = field(default=0.0, metadata=spec("m", limit=LENGTH_LIMIT))
    dwell: float = field(default=0.0, metadata=spec("s", ge=0.0))
    repeats: int = field(default=1, metadata=spec(integer=True, ge=1, limit={"le": MAX_REPEATS}))
    start_delay: float = field(default=0.0, metadata=spec("s", ge=0.0))
    move_time: float = field(init=False, repr=False, compare=False)
    cycle_time: float = field(init=False, repr=False, compare=False)
    duration_total: float = field(init=False, repr=False, compare=False)
    v_peak: float = field(init=False, repr=False, compare=False)
    a_peak: float = field(init=False, repr=False, compare=False)
    _cruise: tuple | None = field(init=False, repr=False, compare=False)
    _starts: tuple = field(init=False, repr=False, compare=False)
    _table: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("distance", _nonzero("distance", self.distance))
        put("v_max", validate.positive("v_max", self.v_max))
        put("a_max", validate.positive("a_max", self.a_max))
        if self.j_max is not None:
            put("j_max", validate.positive("j_max", self.j_max))
        put("start", validate.finite("start", self.start))
        put("dwell", validate.nonnegative("dwell", self.dwell))
        put("repeats", validate.integer("repeats", self.repeats, 1))
        put("start_delay", validate.nonnegative("start_delay", self.start_delay))

        d = abs(self.distance)
        limits = f"a_max = {self.a_max!r}" + (f", j_max = {self.j_max!r}" if self.j_max is not None else "")
        try:
            if self.j_max is None:
                spec = _trapezoid(d, self.v_max, self.a_max)
            else:
                spec = _scurve(d, self.v_max, self.a_max, self.j_max)
            move, cruise, move_time = _move_table(*spec) if all(math.isfinite(x) for x in spec[0]) \
                else (None, None, math.inf)
        except (OverflowError, ZeroDivisionError):
            move_time = math.inf
        if not move_time <= MAX_MOVE_TIME:
            raise ValueError(f"{limits} is invalid for distance = {self.distance!r} m, v_max = {self.v_max!r} m/s: "
                             f"one move would take {move_time:.3g} s; accepted are limits with which a move takes at "
                             f"most {MAX_MOVE_TIME:g} s")
        # move start times, accumulated in order so that the segment table stays sorted
        starts, t = [], self.start_delay
        for _ in range(2 * self.repeats):
            starts.append(t)
            t = (t + move_time) + self.dwell
        put("move_time", move_time)
        put("cycle_time", 2.0 * (move_time + self.dwell))
        put("duration_total", t)
        put("v_peak", float(_eval_table(move, np.array([move_time / 2.0]))[0, 1]))
        put("a_peak", float(max(spec[1])))
        put("_cruise", cruise)
        put("_starts", tuple(starts))
        put("_table", self._build_table(move))

    def _build_table(self, move: np.ndarray) -> np.ndarray:
        """Full timeline: rows (t_start, p0, v0, a0, j), sorted by t_start."""
        s, end = math.copysign(1.0, self.distance), self.start + self.distance
        blocks = [np.array([[0.0, self.start, 0.0, 0.0, 0.0]])]
        for i, t_move in enumerate(self._starts):
            out = i % 2 == 0
            base, rest, sign = (self.start, end, s) if out else (end, self.start, -s)
            seg = move.copy()
            seg[:, 0] += t_move
            seg[:, 1] = base + sign * move[:, 1]
            seg[:, 2:] *= sign
            # the rest row holds the exact end position of the move
            blocks += [seg, np.array([[t_move + self.move_time, rest, 0.0, 0.0, 0.0]])]
        table = np.vstack(blocks)
        table.setflags(write=False)
        return table

    @property
    def repeat_period(self) -> float:
        """``cycle_time``: the cycles repeat with it (PADOB's period on this reference)."""
        return self.cycle_time

    def repeat_travel(self) -> float:
        """``2 |distance|``: out and back."""
        return 2.0 * abs(self.distance)

    @property
    def move_starts(self) -> tuple[float, ...]:
        """Start time [s] of every move (out, back, out, back, ...)."""
        return self._starts

    @property
    def switch_times(self) -> np.ndarray:
        """Sorted unique segment boundaries [s] (where acceleration or jerk may jump)."""
        return np.unique(self._table[1:, 0])

    def evaluate(self, t) -> np.ndarray:
        """Return an ``(n, 4)`` array: position, velocity, acceleration, jerk at times ``t``."""
        t = as_times(t)
        y = _eval_table(self._table, np.maximum(t, 0.0))
        y[t < 0.0] = (self.start, 0.0, 0.0, 0.0)  # at rest before the timeline starts
        return y

    def _tol(self) -> float:
        return 1e-12 * max(self.duration_total, 1.0)

    def windows(self, duration: float) -> list[Window]:
        """``Window("constant_speed", t0, t1)`` for every cruise lying wholly in [0, duration].

        One window per move (out and back), in time order; empty when the moves never
        cruise (triangular profiles).
        """
        duration = validate.finite("duration", duration)
        if self._cruise is None:
            return []
        c0, c1 = self._cruise
        return [
            Window("constant_speed", t + c0, min(t + c1, duration))
            for t in self._starts
            if t + c1 <= duration + self._tol()
        ]

    def final_window(self, duration: float) -> tuple[float, float]:
        """The last complete out-and-back cycle (moves and dwells) inside [0, duration].

        ``(0, duration)`` when no cycle is complete.
        """
        duration = validate.finite("duration", duration)
        cycle_starts = self._starts[::2]
        cycle_ends = cycle_starts[1:] + (self.duration_total,)
        for t0, t1 in zip(reversed(cycle_starts), reversed(cycle_ends)):
            if t1 <= duration + self._tol():
                return (t0, min(t1, duration))
        return (0.0, duration)
