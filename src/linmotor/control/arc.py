"""Adaptive robust control of a linear motor with cogging compensation (DCARC paper).

Yao, Hu, Lu, Wang, "Adaptive robust precision motion control of a high-speed industrial
gantry with cogging force compensations", IEEE TCST 2011.

Two controllers share one compiled step function (:func:`arc_step`):

:class:`ARC`
    the state-regressor law of Section III.C, eqs (12)-(22): ``phi`` built from the
    measured position and velocity.
:class:`DCARC`
    the desired-compensation law of Section IV, eqs (24)-(32): ``phi_d`` built from the
    desired trajectory only, with the integration-by-parts adaptation of eqs (36)-(37)
    selectable.

Both use ``theta = [M, B, Af, Ar (2q weights), dn]`` (eq (6)) in the normalized units of
the paper (volts), any number ``q >= 0`` of cogging harmonics of pitch P (eq (3), eq (38)
for q = 3), a selectable friction shape S_f (default ``(2/pi) arctan(1000 v)``), the
discontinuous projection of eqs (9)-(10) in its digital form eq (35)
(:mod:`linmotor.control.projection`) and the robust feedback ``u_s = -ks1 p + u_s2`` with
``u_s2 = -h^2 p / (4 eps)`` of eqs (16), (21)-(22), (27), (30)-(31).

Helpers: :func:`pid_gains_from_dcarc` / :func:`dcarc_gains_from_pid` (eqs (40)-(41)) and
:func:`condition_32` (Remark 2, eq (32)).

Timing of one sample ``t_k`` (see docs/dcarc.md)::

    e_k = y_k - y_d(t_k);  e'_k from the chosen velocity option;  p_k = e'_k + k1 e_k
    theta_k = clip(theta_{k-1} + gamma * int_{t_{k-1}}^{t_k} tau dt)   (eq (35), k >= 1)
    u_k = -phi_k^T theta_k - ks1 p_k - h_k^2 p_k / (4 eps)

The integral over ``[t_{k-1}, t_k]`` is the trapezoidal rule on the values stored at the
previous sample and those of the current one, so ``theta_k`` is used at once in ``u_k``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from ..bounds import LENGTH
from ..components import check_fields, spec
from ..jit import njit
from ..layout import Block, Layout, block
from ..reference.base import RF
from .base import CompiledController, ControlContext, Controller
from .linear import LinearPart, gain, sf_slope, ztf
from .projection import check_bounds, projected_update
from .registry import preset

# ---- array layouts: n = 4 + 2q entries in every block ------------------------------------
#: flags are 1.0 / 0.0; friction_shape is the index in FRICTION_SHAPES; omega = 2 pi / pitch;
#: theta_M_norm = ||theta_max - theta_min|| (eq (21))
PARAMS = Layout("ARCParams", "Ts", "k1", "ks1", "epsilon", "delta_d", "sf_gain", "omega", "harmonics",
                "regressor_desired", "integration_by_parts", "error_difference", "robust", "theta_M_norm",
                "friction_shape", Block("gamma"), Block("theta0"), Block("theta_min"), Block("theta_max"))
#: started: 0.0 until the first sample; e_prev, p_prev, phi_prev, dphi_prev: the previous
#: sample's values (trapezoidal integrals of eq (35) / (37)); phi, dphi, inc: work space
STATE = Layout("ARCState", "started", "e_prev", "p_prev", Block("theta"), Block("phi_prev"), Block("dphi_prev"),
               Block("phi"), Block("dphi"), Block("inc"))
SIGNALS = Layout("ARCSignals", "p", "u_a", "u_s", "u_s2", "de", Block("theta"), header=False)
P, S, G = PARAMS.at, STATE.at, SIGNALS.at

FRICTION_SHAPES = ("arctan", "tanh")
#: the most cogging harmonics of S_r (eq (38)): a magnet pitch has a few harmonics of any size
MAX_HARMONICS = 100
ADAPTATIONS = ("p", "integration_by_parts")
VELOCITIES = ("raw", "error_difference")

# the paper's values (Section V)
PAPER_GAMMA = (1.0, 10.0, 10.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 1000.0)
PAPER_THETA0 = (0.1, 0.2, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
PAPER_THETA_MIN = (0.08, 0.15, 0.08, -0.1, -0.1, -0.1, -0.1, -0.1, -0.1, -0.5)
PAPER_THETA_MAX = (0.20, 0.35, 0.15, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.5)


#: the entries of theta (eq (6)) and of the regressors phi, phi_d (eqs (13), (24)): M, B, Af,
#: then the block Ar: the 2q cogging weights (Ar1s, Ar1c, ...) and dn last (at T.Ar + 2q)
THETA = Layout("Theta", "M", "B", "Af", Block("Ar"), header=False)
T = THETA.at


def theta_names(q: int) -> tuple:
    """Names of the entries of theta for q harmonics: M, B, Af, Ar1s, Ar1c, ..., dn."""
    return THETA.names(Ar=[f"Ar{i}{sc}" for i in range(1, q + 1) for sc in "sc"] + ["dn"])


#: what the entries of theta are, and their units ({u}: the input's unit, V in the DCARC paper)
THETA_MEANING = {"M": ("mass", "{u}/(m/s^2)"), "B": ("viscous coefficient", "{u}/(m/s)"),
                 "Af": ("Coulomb friction", "{u}"), "Ar": ("cogging weight", "{u}"), "dn": ("disturbance", "{u}")}


def theta_unit(name: str) -> str:
    """The unit of the theta entry ``name`` ({u}: the input's unit): M, B, Af, Ar<i>s/c, dn."""
    return THETA_MEANING["Ar" if name.startswith("Ar") else name][1]


#: the units of the signals before theta ({u}: the input's unit)
SIGNAL_UNITS = {"p": "m/s", "u_a": "{u}", "u_s": "{u}", "u_s2": "{u}", "de": "m/s"}


@njit(cache=True, inline="always")
def _shape(v, gain, kind):
    """S_f(v) and dS_f/dv: kind 0 = (2/pi) arctan(gain v), 1 = tanh(gain v)."""
    gv = gain * v
    if kind == 0:
        return 0.6366197723675814 * np.arctan(gv), 0.6366197723675814 * gain / (1.0 + gv * gv)
    th = np.tanh(gv)
    return th, gain * (1.0 - th * th)


@njit(cache=True)
def regressor_desired(yd, vd, ad, jd, p, phi, dphi):
    """phi_d of eq (24) and its exact time derivative (for eq (37)).

    ``phi_d = [-y_d'', -y_d', -S_f(y_d'), -S_r(y_d), 1]``; ``phi_d' = [-y_d''', -y_d'',
    -S_f'(y_d') y_d'', -S_r'(y_d) y_d', 0]``.
    """
    q = int(p[P.harmonics])
    w = p[P.omega]
    sfv, dsfv = _shape(vd, p[P.sf_gain], int(p[P.friction_shape]))
    phi[T.M], dphi[T.M] = -ad, -jd
    phi[T.B], dphi[T.B] = -vd, -ad
    phi[T.Af], dphi[T.Af] = -sfv, -dsfv * ad
    for i in range(q):
        kw = (i + 1) * w
        s, c = np.sin(kw * yd), np.cos(kw * yd)
        phi[T.Ar + 2 * i], dphi[T.Ar + 2 * i] = -s, -kw * c * vd
        phi[T.Ar + 2 * i + 1], dphi[T.Ar + 2 * i + 1] = -c, kw * s * vd
    phi[T.Ar + 2 * q], dphi[T.Ar + 2 * q] = 1.0, 0.0   # dn


@njit(cache=True)
def regressor_state(x1, x2, ad, de, p, phi):
    """phi of eq (13): ``[-x2eq', -x2, -S_f(x2), -S_r(x1), 1]`` with ``x2eq' = y_d'' - k1 e'``."""
    q = int(p[P.harmonics])
    w = p[P.omega]
    sfv, _ = _shape(x2, p[P.sf_gain], int(p[P.friction_shape]))
    phi[T.M] = -(ad - p[P.k1] * de)
    phi[T.B] = -x2
    phi[T.Af] = -sfv
    for i in range(q):
        kw = (i + 1) * w
        phi[T.Ar + 2 * i] = -np.sin(kw * x1)
        phi[T.Ar + 2 * i + 1] = -np.cos(kw * x1)
    phi[T.Ar + 2 * q] = 1.0   # dn


@njit(cache=True)
def arc_step(k, t, y, v, ref, u_prev, p, s, sig):
    """One sample of ARC (eqs (12)-(22)) or DCARC (eqs (24)-(37)); returns u_k [V].

    p-based adaptation (eq (35) with tau = phi p, eqs (18), (24)): trapezoidal integral of
    phi p over [t_{k-1}, t_k]. Integration by parts (eq (37), DCARC only): the integrals of
    phi_d e and phi_d' e by the trapezoidal rule, the boundary term exact.
    """
    Ts, k1 = p[P.Ts], p[P.k1]
    gamma = block(p, P.gamma)
    theta0 = block(p, P.theta0)
    theta = block(s, S.theta)
    phi_prev = block(s, S.phi_prev)
    dphi_prev = block(s, S.dphi_prev)
    phi = block(s, S.phi)
    dphi = block(s, S.dphi)
    inc = block(s, S.inc)
    n = theta.shape[0]
    started = s[S.started] > 0.5
    if not started:
        for i in range(n):
            theta[i] = theta0[i]

    e = y - ref[RF.pos]
    if p[P.error_difference] > 0.5 and started:
        de = (e - s[S.e_prev]) / Ts          # differencing the tracking error itself
    else:
        de = v - ref[RF.vel]                      # raw: backward difference of y against y_d'(t_k)
    pk = de + k1 * e                         # eq (12)

    if p[P.regressor_desired] > 0.5:
        regressor_desired(ref[RF.pos], ref[RF.vel], ref[RF.acc], ref[RF.jerk], p, phi, dphi)
    else:
        regressor_state(y, ref[RF.vel] + de, ref[RF.acc], de, p, phi)
        for i in range(n):
            dphi[i] = 0.0

    if started:                              # eq (35): update theta at t_k from [t_{k-1}, t_k]
        h2 = 0.5 * Ts
        ep = s[S.e_prev]
        pp = s[S.p_prev]
        if p[P.integration_by_parts] > 0.5:  # eq (37)
            for i in range(n):
                a = k1 * h2 * (phi_prev[i] * ep + phi[i] * e)
                b = phi[i] * e - phi_prev[i] * ep
                c = h2 * (dphi_prev[i] * ep + dphi[i] * e)
                inc[i] = gamma[i] * (a + b - c)
        else:                                # eq (35) with tau = phi p
            for i in range(n):
                inc[i] = gamma[i] * h2 * (phi_prev[i] * pp + phi[i] * pk)
        projected_update(theta, inc, block(p, P.theta_min), block(p, P.theta_max))

    ua = 0.0
    nphi2 = 0.0
    for i in range(n):
        ua -= phi[i] * theta[i]              # eq (14) / (24)
        nphi2 += phi[i] * phi[i]
    us1 = -p[P.ks1] * pk                     # eq (16) / (27)
    us2 = 0.0
    if p[P.robust] > 0.5:
        h = p[P.theta_M_norm] * math.sqrt(nphi2) + p[P.delta_d]   # eq (21) / (31)
        us2 = -h * h * pk / (4.0 * p[P.epsilon])                  # eq (22) / (30)

    for i in range(n):
        phi_prev[i] = phi[i]
        dphi_prev[i] = dphi[i]
        sig[G.theta + i] = theta[i]
    s[S.e_prev] = e
    s[S.p_prev] = pk
    s[S.started] = 1.0
    sig[G.p] = pk
    sig[G.u_a] = ua
    sig[G.u_s] = us1 + us2
    sig[G.u_s2] = us2
    sig[G.de] = de
    return ua + us1 + us2


#: the vectors that harmonics sizes together
SIZED = ("theta0", "theta_min", "theta_max", "gamma")


def resize_theta(vector, q: int) -> tuple:
    """A theta-sized vector of a preset (M, B, Af, one value for every cogging weight, dn) for ``q``
    harmonics: its M, B, Af and dn entries, and its cogging value in each of the 2q weights."""
    v = tuple(float(x) for x in vector)
    cog = v[3] if len(v) > 4 else 0.0
    return v[:3] + (cog,) * (2 * q) + v[-1:]


def _as_tuple(name, value):
    try:
        return tuple(float(x) for x in value)
    except TypeError:
        raise ValueError(f"{name} = {value!r} is invalid: accepted is a list of numbers") from None


#: the doc of the regressor field (DCARC: phi_d of the desired trajectory, ARC: phi of the state)
_REGRESSOR = spec(choices=("state", "desired"), doc="phi of the measured state (ARC, eq (13)) or phi_d of the "
                  "desired trajectory (DCARC, eq (24))")


@dataclass(frozen=True)
class _AdaptiveRobust(Controller):
    """Common description of ARC and DCARC (see the subclasses)."""

    k1: float = field(default=300.0, metadata=spec("1/s", gt=0.0, doc="gain of p = e' + k1 e, eq (12)"))
    ks1: float = field(default=50.0, metadata=spec("V/(m/s)", ge=0.0, force=True,
                                                   doc="linear robust gain of u_s1 = -ks1 p, eqs (16), (27)"))
    gamma: tuple = field(default=PAPER_GAMMA, metadata=spec(
        item=float, force=True, check=False,
        doc="adaptation rates, the diagonal of Gamma: 4 + 2 harmonics entries >= 0 (0 freezes an estimate)"))
    theta0: tuple = field(default=PAPER_THETA0, metadata=spec(
        item=float, force=True, check=False, doc="theta_hat(0) = [M, B, Af, Ar (2 harmonics), dn], eq (6), in "
                                                 "V/(m/s^2), V/(m/s), V, V, V; inside the bounds"))
    theta_min: tuple = field(default=PAPER_THETA_MIN, metadata=spec(
        item=float, force=True, check=False, doc="lower bounds of theta, eq (7)"))
    theta_max: tuple = field(default=PAPER_THETA_MAX, metadata=spec(
        item=float, force=True, check=False, doc="upper bounds of theta, eq (7), above theta_min"))
    harmonics: int = field(default=3, metadata=spec(integer=True, ge=0, le=MAX_HARMONICS,
                                                    doc="number q of cogging harmonics in S_r, eqs (3), (38)"))
    pitch: float = field(default=0.05, metadata=spec("m", gt=0.0, limit={"gt": 0.0, "le": LENGTH},
                                                     doc="magnet pitch P of S_r"))
    sf_gain: float = field(default=1000.0, metadata=spec("s/m", gt=0.0, doc="gain of the friction shape S_f"))
    friction_shape: str = field(default="arctan", metadata=spec(
        choices=FRICTION_SHAPES, doc="S_f(v) = (2/pi) arctan(sf_gain v) (the paper's) or tanh(sf_gain v)"))
    epsilon: float = field(default=2.0, metadata=spec("V m/s", gt=0.0, force=True,
                                                      doc="epsilon of u_s2 = -h^2 p / (4 epsilon), eqs (22), (30)"))
    delta_d: float = field(default=0.15, metadata=spec("V", ge=0.0, force=True,
                                                       doc="bound delta_d of the disturbance, eq (8)"))
    robust: bool = field(default=True, metadata=spec(doc="include u_s2, eqs (22), (30) (false: u_s = -ks1 p)"))
    adaptation: str = field(default="p", metadata=spec(
        choices=ADAPTATIONS, doc="eq (35) with tau = phi p, or eq (37) (DCARC only, free of the velocity)"))
    velocity: str = field(default="raw", metadata=spec(
        choices=VELOCITIES, doc="e' = v - y_d'(t_k), or the tracking error differenced (e_k - e_(k-1))/Ts"))
    name: str = "DCARC"
    regressor: str = field(default="desired", repr=False, metadata=_REGRESSOR)

    def __post_init__(self):
        check_fields(self)
        q = self.harmonics
        if self.regressor == "state" and self.adaptation == "integration_by_parts":
            raise ValueError(
                "adaptation = 'integration_by_parts' is invalid for the state regressor (ARC): "
                "accepted is 'p' (eq (37) needs phi_d, which depends on the desired trajectory only)"
            )
        n = 4 + 2 * q
        names = theta_names(q)
        vectors = {attr: _as_tuple(attr, getattr(self, attr)) for attr in SIZED}
        for attr, val in vectors.items():   # a preset's own vector (the very object, not the user's) follows harmonics
            if len(val) != n and any(getattr(self, attr) is d for d in _PRESET_VECTORS):
                vectors[attr] = resize_theta(val, q)
        wrong = [a for a in SIZED if len(vectors[a]) != n]
        if wrong:
            got = ", ".join(f"{a} {len(vectors[a])}" for a in SIZED)
            raise ValueError(
                f"harmonics = {q} is invalid with the {' and '.join(wrong)} given: accepted is 4 + 2*harmonics = {n} "
                f"numbers in each of theta0, theta_min, theta_max and gamma ({', '.join(names)}); got {got}"
            )
        for attr, val in vectors.items():
            raw = getattr(self, attr)
            if not (isinstance(raw, tuple) and raw == val):   # a preset's own object stays itself
                object.__setattr__(self, attr, val)
        for i, g in enumerate(self.gamma):
            if not (math.isfinite(g) and g >= 0.0):
                raise ValueError(
                    f"gamma[{i}] ({names[i]}) = {g!r} is invalid: accepted is a finite adaptation rate >= 0"
                )
        check_bounds(self.theta0, self.theta_min, self.theta_max, names)

    # ---- description -----------------------------------------------------------------
    @property
    def n_params(self) -> int:
        return 4 + 2 * self.harmonics

    @property
    def theta_names(self) -> tuple:
        return theta_names(self.harmonics)

    @property
    def theta_M(self) -> np.ndarray:
        """theta_max - theta_min (eq (21))."""
        return np.asarray(self.theta_max) - np.asarray(self.theta_min)

    def robust_gain(self, phi_norm: float) -> float:
        """The gain h^2/(4 eps) of u_s2 (eqs (22), (30)) for a regressor norm ||phi||."""
        h = float(np.linalg.norm(self.theta_M)) * phi_norm + self.delta_d
        return h * h / (4.0 * self.epsilon) if self.robust else 0.0

    def compile(self, ctx: ControlContext) -> CompiledController:
        n = self.n_params
        p = PARAMS.pack(
            Ts=ctx.Ts, k1=self.k1, ks1=self.ks1, epsilon=self.epsilon, delta_d=self.delta_d, sf_gain=self.sf_gain,
            omega=2.0 * math.pi / self.pitch, harmonics=self.harmonics,
            regressor_desired=1.0 if self.regressor == "desired" else 0.0,
            integration_by_parts=1.0 if self.adaptation == "integration_by_parts" else 0.0,
            error_difference=1.0 if self.velocity == "error_difference" else 0.0,
            robust=1.0 if self.robust else 0.0, theta_M_norm=float(np.linalg.norm(self.theta_M)),
            friction_shape=FRICTION_SHAPES.index(self.friction_shape),
            gamma=self.gamma, theta0=self.theta0, theta_min=self.theta_min, theta_max=self.theta_max)
        zero = np.zeros(n)
        s = STATE.pack(started=0.0, e_prev=0.0, p_prev=0.0, theta=self.theta0, phi_prev=zero, dphi_prev=zero,
                       phi=zero, dphi=zero, inc=zero)
        return CompiledController(arc_step, p, s, SIGNALS.names(theta=self.theta_names), params_layout=PARAMS,
                                  state_layout=STATE, signals_layout=SIGNALS,
                                  signal_units={**SIGNAL_UNITS, **{k: theta_unit(k) for k in self.theta_names}})

    def linear_model(self, Ts: float, velocity: float) -> LinearPart:
        """The law with the physical-parameter estimates frozen at theta(0), the disturbance
        estimate's adaptation as the integral of p that eqs (40)-(41) identify with a PID's integral,
        and the robust gain at the operating point (``y_d' = velocity``, ``y_d'' = 0``)."""
        th = np.asarray(self.theta0, float)
        n = self.n_params
        g5 = float(self.gamma[n - 1])
        sfs = sf_slope(self.sf_gain, velocity, self.friction_shape)
        q = self.harmonics
        # robust gain h^2/(4 eps) of u_s2 (eqs (21)-(22), (30)-(31)) at the operating point:
        # ||phi|| with y_d' = v, y_d'' = 0, the cogging sin/cos pairs of unit norm each
        phin = math.sqrt(velocity ** 2 + (2 / math.pi * math.atan(self.sf_gain * velocity)) ** 2 + q + 1.0)
        g2 = self.robust_gain(phin)
        ks = self.ks1 + g2
        blocks = [gain(["y", "r0"], [1, -1], "e", Ts)]
        if self.velocity == "raw":
            blocks.append(gain(["v", "r1"], [1, -1], "de", Ts))
        else:  # the tracking error differenced
            blocks.append(ztf([1.0 / Ts, -1.0 / Ts], [1.0, 0.0], "e", "de", Ts))
        blocks.append(gain(["de", "e"], [1, self.k1], "p", Ts))                     # eq (12)
        if not g5:            # gamma_5 = 0 freezes theta_5 too
            blocks.append(gain(["p"], [0.0], "th5", Ts))
        elif self.adaptation == "integration_by_parts":
            # eq (37) with phi_5 = 1: theta_5 = gamma_5 (k1 trapezoidal int e + e), int e' dt = e exactly
            h = 0.5 * Ts * self.k1
            blocks.append(ztf([g5 * (h + 1.0), g5 * (h - 1.0)], [1.0, -1.0], "e", "th5", Ts))
        else:                 # eq (35) with tau = phi p: theta_5 integrates p by the trapezoidal rule
            blocks.append(ztf([0.5 * Ts * g5, 0.5 * Ts * g5], [1.0, -1.0], "p", "th5", Ts))
        if self.regressor == "desired":   # DCARC, eq (24): -phi_d^T theta with theta_1..3 frozen
            blocks.append(gain(["r2", "r1", "th5", "p"], [th[0], th[1] + th[2] * sfs, -1.0, -ks], "u", Ts))
        else:                             # ARC, eq (13)-(14): phi from the measured velocity x2 = y_d' + e'
            a = th[1] + th[2] * sfs
            blocks.append(gain(["r2", "de", "r1", "th5", "p"], [th[0], -th[0] * self.k1 + a, a, -1.0, -ks], "u", Ts))
        info = {"k1": self.k1, "ks1": self.ks1, "robust_gain": g2, "ks_effective": ks, "gamma5": g5,
                "pid_equivalent": pid_gains_from_dcarc(self.k1, ks, g5),
                "frozen": "theta_1..theta_4 (M, B, Af, cogging) at theta(0); projection inactive"}
        return LinearPart(blocks, info)


@dataclass(frozen=True)
class DCARC(_AdaptiveRobust):
    """Desired compensation ARC with cogging compensation, DCARC paper Section IV.

    Implements eq (12) (p = e' + k1 e), eq (24) (u_a = -phi_d^T theta_hat, tau = phi_d p),
    eq (27) (u_s1 = -ks1 p), eqs (30)-(31) (u_s2 = -h'^2 p/(4 eps), h' = ||theta_M|| ||phi_d||
    + delta_d), eqs (9)-(10) in the digital form eq (35), and, with
    ``adaptation='integration_by_parts'``, eqs (36)-(37). The regressor is eq (24)'s
    ``phi_d = [-y_d'', -y_d', -S_f(y_d'), -S_r(y_d), 1]`` with S_r of eq (3)/(38).

    Parameters
    ----------
    k1 : float
        Gain of p = e' + k1 e [1/s], > 0 (paper: 300).
    ks1 : float
        Linear robust gain [V/(m/s)], >= 0 (paper: k_s = 500 x 0.1 = 50). See
        :func:`condition_32` for the gain condition (32).
    gamma : sequence of 4 + 2q floats
        Diagonal of Gamma, >= 0 (a zero freezes that estimate at theta0).
    theta0, theta_min, theta_max : sequences of 4 + 2q floats
        theta_hat(0) and the bounds of eq (7): theta_min < theta_max, theta0 inside.
    harmonics : int
        Number q >= 0 of cogging harmonics in S_r.
    pitch : float
        Magnet pitch P [m], > 0.
    sf_gain : float
        Gain of S_f [s/m], > 0.
    friction_shape : {'arctan', 'tanh'}
        S_f(v) = (2/pi) arctan(sf_gain v) (the paper's) or tanh(sf_gain v).
    epsilon : float
        epsilon of eq (29)/(30) [V m/s], > 0.
    delta_d : float
        Bound delta_d of |d~| (eq (8)) [V], >= 0.
    robust : bool
        Include u_s2 (eq (30)); False leaves u_s = -ks1 p.
    adaptation : {'p', 'integration_by_parts'}
        Eq (35) with tau = phi_d p, or eq (37) (free of the velocity measurement).
    velocity : {'raw', 'error_difference'}
        e' = v - y_d'(t_k) (v is the backward difference of y: the velocity at t_k - Ts/2),
        or e' = (e_k - e_{k-1})/Ts (the error differenced: y and y_d at the same instants).

    Signals (:data:`SIGNALS`): p, u_a, u_s (= u_s1 + u_s2), u_s2, de (the e' used), then the
    theta entries (M, B, Af, Ar1s, Ar1c, ..., dn).
    """

    regressor: str = field(default="desired", repr=False, metadata=_REGRESSOR)


@dataclass(frozen=True)
class ARC(_AdaptiveRobust):
    """ARC with the state regressor, DCARC paper Section III.C.

    Implements eq (12), eq (13)'s phi = [-x2eq', -x2, -S_f(x2), -S_r(x1), 1] with x2eq' =
    y_d'' - k1 e', eq (14) (u_a = -phi^T theta_hat), eq (16) (u_s1 = -k2 p, here ``ks1``),
    eq (18) (tau = phi p), eqs (21)-(22) (u_s2 = -h^2 p/(4 eps), h = ||theta_M|| ||phi|| +
    delta_d), eqs (9)-(10) as eq (35). x1 is the measured position y, x2 = y_d' + e' the
    velocity of the chosen velocity option. Only ``adaptation='p'`` is accepted. Other
    parameters as :class:`DCARC`.
    """

    name: str = "ARC"
    regressor: str = field(default="state", repr=False, metadata=_REGRESSOR)


# ---- helpers -----------------------------------------------------------------------------
def pid_gains_from_dcarc(k1: float, ks: float, gamma5: float) -> dict:
    """PID gains equivalent to DCARC's (eqs (40)-(41)): Kd = ks, Ki = gamma5 k1, Kp = Ki/k1 + Kd k1.

    ``pid_gains_from_dcarc(300, 50, 1000)`` gives Kp = 16000, Kd = 50, Ki = 300000.
    """
    V.positive("k1", k1)
    V.nonnegative("ks", ks)
    V.nonnegative("gamma5", gamma5)
    ki = gamma5 * k1
    return {"kp": ki / k1 + ks * k1, "ki": ki, "kd": float(ks)}


def dcarc_gains_from_pid(kp: float, ki: float, kd: float, root: str = "larger") -> dict:
    """Inverse of :func:`pid_gains_from_dcarc`: k1 solves Kd k1^2 - Kp k1 + Ki = 0 (eq (41)).

    ``root='larger'`` (default) or ``'smaller'`` picks one of the two solutions (300 or 20
    for the paper's PID). Raises ValueError if Kp^2 < 4 Kd Ki (no real k1).
    """
    V.positive("kp", kp)
    V.nonnegative("ki", ki)
    V.positive("kd", kd)
    V.choice("root", root, ("larger", "smaller"))
    disc = kp * kp - 4.0 * kd * ki
    if disc < 0:
        raise ValueError(
            f"kp = {kp!r} is invalid for ki = {ki!r}, kd = {kd!r}: accepted is kp^2 >= 4 kd ki "
            "(eq (41) has a real k1 only then)"
        )
    r = math.sqrt(disc)
    k1 = (kp + r) / (2 * kd) if root == "larger" else (kp - r) / (2 * kd)
    if k1 <= 0:
        raise ValueError(f"root = {root!r} is invalid for these gains: it gives k1 = {k1!r}, accepted is k1 > 0")
    return {"k1": k1, "ks": float(kd), "gamma5": ki / k1}


@dataclass(frozen=True)
class Condition32:
    """The outcome of :func:`condition_32`."""

    holds: bool
    ks1: float
    ks1_required: float       # the right-hand side of (32), worst case over the box and g_f, g_r
    worst_theta: tuple        # (theta1, theta2, theta3) where the worst case occurs
    worst_gf: float
    gr_bound: float           # bound on |theta_4b^T g_r|

    def __str__(self):
        verdict = "holds" if self.holds else "does NOT hold"
        return (f"condition (32) {verdict}: ks1 = {self.ks1:g} vs required {self.ks1_required:.4g} "
                f"(worst at theta1..3 = {self.worst_theta}, g_f = {self.worst_gf:g}, |theta4b^T g_r| <= {self.gr_bound:.4g})")


def condition_32(ks1: float, k1: float, k2: float, theta_min, theta_max=None, *, harmonics: int = 3,
                 pitch: float = 0.05, sf_gain: float = 1000.0, friction_shape: str = "arctan") -> Condition32:
    """Evaluate condition (32) of Remark 2 on ks1 for parameters in a box.

    ``ks1 >= k2 + th1 k1 - th2 - th3 g_f + (th2 k1 + th3 k1 g_f + |th4b^T g_r|)^2 / (2 th1 k1^3)``
    must hold for every theta in ``[theta_min, theta_max]`` (give one theta as
    ``theta_min`` alone for a point) and every mean-value slope ``g_f`` in ``[0, max S_f']``
    and ``g_r`` of eq (26). The right-hand side is convex in each of th1 > 0, th2, th3 and
    g_f, so its maximum over the box is at a vertex; ``|th4b^T g_r| <= sum_i (2 pi i/P)
    max ||(A_ris, A_ric)||`` over the box (max |dF_r/dx|).
    """
    V.nonnegative("ks1", ks1)
    V.positive("k1", k1)
    V.nonnegative("k2", k2)
    q = V.integer("harmonics", harmonics, minimum=0)
    V.positive("pitch", pitch)
    V.positive("sf_gain", sf_gain)
    V.choice("friction_shape", friction_shape, FRICTION_SHAPES)
    n = 4 + 2 * q
    lo = np.array(V.finite_array("theta_min", theta_min, length=n))
    hi = lo.copy() if theta_max is None else np.array(V.finite_array("theta_max", theta_max, length=n))
    if np.any(lo > hi):
        i = int(np.argmax(lo > hi))
        raise ValueError(f"theta_min[{i}] = {float(lo[i])!r} is invalid: accepted is a number <= theta_max[{i}] = {float(hi[i])!r}")
    if lo[T.M] <= 0:
        raise ValueError(f"theta_min[0] (M) = {float(lo[T.M])!r} is invalid: accepted is a mass > 0")
    gfmax = sf_gain * (2.0 / math.pi if friction_shape == "arctan" else 1.0)
    gr = 0.0
    for i in range(q):
        a = max(abs(lo[T.Ar + 2 * i]), abs(hi[T.Ar + 2 * i]))
        b = max(abs(lo[T.Ar + 2 * i + 1]), abs(hi[T.Ar + 2 * i + 1]))
        gr += 2 * math.pi * (i + 1) / pitch * math.hypot(a, b)
    best = (-math.inf, None, None)
    for th1, th2, th3, gf in itertools.product((lo[T.M], hi[T.M]), (lo[T.B], hi[T.B]), (lo[T.Af], hi[T.Af]),
                                               (0.0, gfmax)):
        rhs = k2 + th1 * k1 - th2 - th3 * gf + (th2 * k1 + th3 * k1 * gf + gr) ** 2 / (2 * th1 * k1 ** 3)
        if rhs > best[0]:
            best = (rhs, (float(th1), float(th2), float(th3)), gf)
    return Condition32(holds=bool(ks1 >= best[0]), ks1=float(ks1), ks1_required=float(best[0]),
                       worst_theta=best[1], worst_gf=float(best[2]), gr_bound=float(gr))


# ---- presets -------------------------------------------------------------------------
#: the faster variant beyond the paper (see docs/dcarc.md): velocity-timing fix, eq (37),
#: faster mass / friction adaptation
FAST_GAMMA = (100.0, 10.0, 10.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 1000.0)


_DCARC2_GAMMA = PAPER_GAMMA[:3] + (0.0,) * 6 + PAPER_GAMMA[9:]  # cogging rates 0
#: the presets' own vectors (for q = 3): left to the preset with another ``harmonics``, they are
#: resized (:func:`resize_theta`); a vector the user wrote (another object, even if equal) must
#: have the size harmonics asks for
_PRESET_VECTORS = (PAPER_GAMMA, PAPER_THETA0, PAPER_THETA_MIN, PAPER_THETA_MAX, FAST_GAMMA, _DCARC2_GAMMA)

preset("ARC", ARC, "ARC with state regressor, DCARC paper eqs (12)-(22), paper's DCARC1 settings")
preset("DCARC1", DCARC, "DCARC with cogging compensation, DCARC paper Section V (eqs (24)-(35))")
preset("DCARC2", DCARC, "DCARC without cogging compensation (cogging rates 0), DCARC paper Section V",
       gamma=_DCARC2_GAMMA)
preset("DCARC1-fast", DCARC,
       "DCARC1 beyond the paper: error-differenced velocity, eq (37) adaptation, gamma_M = 100",
       gamma=FAST_GAMMA, velocity="error_difference", adaptation="integration_by_parts")
