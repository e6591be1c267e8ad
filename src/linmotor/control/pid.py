"""PID (or PD) with model feedforward."""

from __future__ import annotations

from dataclasses import dataclass

from ..jit import njit

from .. import validate as V
from ..reference.base import RF
from ..layout import Layout
from .base import CompiledController, ControlContext, Controller
from .registry import preset
from .friction_shape import sf

PARAMS = Layout("PIDParams", "Ts", "kp", "ki", "kd", "mass_ff", "viscous_ff", "coulomb_ff", "sf_gain",
                "friction_on_desired", "disturbance_ff")
STATE = Layout("PIDState", "integral")
SIGNALS = Layout("PIDSignals", "u_ff", "integral", header=False)
#: the signals' units ({u}: the run's input unit)
SIGNAL_UNITS = {"u_ff": "{u}", "integral": "m s"}
P, S, G = PARAMS.at, STATE.at, SIGNALS.at


@njit(cache=True)
def pid_step(k, t, y, v, ref, u_prev, p, s, sig):
    """u = M ydd + B yd + Af S_f(.) - d_ff - Kp e - Ki int(e) - Kd de (DCARC paper eq (39))."""
    e = y - ref[RF.pos]
    de = v - ref[RF.vel]
    s[S.integral] += p[P.Ts] * e  # rectangular integral, includes the current sample
    vf = ref[RF.vel] if p[P.friction_on_desired] > 0.5 else v
    uff = (p[P.mass_ff] * ref[RF.acc] + p[P.viscous_ff] * ref[RF.vel] + p[P.coulomb_ff] * sf(vf, p[P.sf_gain])
           - p[P.disturbance_ff])
    ufb = -p[P.kp] * e - p[P.ki] * s[S.integral] - p[P.kd] * de
    sig[G.u_ff] = uff
    sig[G.integral] = s[S.integral]
    return uff + ufb


@dataclass(frozen=True)
class PIDFF(Controller):
    """PID with feedforward, the DCARC paper's eq (39) (Ki = 0 gives PD).

    ``u = M_ff y_d'' + B_ff y_d' + Af_ff S_f(v) - d_ff - Kp e - Ki int e dt - Kd e'`` with
    ``e = y - y_d`` and ``e' = v - y_d'``; ``S_f(v) = (2/pi) arctan(sf_gain v)`` of the
    measured velocity (eq (39)) or, with ``friction_on_desired``, of ``y_d'``.
    Feedforward parameters are in the units of the input (V per m/s^2, V per m/s, V).

    Signals: ``u_ff`` (feedforward part) [V or N, the input's unit], ``integral`` (int e dt) [m s].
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
        p = PARAMS.pack(Ts=ctx.Ts, kp=self.kp, ki=self.ki, kd=self.kd, mass_ff=self.mass_ff,
                        viscous_ff=self.viscous_ff, coulomb_ff=self.coulomb_ff, sf_gain=self.sf_gain,
                        friction_on_desired=1.0 if self.friction_on_desired else 0.0,
                        disturbance_ff=self.disturbance_ff)
        return CompiledController(pid_step, p, STATE.pack(integral=0.0), params_layout=PARAMS, state_layout=STATE,
                                  signals_layout=SIGNALS, signal_units=SIGNAL_UNITS)


# the DCARC paper's PID of eq (39): Kp, Kd, Ki from eqs (40)-(41) with k1 = 300, ks = 50,
# gamma5 = 1000; feedforward with the offline estimates theta(0) = (0.1, 0.2, 0.1) in volts
preset("PID", PIDFF, "PID with feedforward, DCARC paper eq (39), Kp=16000 Kd=50 Ki=300000",
       kp=16000.0, kd=50.0, ki=300000.0, mass_ff=0.1, viscous_ff=0.2, coulomb_ff=0.1)
