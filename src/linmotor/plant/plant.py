"""A plant: a motor carrying any number of force terms and an external force."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from .forces import KARNOPP, CoggingHarmonics, CoggingTable, ExternalForce, ForceTerm
from .kernel import HEADER
from .motor import Motor


@dataclass(frozen=True)
class CompiledPlant:
    """Flat arrays the compiled kernels read (see :mod:`linmotor.plant.kernel`)."""

    ti: np.ndarray  # (n_terms, 3) int64: code, offset into pf, state index
    pf: np.ndarray  # float64 parameters
    n_states: int   # 2 + bristle states


@dataclass(frozen=True)
class Plant:
    """Continuous-time linear-motor plant, SI units.

    ``(mass + payload) x'' = kf u - B x' - sum(term.force) + external(t)``.

    Parameters
    ----------
    motor : Motor
    forces : tuple of ForceTerm
        Cogging and friction terms, in any number and combination.
    external : ExternalForce
        Applied force (bias and function of time), added.
    x0, v0 : float
        Initial position [m] and velocity [m/s].
    """

    motor: Motor
    forces: tuple = ()
    external: ExternalForce = field(default_factory=ExternalForce)
    x0: float = 0.0
    v0: float = 0.0

    def __post_init__(self):
        if not isinstance(self.motor, Motor):
            raise ValueError(f"motor = {self.motor!r} is invalid: accepted is a linmotor.plant.Motor")
        forces = tuple(self.forces)
        for i, t in enumerate(forces):
            if not isinstance(t, ForceTerm):
                raise ValueError(
                    f"forces[{i}] = {t!r} is invalid: accepted is a force term "
                    "(CoggingHarmonics, CoggingTable, Friction, LuGre)"
                )
        object.__setattr__(self, "forces", forces)
        if not isinstance(self.external, ExternalForce):
            raise ValueError(f"external = {self.external!r} is invalid: accepted is an ExternalForce")
        V.finite("x0", self.x0)
        V.finite("v0", self.v0)

    @property
    def n_states(self) -> int:
        return 2 + sum(t.n_states for t in self.forces)

    def initial_state(self) -> np.ndarray:
        """A fresh state vector [x, v, bristle states...] for a run."""
        parts = [np.array([self.x0, self.v0], dtype=float)] + [t.initial_state() for t in self.forces]
        return np.concatenate(parts)

    def compile(self) -> CompiledPlant:
        """Encode for the compiled kernel (Karnopp terms last: they balance the others)."""
        m = self.motor
        pf = [np.array([m.total_mass, m.kf, m.viscous], dtype=float)]
        rows = []
        offset = HEADER
        state = 2
        encoded = []
        for t in self.forces:
            code, p = t.encode()
            encoded.append((code, np.asarray(p, float), t.n_states))
        encoded.sort(key=lambda e: e[0] == KARNOPP)
        for code, p, ns in encoded:
            rows.append((code, offset, state if ns else -1))
            pf.append(p)
            offset += p.shape[0]
            state += ns
        ti = np.array(rows, dtype=np.int64).reshape(-1, 3)
        return CompiledPlant(ti=ti, pf=np.concatenate(pf), n_states=state)

    def cogging_force(self, x) -> np.ndarray:
        """Total cogging force [N] of the plant's cogging terms at positions ``x``."""
        x = np.asarray(x, dtype=float)
        f = np.zeros_like(x)
        for t in self.forces:
            if isinstance(t, (CoggingHarmonics, CoggingTable)):
                f = f + t.force(x)
        return f
