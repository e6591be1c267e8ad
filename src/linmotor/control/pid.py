"""PID (or PD) with model feedforward."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..components import check_fields, spec
from ..jit import njit
from ..layout import Layout
from ..reference.base import RF
from .base import CompiledController, ControlContext, Controller
from .friction_shape import sf
from .linear import LinearPart, gain, integrator, sf_slope
from .registry import preset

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

    kp: float = field(metadata=spec("V/m", ge=0.0, force=True, doc="proportional gain Kp"))
    kd: float = field(metadata=spec("V/(m/s)", ge=0.0, force=True, doc="derivative gain Kd"))
    ki: float = field(default=0.0, metadata=spec("V/(m s)", ge=0.0, force=True, doc="integral gain Ki (0: PD)"))
    mass_ff: float = field(default=0.0, metadata=spec("V/(m/s^2)", ge=0.0, force=True,
                                                      doc="mass feedforward M_ff on y_d''"))
    viscous_ff: float = field(default=0.0, metadata=spec("V/(m/s)", ge=0.0, force=True,
                                                         doc="viscous feedforward B_ff on y_d'"))
    coulomb_ff: float = field(default=0.0, metadata=spec("V", ge=0.0, force=True,
                                                         doc="friction feedforward Af_ff on S_f"))
    disturbance_ff: float = field(default=0.0, metadata=spec("V", force=True,
                                                             doc="constant disturbance feedforward d_ff (subtracted)"))
    sf_gain: float = field(default=1000.0, metadata=spec("s/m", ge=0.0,
                                                         doc="gain of S_f(v) = (2/pi) arctan(sf_gain v)"))
    friction_on_desired: bool = field(default=False, metadata=spec(
        doc="S_f of the desired velocity y_d' (false: of the measured velocity, eq (39))"))
    name: str = "PID"

    def __post_init__(self):
        check_fields(self)

    def compile(self, ctx: ControlContext) -> CompiledController:
        p = PARAMS.pack(Ts=ctx.Ts, kp=self.kp, ki=self.ki, kd=self.kd, mass_ff=self.mass_ff,
                        viscous_ff=self.viscous_ff, coulomb_ff=self.coulomb_ff, sf_gain=self.sf_gain,
                        friction_on_desired=1.0 if self.friction_on_desired else 0.0,
                        disturbance_ff=self.disturbance_ff)
        return CompiledController(pid_step, p, STATE.pack(integral=0.0), params_layout=PARAMS, state_layout=STATE,
                                  signals_layout=SIGNALS, signal_units=SIGNAL_UNITS)

    def linear_model(self, Ts: float, velocity: float) -> LinearPart:
        """Eq (39) as blocks; the friction feedforward ``Af_ff S_f`` by its slope at ``velocity``."""
        sfs = self.coulomb_ff * sf_slope(self.sf_gain, velocity)
        blocks = [
            gain(["y", "r0"], [1, -1], "e", Ts),
            gain(["v", "r1"], [1, -1], "de", Ts),
            # without integral action no integrator state (it would be an unobservable pole at z = 1)
            integrator("e", "ie", Ts) if self.ki else gain(["e"], [0.0], "ie", Ts),
        ]
        if self.friction_on_desired:
            blocks.append(gain(["e", "ie", "de", "r2", "r1"],
                               [-self.kp, -self.ki, -self.kd, self.mass_ff, self.viscous_ff + sfs], "u", Ts))
        else:
            blocks.append(gain(["e", "ie", "de", "r2", "r1", "v"],
                               [-self.kp, -self.ki, -self.kd, self.mass_ff, self.viscous_ff, sfs], "u", Ts))
        info = {"kp": self.kp, "ki": self.ki, "kd": self.kd, "friction_ff_slope": sfs,
                "left_out": "the constant disturbance_ff; the friction feedforward enters by its slope at the "
                            "operating velocity"}
        return LinearPart(blocks, info)


# the DCARC paper's PID of eq (39): Kp, Kd, Ki from eqs (40)-(41) with k1 = 300, ks = 50,
# gamma5 = 1000; feedforward with the offline estimates theta(0) = (0.1, 0.2, 0.1) in volts
preset("PID", PIDFF, "PID with feedforward, DCARC paper eq (39), Kp=16000 Kd=50 Ki=300000",
       kp=16000.0, kd=50.0, ki=300000.0, mass_ff=0.1, viscous_ff=0.2, coulomb_ff=0.1)

# eq (39) designed on the loop model of every case of dcarc-case1-robust (payload 0-10 kg, B x[0.7, 1.3], a
# 400-800 Hz motor-side mode, a 1-3 kHz current loop) for the least 99th percentile of the error the payload's
# m y_d'' and the cogging leave, under phase margin >= 31.5 deg, gain margin >= 6.3 dB and peak |S| <= 5.7 dB
# on every case (a safety factor on the default limits 30 deg / 6 dB / 6 dB); docs/sweeps.md ("dcarc-case1-robust")
preset("PID-robust", PIDFF, "PID with feedforward (eq (39)) for a stage with a 400-800 Hz mode and a 1-3 kHz current "
       "loop: the default margins on every case of dcarc-case1-robust (docs/sweeps.md)",
       kp=29599.553747947477, kd=66.49684460928464, ki=1203813.2797681359, mass_ff=0.19, viscous_ff=0.2,
       coulomb_ff=0.1)
