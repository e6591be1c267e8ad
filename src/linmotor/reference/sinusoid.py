"""Sinusoidal reference ``y = offset + amplitude * sin(omega * t + phase)``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from linmotor import validate
from linmotor.bounds import LENGTH_LIMIT
from linmotor.components import register, spec
from linmotor.reference.base import Reference, as_times


#: a reference's angular frequency [rad/s] in a scenario: 1e6 rad/s is 160 kHz, far above any sample rate
OMEGA_LIMIT = {"le": 1e6}


@register("reference", "sinusoid")
@dataclass(frozen=True)
class Sinusoid(Reference):
    """A sinusoid with analytic velocity, acceleration and jerk.

    Parameters
    ----------
    amplitude : float
        Amplitude ``A`` [m]; any finite number (negative flips the sign).
    omega : float
        Angular frequency [rad/s], > 0.
    phase : float, optional
        Phase [rad], finite. Default 0.
    offset : float, optional
        Constant offset [m], finite. Default 0.

    Notes
    -----
    ``y = offset + A sin(w t + phase)``, ``y' = A w cos(.)``, ``y'' = -A w^2 sin(.)``,
    ``y''' = -A w^3 cos(.)``. The period is ``2 pi / omega``.

    Examples
    --------
    DCARC Case 1, ``y_r = 0.15 sin(5t - pi/2) + 0.15``:

    >>> ref = Sinusoid(0.15, 5.0, phase=-math.pi / 2, offset=0.15)

    PADOB task, ``x_d = 0.1 - 0.1 cos(pi t)`` (period 2 s):

    >>> ref = Sinusoid.cosine(0.1, math.pi, offset=0.1)
    """

    amplitude: float = field(metadata=spec("m", limit=LENGTH_LIMIT))
    omega: float = field(metadata=spec("rad/s", gt=0.0, limit=OMEGA_LIMIT))
    phase: float = field(default=0.0, metadata=spec("rad"))
    offset: float = field(default=0.0, metadata=spec("m", limit=LENGTH_LIMIT))

    def __post_init__(self):
        object.__setattr__(self, "amplitude", validate.finite("amplitude", self.amplitude))
        object.__setattr__(self, "omega", validate.positive("omega", self.omega))
        object.__setattr__(self, "phase", validate.finite("phase", self.phase))
        object.__setattr__(self, "offset", validate.finite("offset", self.offset))

    @classmethod
    def cosine(cls, amplitude: float, omega: float, offset: float = 0.0) -> "Sinusoid":
        """Return ``x = offset - amplitude * cos(omega * t)`` (starts at rest at ``offset - A``).

        Implemented as ``offset + A sin(omega t - pi/2)``.
        """
        return cls(amplitude, omega, phase=-math.pi / 2, offset=offset)

    @property
    def period(self) -> float:
        """Period ``2 pi / omega`` [s]."""
        return 2.0 * math.pi / self.omega

    def evaluate(self, t) -> np.ndarray:
        """Return an ``(n, 4)`` array: position, velocity, acceleration, jerk at times ``t``."""
        t = as_times(t)
        theta = self.omega * t + self.phase
        s, c = np.sin(theta), np.cos(theta)
        a, w = self.amplitude, self.omega
        return np.column_stack((self.offset + a * s, a * w * c, -a * w**2 * s, -a * w**3 * c))


@register("reference", "cosine", factory=Sinusoid.cosine,
          description="y = offset - amplitude cos(omega t) (the PADOB paper's reference)")
@dataclass(frozen=True)
class Cosine:
    """The scenario's ``type = "cosine"``: ``Sinusoid.cosine(amplitude, omega, offset)``."""

    amplitude: float = field(metadata=spec("m", limit=LENGTH_LIMIT))
    omega: float = field(metadata=spec("rad/s", gt=0.0, limit=OMEGA_LIMIT))
    offset: float = field(default=0.0, metadata=spec("m", limit=LENGTH_LIMIT))
