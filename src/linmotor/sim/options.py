"""How the digital loop is simulated: sample period, substeps, delay, travel, backend."""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import validate as V
from ..components import register, spec


@register("sim", "sim")
@dataclass(frozen=True)
class SimOptions:
    """How the digital loop is simulated.

    Parameters
    ----------
    Ts : float
        Sample period of the controller [s], > 0 (default 0.2 ms, 5 kHz).
    substeps : int
        RK4 steps per sample interval, >= 1 (default 10).
    delay : int
        0: u_k acts over [t_k, t_{k+1}); 1: one-sample computation delay, u_k acts over
        [t_{k+1}, t_{k+2}).
    travel : float
        The run stops (diverged) when |x - x0| exceeds this distance [m], > 0.
    backend : {'compiled', 'python', 'solve_ivp'}
    rtol, atol : float
        Tolerances of the solve_ivp backend.
    """

    # checked below; a scenario's [sim] table has the first four
    Ts: float = field(default=2e-4, metadata=spec("s", gt=0.0))
    substeps: int = field(default=10, metadata=spec(integer=True, ge=1))
    delay: int = field(default=0, metadata=spec(integer=True, ge=0, le=1))
    travel: float = field(default=10.0, metadata=spec("m", gt=0.0, limit=dict(gt=0.0, le=1e6)))
    backend: str = field(default="compiled", metadata=spec(choices=("compiled", "python", "solve_ivp"), scenario=False))
    rtol: float = field(default=1e-11, metadata=spec(gt=0.0, scenario=False))
    atol: float = field(default=1e-14, metadata=spec(gt=0.0, scenario=False))

    def __post_init__(self):
        V.positive("Ts", self.Ts)
        # store the checked int: a float such as 2.0 passes the check but cannot index the loop
        object.__setattr__(self, "substeps", V.integer("substeps", self.substeps, minimum=1))
        if self.delay not in (0, 1):
            raise ValueError(f"delay = {self.delay!r} is invalid: accepted is 0 or 1 (samples)")
        object.__setattr__(self, "delay", int(self.delay))
        V.positive("travel", self.travel)
        V.choice("backend", self.backend, ("compiled", "python", "solve_ivp"))
        V.positive("rtol", self.rtol)
        V.positive("atol", self.atol)
