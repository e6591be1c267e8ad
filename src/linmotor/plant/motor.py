"""The rigid mover of a linear motor: mass, payload, viscous friction, force constant."""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import validate as V
from ..components import check_fields, spec


@dataclass(frozen=True)
class Motor:
    """Mover of a permanent-magnet linear motor, SI units.

    The control input is a voltage ``u`` [V]; the motor turns it into the force
    ``kf * u`` [N]. The equation of motion of the plant is::

        (mass + payload) * x'' = kf * u - viscous * x' - sum(force terms) + F_ext(t)

    Parameters
    ----------
    mass : float
        Mass of the mover (coil assembly and carriage) [kg], > 0.
    payload : float
        Payload mass carried by the mover [kg], >= 0.
    kf : float
        Force constant [N/V], > 0: force per volt of control input.
    viscous : float
        Viscous friction coefficient B [N/(m/s)], >= 0. For a voltage-driven motor the
        back-EMF adds ``kf * ke / R``; see :meth:`viscous_from_emf`.
    """

    mass: float = field(metadata=spec("kg", gt=0.0))
    payload: float = field(default=0.0, metadata=spec("kg", ge=0.0))
    kf: float = field(default=1.0, metadata=spec("N/V", gt=0.0))
    viscous: float = field(default=0.0, metadata=spec("N/(m/s)", ge=0.0))

    def __post_init__(self):
        check_fields(self)

    @property
    def total_mass(self) -> float:
        """Mass that the force accelerates [kg]."""
        return self.mass + self.payload

    @staticmethod
    def viscous_from_emf(kf: float, ke: float, R: float) -> float:
        """Viscous coefficient of a voltage-driven motor, B = kf * ke / R [N/(m/s)].

        ``kf`` [N/A] force constant, ``ke`` [V/(m/s)] back-EMF constant, ``R`` [ohm]
        winding resistance (PADOB paper, eq (1)).
        """
        V.positive("kf", kf)
        V.positive("ke", ke)
        V.positive("R", R)
        return kf * ke / R

    @classmethod
    def from_normalized(cls, M: float, B: float, kf: float, payload: float = 0.0) -> "Motor":
        """Build from the DCARC paper's parameters normalized to the input voltage.

        ``M`` [V/(m/s^2)] and ``B`` [V/(m/s)] are the SI values divided by ``kf`` [N/V];
        ``payload`` is in kg (SI), e.g. the paper's 5 kg.
        """
        V.positive("M", M)
        V.nonnegative("B", B)
        V.positive("kf", kf)
        return cls(mass=M * kf, payload=payload, kf=kf, viscous=B * kf)

    def normalized(self) -> dict:
        """The parameters normalized to volts: M = total_mass/kf, B = viscous/kf."""
        return {"M": self.total_mass / self.kf, "B": self.viscous / self.kf}
