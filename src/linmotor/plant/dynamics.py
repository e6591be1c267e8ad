"""Dynamics beyond the rigid mover: a structural (two-mass) mode and the current-loop lag.

:class:`FlexibleMode`
    The mover split into a motor side (mass ``m_1``) and a load side (mass ``m_2 = mu M``,
    ``M = mass + payload``) joined by a spring ``k`` and a damper ``c``::

        m_1 x_1'' = F_motor - B x_1' - sum(force terms at x_1) + F_ext + k (x_2 - x_1) + c (x_2' - x_1')
        m_2 x_2'' = -k (x_2 - x_1) - c (x_2' - x_1')

    ``frequency`` is the resonance of the free two-mass system, ``w_r^2 = k (m_1 + m_2) / (m_1 m_2)``,
    and ``damping`` the damping ratio of that mode, ``c = 2 zeta w_r m_1 m_2 / (m_1 + m_2)``.
    The input force, the viscous term, cogging, friction and the external force act on the
    motor side; the encoder reads the side named by ``sensor``. Seen from the motor side the
    force-to-position response has an anti-resonance at ``w_a = sqrt(k / m_2) = w_r sqrt(1 - mu)``.

:class:`CurrentLoop`
    The amplifier's current loop as a first-order lag from the commanded force ``kf u`` to
    the applied force ``F``: ``F' = w_c (kf u - F)``, ``w_c = 2 pi bandwidth``. The DCARC
    paper neglects it (kHz range); this lets a user check that.

Both are off by default (``Plant.flexible = Plant.amplifier = None``): the plant is the
rigid mover, computed exactly as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..components import check_fields, register, spec
from ..layout import Layout
from .codes import code

# row codes of the compiled kernel (one table: linmotor.plant.codes.KERNEL_CODES)
FLEXIBLE, AMPLIFIER = code("flexible"), code("amplifier")
#: the kernel's parameters of each row: load-side mass, spring, damper, 1.0 when the encoder reads the load
FLEXIBLE_PARAMS = Layout("FlexibleParams", "m2", "k", "c", "sensor")
AMPLIFIER_PARAMS = Layout("AmplifierParams", "omega")

SENSORS = ("motor", "load")

#: largest accepted 2 pi f h (f the mode or the current-loop bandwidth, h the RK4 step): the
#: RK4 step stays well inside its stability region and accurate for the fastest dynamics
MAX_OMEGA_H = 1.0


@register("flexible", "flexible")
@dataclass(frozen=True)
class FlexibleMode:
    """Two-mass mode: resonance ``frequency`` [Hz] > 0, ``damping`` ratio > 0, ``load_fraction``
    mu in (0, 1) of the total mass on the load side, ``sensor`` 'motor' or 'load'."""

    frequency: float = field(metadata=spec("Hz", gt=0.0))
    damping: float = field(default=0.02, metadata=spec(gt=0.0))
    load_fraction: float = field(default=0.3, metadata=spec(gt=0.0, lt=1.0))
    sensor: str = field(default="motor", metadata=spec(choices=SENSORS))

    def __post_init__(self):
        check_fields(self)

    @property
    def omega(self) -> float:
        """Resonance w_r [rad/s]."""
        return 2.0 * math.pi * self.frequency

    def masses(self, total_mass: float) -> tuple[float, float]:
        """(m_1, m_2) [kg]: motor and load side of the total mass."""
        m2 = self.load_fraction * total_mass
        return total_mass - m2, m2

    def spring_damper(self, total_mass: float) -> tuple[float, float]:
        """(k [N/m], c [N s/m]) from the resonance and damping ratio of the free two-mass system."""
        m1, m2 = self.masses(total_mass)
        mr = m1 * m2 / (m1 + m2)
        return self.omega ** 2 * mr, 2.0 * self.damping * self.omega * mr

    @property
    def antiresonance(self) -> float:
        """Anti-resonance of the motor-side response [Hz]: f_r sqrt(1 - mu)."""
        return self.frequency * math.sqrt(1.0 - self.load_fraction)

    def check_sampling(self, Ts: float, h: float) -> None:
        """ValueError if the mode is at or above the Nyquist frequency or too fast for the RK4 step h."""
        nyq = 0.5 / Ts
        if not self.frequency < nyq:
            raise ValueError(f"frequency = {self.frequency!r} Hz is invalid: accepted is a resonance > 0 and below "
                             f"the Nyquist frequency {nyq:g} Hz (Ts = {Ts:g} s)")
        if self.omega * h > MAX_OMEGA_H:
            raise ValueError(f"frequency = {self.frequency!r} Hz is invalid for the RK4 step {h:g} s: accepted is "
                             f"2 pi frequency h <= {MAX_OMEGA_H:g} (raise sim.substeps)")


@register("amplifier", "amplifier")
@dataclass(frozen=True)
class CurrentLoop:
    """First-order current-loop lag of closed-loop ``bandwidth`` [Hz] > 0 (-3 dB, -45 degrees there)."""

    bandwidth: float = field(metadata=spec("Hz", gt=0.0))

    def __post_init__(self):
        check_fields(self)

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.bandwidth

    def check_sampling(self, Ts: float, h: float) -> None:
        """ValueError if the lag is too fast for the RK4 step h (it may lie above Nyquist)."""
        if self.omega * h > MAX_OMEGA_H:
            raise ValueError(f"bandwidth = {self.bandwidth!r} Hz is invalid for the RK4 step {h:g} s: accepted is "
                             f"2 pi bandwidth h <= {MAX_OMEGA_H:g} (raise sim.substeps)")
