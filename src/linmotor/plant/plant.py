"""A plant: a motor carrying any number of force terms and an external force."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from .dynamics import AMPLIFIER, AMPLIFIER_PARAMS, FLEXIBLE, FLEXIBLE_PARAMS, CurrentLoop, FlexibleMode
from .forces import FORCE_CODES, KARNOPP, CoggingHarmonics, CoggingTable, ExternalForce, ForceTerm
from .kernel import HEADER
from .motor import Motor


@dataclass(frozen=True)
class CompiledPlant:
    """Flat arrays the compiled kernels read (see :mod:`linmotor.plant.kernel`)."""

    ti: np.ndarray  # (n_terms, 3) int64: code, offset into pf, state index
    pf: np.ndarray  # float64 parameters
    n_states: int   # 2 + bristle states (+ 2 load-side states, + 1 applied force)
    position_state: int = 0  # index of the position the encoder reads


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
        Initial position [m] and velocity [m/s] (both sides of a flexible mode).
    flexible : FlexibleMode or None
        A two-mass structural mode (:mod:`linmotor.plant.dynamics`); None: the rigid mover.
    amplifier : CurrentLoop or None
        The current loop as a first-order lag from ``kf u`` to the applied force; None: ideal.
    """

    motor: Motor
    forces: tuple = ()
    external: ExternalForce = field(default_factory=ExternalForce)
    x0: float = 0.0
    v0: float = 0.0
    flexible: FlexibleMode | None = None
    amplifier: CurrentLoop | None = None

    def __post_init__(self):
        if not isinstance(self.motor, Motor):
            raise ValueError(f"motor = {self.motor!r} is invalid: accepted is a linmotor.plant.Motor")
        forces = tuple(self.forces)
        for i, t in enumerate(forces):
            if not isinstance(t, ForceTerm):
                raise ValueError(
                    f"forces[{i}] = {t!r} is invalid: accepted is a force term "
                    "(CoggingHarmonics, CoggingTable, Friction, LuGre or a registered ForceLaw)"
                )
        object.__setattr__(self, "forces", forces)
        if not isinstance(self.external, ExternalForce):
            raise ValueError(f"external = {self.external!r} is invalid: accepted is an ExternalForce")
        V.finite("x0", self.x0)
        V.finite("v0", self.v0)
        if self.flexible is not None and not isinstance(self.flexible, FlexibleMode):
            raise ValueError(f"flexible = {self.flexible!r} is invalid: accepted is a FlexibleMode or None")
        if self.amplifier is not None and not isinstance(self.amplifier, CurrentLoop):
            raise ValueError(f"amplifier = {self.amplifier!r} is invalid: accepted is a CurrentLoop or None")

    @property
    def n_states(self) -> int:
        return (2 + sum(t.n_states for t in self.forces) + (2 if self.flexible is not None else 0)
                + (1 if self.amplifier is not None else 0))

    def initial_state(self) -> np.ndarray:
        """A fresh state vector [x, v, bristle states..., (x_2, v_2), (F)] for a run."""
        parts = [np.array([self.x0, self.v0], dtype=float)] + [t.initial_state() for t in self.forces]
        if self.flexible is not None:
            parts.append(np.array([self.x0, self.v0], dtype=float))
        if self.amplifier is not None:
            parts.append(np.zeros(1))
        return np.concatenate(parts)

    def check_sampling(self, Ts: float, h: float) -> None:
        """ValueError if a flexible mode or current loop does not fit the sample period / RK4 step."""
        for d in (self.flexible, self.amplifier):
            if d is not None:
                d.check_sampling(Ts, h)

    def compile(self) -> CompiledPlant:
        """Encode for the compiled kernel (Karnopp terms last: they balance the others)."""
        m = self.motor
        flex = self.flexible
        m_drive = m.total_mass if flex is None else flex.masses(m.total_mass)[0]
        pf = [np.array([m_drive, m.kf, m.viscous], dtype=float)]
        rows = []
        offset = HEADER
        state = 2 + sum(t.n_states for t in self.forces)
        sensed = 0
        # dynamics rows first: the force terms' Karnopp row must stay last
        if flex is not None:
            k, c = flex.spring_damper(m.total_mass)
            rows.append((FLEXIBLE, offset, state))
            pf.append(FLEXIBLE_PARAMS.pack(m2=flex.masses(m.total_mass)[1], k=k, c=c,
                                           sensor=1.0 if flex.sensor == "load" else 0.0))
            offset += FLEXIBLE_PARAMS.size
            sensed = state if flex.sensor == "load" else 0
            state += 2
        if self.amplifier is not None:
            rows.append((AMPLIFIER, offset, state))
            pf.append(AMPLIFIER_PARAMS.pack(omega=self.amplifier.omega))
            offset += AMPLIFIER_PARAMS.size
            state += 1
        encoded = []
        for t in self.forces:
            code, p = t.encode()
            if code not in FORCE_CODES:
                raise ValueError(f"force term {t!r} encodes as code {code!r}: accepted are the kernel's codes "
                                 f"{sorted(FORCE_CODES)} (the compiled kernel has no branch for any other)")
            encoded.append((code, np.asarray(p, float), t.n_states))
        encoded.sort(key=lambda e: e[0] == KARNOPP)
        bristle = 2
        for code, p, ns in encoded:
            rows.append((code, offset, bristle if ns else -1))
            pf.append(p)
            offset += p.shape[0]
            bristle += ns
        ti = np.array(rows, dtype=np.int64).reshape(-1, 3)
        return CompiledPlant(ti=ti, pf=np.concatenate(pf), n_states=state, position_state=sensed)

    def cogging_force(self, x) -> np.ndarray:
        """Total cogging force [N] of the plant's cogging terms at positions ``x``."""
        x = np.asarray(x, dtype=float)
        f = np.zeros_like(x)
        for t in self.forces:
            if isinstance(t, (CoggingHarmonics, CoggingTable)):
                f = f + t.force(x)
        return f
