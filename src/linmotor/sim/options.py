"""How the digital loop is simulated: sample period, substeps, delay, travel, backend."""

from __future__ import annotations

from dataclasses import dataclass

from .. import validate as V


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

    Ts: float = 2e-4
    substeps: int = 10
    delay: int = 0
    travel: float = 10.0
    backend: str = "compiled"
    rtol: float = 1e-11
    atol: float = 1e-14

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
