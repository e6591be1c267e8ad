"""Actuator: input saturation of the amplifier command."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

from ..components import register, spec


@register("actuator", "actuator")
@dataclass(frozen=True)
class Actuator:
    """Amplifier input limit: the applied input is ``clip(u, -u_max, u_max)``.

    Parameters
    ----------
    u_max : float
        Saturation level [V], > 0; ``math.inf`` for none. Both the commanded and the
        saturated input are recorded in every result.
    """

    u_max: float = field(default=math.inf, metadata=spec("V", gt=0.0, inf=True))  # checked below

    def __post_init__(self):
        ok = isinstance(self.u_max, numbers.Real) and not isinstance(self.u_max, bool)  # numpy scalars too
        if not (ok and self.u_max > 0 and not math.isnan(self.u_max)):
            raise ValueError(f"u_max = {self.u_max!r} is invalid: accepted is a number > 0 (inf for none)")
        object.__setattr__(self, "u_max", float(self.u_max))
