"""Simulated identification experiments on a linmotor stage, so the method can be tried
without hardware.

* :func:`blocked_force_map` is the DCARC paper's Fig. 2 test (Section V.A): the mover is
  blocked at zero input at positions every ``step`` (1 mm, 0.05-0.38 m in the paper) and a
  force sensor reads the force that holds it, which is the plant's resisting cogging force
  at that position, plus the sensor's noise.
* :func:`excitation_run` is a closed-loop run under a PID without feedforward along
  :class:`Excitation`: back-and-forth trapezoidal moves at several speeds in both
  directions, which separate M (the acceleration phases), B from A_f (several constant
  speeds) and the cogging terms (several pitches travelled at each speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import validate as V
from ..reference.base import Reference, as_times


def blocked_force_map(plant, positions, noise_std: float = 0.05, seed: int = 0):
    """Force-sensor readings [N] of a blocked-force test at ``positions`` [m].

    The sensor holds the mover at zero input, so it reads the plant's cogging force there
    (:meth:`linmotor.plant.Plant.cogging_force`) plus white noise of ``noise_std`` [N]
    from ``numpy.random.default_rng(seed)``.
    """
    x = np.asarray(positions, float)
    V.nonnegative("noise", noise_std)
    rng = np.random.default_rng(V.integer("seed", seed, minimum=0))
    return plant.cogging_force(x) + noise_std * rng.standard_normal(x.size)


def map_positions(start: float, stop: float, step: float) -> np.ndarray:
    """start, start + step, ..., up to stop (inclusive within a thousandth of a step)."""
    for n, v in (("start", start), ("stop", stop)):
        V.finite(n, v)
    V.positive("step", step)
    if stop <= start:
        raise ValueError(f"stop = {stop!r} is invalid: accepted is a position > start = {start!r}")
    if step > stop - start:
        raise ValueError(f"step = {step!r} is invalid: it leaves a single position between start = {start!r} and "
                         f"stop = {stop!r}; accepted is a step of at most stop - start = {stop - start:.6g} m")
    n = int(math.floor((stop - start) / step + 1e-3)) + 1
    return start + step * np.arange(n)


@dataclass(frozen=True)
class Excitation(Reference):
    """Back-and-forth trapezoidal moves of ``stroke`` [m] at each speed of ``speeds`` [m/s]
    (out and back at each), acceleration ``accel`` [m/s^2], starting at ``start`` after
    ``start_delay`` [s] at rest. Position, velocity and acceleration are exact (jerk 0
    between the segments)."""

    speeds: tuple = (0.05, 0.1, 0.2, 0.4)
    stroke: float = 0.2
    accel: float = 2.0
    start: float = 0.0
    start_delay: float = 0.1

    def __post_init__(self):
        sp = tuple(float(s) for s in self.speeds)
        if not sp or any(not (math.isfinite(s) and s > 0) for s in sp):
            raise ValueError(f"speeds = {list(self.speeds)!r} is invalid: accepted is a list of speeds > 0 [m/s]")
        object.__setattr__(self, "speeds", sp)
        V.positive("stroke", self.stroke)
        V.positive("accel", self.accel)
        V.finite("start", self.start)
        V.nonnegative("start_delay", self.start_delay)
        peak = math.sqrt(self.stroke * self.accel)  # a move of the stroke reaches no more (a triangular move)
        fast = [s for s in sp if s > peak * (1 + 1e-9)]
        if fast:
            raise ValueError(f"speed {fast[0]:g} m/s is invalid: a move of {self.stroke:g} m at {self.accel:g} m/s^2 "
                             f"reaches at most {peak:.4g} m/s, so the log would hold no cruise at that speed; accepted "
                             f"are speeds <= {peak:.4g} m/s (or a longer stroke or a higher acceleration)")
        rows = [(0.0, self.start, 0.0, 0.0)]
        t, p = self.start_delay, self.start
        for s in sp:
            for d in (1.0, -1.0):
                vp = min(s, peak)  # at most the triangular move's peak (within rounding)
                ta = vp / self.accel
                tc = self.stroke / vp - ta
                a = d * self.accel
                rows.append((t, p, 0.0, a))
                p1 = p + 0.5 * a * ta * ta
                rows.append((t + ta, p1, d * vp, 0.0))
                p2 = p1 + d * vp * tc
                rows.append((t + ta + tc, p2, d * vp, -a))
                t, p = t + 2 * ta + tc, p + d * self.stroke
        rows.append((t, p, 0.0, 0.0))
        object.__setattr__(self, "_table", np.array(rows))
        object.__setattr__(self, "_end", t)

    @property
    def duration(self) -> float:
        """Time of the last move's end [s]."""
        return float(self._end)

    def evaluate(self, t) -> np.ndarray:
        t = as_times(t)
        tab = self._table
        k = np.clip(np.searchsorted(tab[:, 0], t, side="right") - 1, 0, len(tab) - 1)
        dt = t - tab[k, 0]
        p0, v0, a0 = tab[k, 1], tab[k, 2], tab[k, 3]
        return np.column_stack((p0 + v0 * dt + 0.5 * a0 * dt * dt, v0 + a0 * dt, a0, np.zeros_like(t)))


def loop_gains(mass: float, bandwidth_hz: float) -> dict:
    """PID gains placing the three closed-loop poles of ``mass s^3 + kd s^2 + kp s + ki`` at
    ``-2 pi bandwidth`` (mass in the units of the input per m/s^2)."""
    V.positive("mass", mass)
    w = 2 * math.pi * V.positive("bandwidth", bandwidth_hz)
    return {"kp": 3 * mass * w * w, "kd": 3 * mass * w, "ki": mass * w ** 3}


def excitation_run(stage, options, *, speeds=(0.05, 0.1, 0.2, 0.4), stroke: float = 0.2, accel: float = 2.0,
                   bandwidth: float = 20.0):
    """Run the stage under a PID (no feedforward) along :class:`Excitation`; returns the Result.

    The PID's gains come from the stage's own mass per volt (:func:`loop_gains`): the
    nominal value a data sheet gives; the identification does not use them.
    """
    from ..control import PIDFF
    from ..sim import simulate

    ref = Excitation(speeds=tuple(speeds), stroke=stroke, accel=accel, start=stage.plant.x0)
    m = stage.plant.motor
    ctrl = PIDFF(name="excitation-PID", **loop_gains(m.total_mass / m.kf, bandwidth))
    return simulate(stage, ctrl, ref, ref.duration + 0.1, options)
