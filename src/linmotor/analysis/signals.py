"""References for loop analysis: a smooth chirp and a constant-speed ramp (analytic derivatives)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import validate as V
from ..reference.base import Reference, as_times


@dataclass(frozen=True)
class Chirp(Reference):
    """``y_d = offset + amplitude (1 - cos phi(t))``, ``phi' = 2 pi (f0 + (f1 - f0) t / duration)``.

    Starts at rest (``y_d(0) = offset``, ``y_d'(0) = 0``) and sweeps the instantaneous
    frequency linearly from ``f0`` to ``f1`` [Hz] over ``duration`` [s] (held at f1 after).
    """

    amplitude: float
    f0: float
    f1: float
    duration: float
    offset: float = 0.0

    def __post_init__(self):
        V.finite("amplitude", self.amplitude)
        V.positive("f0", self.f0)
        V.positive("f1", self.f1)
        V.positive("duration", self.duration)
        V.finite("offset", self.offset)

    def evaluate(self, t) -> np.ndarray:
        t = np.minimum(as_times(t), self.duration)
        k = (self.f1 - self.f0) / self.duration
        ph = 2 * math.pi * (self.f0 * t + 0.5 * k * t * t)
        d1 = 2 * math.pi * (self.f0 + k * t)
        d2 = 2 * math.pi * k * np.ones_like(t)
        s, c = np.sin(ph), np.cos(ph)
        a = self.amplitude
        return np.column_stack((self.offset + a * (1 - c), a * s * d1, a * (c * d1 ** 2 + s * d2),
                                a * (-s * d1 ** 3 + 3 * c * d1 * d2)))


@dataclass(frozen=True)
class Ramp(Reference):
    """Constant speed: ``y_d = x0 + velocity t`` from the plant's initial position."""

    velocity: float
    x0: float = 0.0

    def __post_init__(self):
        V.finite("velocity", self.velocity)
        V.finite("x0", self.x0)

    def start_from(self, x0: float, v0: float, a0: float = 0.0) -> "Ramp":
        return Ramp(self.velocity, x0)

    def evaluate(self, t) -> np.ndarray:
        t = as_times(t)
        z = np.zeros_like(t)
        return np.column_stack((self.x0 + self.velocity * t, z + self.velocity, z, z))
