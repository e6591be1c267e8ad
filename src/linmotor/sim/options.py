"""How the digital loop is simulated: sample period, substeps, delay, travel, backend."""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import validate as V
from ..components import register, spec


#: ``substeps = AUTO``: chosen by accuracy before the run
AUTO = "auto"
#: the counts ``substeps = 'auto'`` chooses from (each estimated against the next, its double)
AUTO_SUBSTEPS = (1, 2, 4, 8, 16, 32, 64)


@register("sim", "sim")
@dataclass(frozen=True)
class SimOptions:
    """How the digital loop is simulated.

    Parameters
    ----------
    Ts : float
        Sample period of the controller [s], > 0 (default 0.2 ms, 5 kHz).
    substeps : int or 'auto'
        RK4 steps per sample interval, >= 1, or ``'auto'`` (default): the fewest of
        :data:`AUTO_SUBSTEPS` whose position error over one sample interval, estimated by step
        doubling over the first period or segment of the reference before the run, is at most
        ``tolerance`` (:mod:`linmotor.sim.accuracy`).
    tolerance : float
        The position error [m] ``substeps = 'auto'`` allows per sample interval, > 0 (default 1 nm).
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
    substeps: int | str = field(default=AUTO, metadata=spec(
        integer=True, ge=1, choices=(AUTO,), doc="RK4 steps per sample, or 'auto': the fewest within tolerance"))
    tolerance: float = field(default=1e-9, metadata=spec("m", gt=0.0, limit=dict(gt=0.0, le=1.0)))
    delay: int = field(default=0, metadata=spec(integer=True, ge=0, le=1))
    travel: float = field(default=10.0, metadata=spec("m", gt=0.0, limit=dict(gt=0.0, le=1e6)))
    backend: str = field(default="compiled", metadata=spec(choices=("compiled", "python", "solve_ivp"), scenario=False))
    rtol: float = field(default=1e-11, metadata=spec(gt=0.0, scenario=False))
    atol: float = field(default=1e-14, metadata=spec(gt=0.0, scenario=False))

    def __post_init__(self):
        V.positive("Ts", self.Ts)
        # store the checked int: a float such as 2.0 passes the check but cannot index the loop
        if not (isinstance(self.substeps, str) and self.substeps == AUTO):
            try:
                n = V.integer("substeps", self.substeps, minimum=1)
            except ValueError:
                raise ValueError(f"substeps = {self.substeps!r} is invalid: accepted is {AUTO!r} or an integer "
                                 ">= 1 (RK4 steps per sample)") from None
            object.__setattr__(self, "substeps", n)
        V.positive("tolerance", self.tolerance)
        if self.delay not in (0, 1):
            raise ValueError(f"delay = {self.delay!r} is invalid: accepted is 0 or 1 (samples)")
        object.__setattr__(self, "delay", int(self.delay))
        V.positive("travel", self.travel)
        V.choice("backend", self.backend, ("compiled", "python", "solve_ivp"))
        V.positive("rtol", self.rtol)
        V.positive("atol", self.atol)

    @property
    def auto(self) -> bool:
        """Whether the substeps are chosen by accuracy before the run."""
        return isinstance(self.substeps, str)

    @property
    def finest_substeps(self) -> int:
        """The substeps a check of the RK4 step against the plant's fastest dynamics uses: the
        given count, or the most ``'auto'`` may choose."""
        return AUTO_SUBSTEPS[-1] if self.auto else self.substeps
