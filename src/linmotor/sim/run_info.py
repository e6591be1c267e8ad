"""What a run was: scenario, controller, sampling, backend, outcome (the typed record of a Result)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields


def input_unit(kf: float) -> str:
    """The unit of the control input: N when the force constant is 1 (the input is the force
    itself, as in the PADOB paper's eq (2)), V otherwise (the amplifier command)."""
    return "N" if kf == 1.0 else "V"


@dataclass(frozen=True)
class Failure:
    """Where a diverged run stopped.

    ``time`` [s] and ``sample`` of the failing sample, ``signal`` ``'u'`` (a non-finite
    command), ``'state'`` (a non-finite plant state) or ``'x'`` (left the travel range), and
    ``reason``: what happened, in words.
    """

    time: float
    sample: int
    signal: str
    reason: str


@dataclass(frozen=True)
class RunInfo:
    """How a run was made and how it ended (``Result.info``).

    Attributes
    ----------
    controller : the controller's name
    Ts, substeps, delay : sample period [s], RK4 steps per sample, computation delay [samples]
    u_max : the actuator's saturation [V] (or [N] with kf = 1)
    resolution : encoder resolution [m] (0: ideal)
    kf : force constant [N/V]
    duration : simulated time [s] (of a diverged run: up to the last recorded row)
    backend : ``'compiled'``, ``'python'`` or ``'solve_ivp'`` (the one that ran)
    sim_wall_s : wall time of the loop alone [s]
    scenario : the scenario's name ('' for a run made outside a scenario)
    title : a label for plots (by default the controller's name)
    position_state : the column of ``Result.state`` the encoder reads (2: a flexible mode's load side)
    state_names : names of every column of ``Result.state`` with a flexible mode or a current
        loop, else None (the columns after position and velocity are z1, z2, ...)
    status : ``'ok'`` or why the run stopped
    failure : where a diverged run stopped, else None
    signal_units : the unit of each controller signal by name, as its controller declares it
        (None for a signal without a declared unit, or for a result saved without them)
    substeps_auto : with ``substeps = 'auto'``, how the substeps were chosen (a dict: substeps,
        tolerance_m, estimate_m, window_s, estimates {N: estimated error [m]}, met), else None
    warnings : where the result may mislead although the run finished (saturation, a
        controller's own, :mod:`linmotor.sim.run_warnings`): sentences, each starting with a
        one-word topic and a colon
    """

    controller: str
    Ts: float
    substeps: int
    delay: int
    u_max: float
    resolution: float
    kf: float
    duration: float
    backend: str
    sim_wall_s: float = 0.0
    scenario: str = ""
    title: str = ""
    position_state: int = 0
    state_names: tuple | None = None
    status: str = "ok"
    failure: Failure | None = None
    signal_units: dict | None = None
    warnings: tuple = ()
    substeps_auto: dict | None = None

    @property
    def u_unit(self) -> str:
        """The unit of the control input (``input_unit(kf)``): V, or N when kf = 1."""
        return input_unit(float(self.kf))

    @property
    def label(self) -> str:
        """The title, or the controller's name when there is none."""
        return self.title or self.controller

    def to_dict(self) -> dict:
        """A JSON-ready dict of every field (``failure`` a dict or None, ``state_names`` a list)."""
        d = asdict(self)
        if self.state_names is not None:
            d["state_names"] = list(self.state_names)
        d["warnings"] = list(self.warnings)
        return d

    @classmethod
    def from_dict(cls, d: dict, status: str | None = None) -> "RunInfo":
        """The inverse of :meth:`to_dict`; also reads the metadata of results saved by earlier
        versions (a dict without ``status``, ``failure``, ``title``, ...: given ``status`` or the
        defaults). Unknown keys are ignored."""
        names = {f.name for f in fields(cls)}
        kw = {k: v for k, v in d.items() if k in names}
        kw.setdefault("controller", "")
        for key in ("Ts", "u_max", "resolution", "kf", "duration"):
            kw.setdefault(key, math.nan)
        kw.setdefault("substeps", 0)
        kw.setdefault("delay", 0)
        kw.setdefault("backend", "")
        if status is not None and "status" not in d:
            kw["status"] = status
        if kw.get("state_names") is not None:
            kw["state_names"] = tuple(kw["state_names"])
        kw["warnings"] = tuple(kw.get("warnings") or ())
        if isinstance(kw.get("failure"), dict):
            kw["failure"] = Failure(**kw["failure"])
        return cls(**kw)
