"""PID (or PD) with model feedforward."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ..jit import njit

from .. import validate as V
from .base import CompiledController, ControlContext, Controller
from .registry import preset
from .friction_shape import sf

# parameter layout
_TS, _KP, _KI, _KD, _MFF, _BFF, _AFF, _SFG, _SFDES, _DFF = range(10)


@njit(cache=True)
def pid_step(k, t, y, v, ref, u_prev, p, s, sig):
    """u = M ydd + B yd + Af S_f(.) - d_ff - Kp e - Ki int(e) - Kd de (DCARC paper eq (39))."""
    e = y - ref[0]
    de = v - ref[1]
    s[0] += p[_TS] * e  # rectangular integral, includes the current sample
    vf = ref[1] if p[_SFDES] > 0.5 else v
    uff = p[_MFF] * ref[2] + p[_BFF] * ref[1] + p[_AFF] * sf(vf, p[_SFG]) - p[_DFF]
    ufb = -p[_KP] * e - p[_KI] * s[0] - p[_KD] * de
    sig[0] = uff
    sig[1] = s[0]
    return uff + ufb


@dataclass(frozen=True)
class PIDFF(Controller):
    """PID with feedforward, the DCARC paper's eq (39) (Ki = 0 gives PD).

    ``u = M_ff y_d'' + B_ff y_d' + Af_ff S_f(v) - d_ff - Kp e - Ki int e dt - Kd e'`` with
    ``e = y - y_d`` and ``e' = v - y_d'``; ``S_f(v) = (2/pi) arctan(sf_gain v)`` of the
    measured velocity (eq (39)) or, with ``friction_on_desired``, of ``y_d'``.
    Feedforward parameters are in the units of the input (V per m/s^2, V per m/s, V).

    Signals: ``u_ff`` (feedforward part), ``integral`` (int e dt).
    """

    kp: float
    kd: float
    ki: float = 0.0
    mass_ff: float = 0.0
    viscous_ff: float = 0.0
    coulomb_ff: float = 0.0
    disturbance_ff: float = 0.0
    sf_gain: float = 1000.0
    friction_on_desired: bool = False
    name: str = "PID"

    def __post_init__(self):
        for n in ("kp", "kd", "ki", "mass_ff", "viscous_ff", "coulomb_ff", "sf_gain"):
            V.nonnegative(n, getattr(self, n))
        V.finite("disturbance_ff", self.disturbance_ff)
        V.boolean("friction_on_desired", self.friction_on_desired)

    def compile(self, ctx: ControlContext) -> CompiledController:
        p = np.zeros(10)
        p[_TS] = ctx.Ts
        p[_KP], p[_KI], p[_KD] = self.kp, self.ki, self.kd
        p[_MFF], p[_BFF], p[_AFF] = self.mass_ff, self.viscous_ff, self.coulomb_ff
        p[_SFG] = self.sf_gain
        p[_SFDES] = 1.0 if self.friction_on_desired else 0.0
        p[_DFF] = self.disturbance_ff
        return CompiledController(pid_step, p, np.zeros(1), ("u_ff", "integral"))


# the DCARC paper's PID of eq (39): Kp, Kd, Ki from eqs (40)-(41) with k1 = 300, ks = 50,
# gamma5 = 1000; feedforward with the offline estimates theta(0) = (0.1, 0.2, 0.1) in volts
preset("PID", PIDFF, "PID with feedforward, DCARC paper eq (39), Kp=16000 Kd=50 Ki=300000",
       kp=16000.0, kd=50.0, ki=300000.0, mass_ff=0.1, viscous_ff=0.2, coulomb_ff=0.1)
