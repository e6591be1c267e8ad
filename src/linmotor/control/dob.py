"""Classical linear disturbance observer (DOB) and the PADOB paper's DOB baselines.

The DOB of the PADOB paper's Fig. 2, eqs (3)-(8), in the standard implementable form::

    tau_hat = Q(s)[u] - Q(s) Pn(s)^-1 [x],    Pn(s) = 1/(Mn s + Bn) (input -> velocity)

so that, from *position*, ``Q(s) Pn^-1(s) = Q(s) (Mn s^2 + Bn s)``, proper because Q has a
relative degree >= 2. In the nominal case (and noise free) ``tau_hat = Q[tau]`` with
``tau = u - Mn x'' - Bn x'`` (eq (8)) = ``dM x'' + dB x' + a(x) + b sgn(x')`` (eq (11)).

Discretization at the sample period Ts (both filters designed by ``scipy.signal``):

* the **u path** ``Q(s)`` by ``cont2discrete(..., 'zoh')``: the applied input really is
  held over each interval, so the ZOH equivalent is exact. Q is strictly proper, so the
  discrete filter has ``b[0] = 0``: after the filter has been advanced with ``u_{k-1}`` (the
  input applied over ``[t_{k-1}, t_k)``, the ``u_prev`` of the step) its next output,
  ``zi[0]``, is exactly ``Q[u](t_k)``. This aligns the u path with the position ``y_k``
  sampled at the same instant (no one-sample lag of u against x).
* the **x path** ``Q(s)(Mn s^2 + Bn s)`` by ``cont2discrete(..., 'bilinear')`` (Tustin) of
  the sampled position ``y_k``: the position is a smooth signal, not a held one, and
  Tustin's trapezoidal rule introduces no half-sample delay (a ZOH equivalent would treat x
  as a staircase). Its state starts at the steady state of the first measured position.

Controllers (presets):

``DOB``
    eq (14) with the DOB: ``u = Mn xd'' + Bn xd' - K0 S - Mn lambda e' + tau_hat``,
    ``S = e' + lambda e``, ``e = x - x_d``.
``PI-DOB``
    the Section IV baseline "PI controller with a classical linear DOB": the same law with a
    PI action on the composite error, ``- K0 S - KI int S dt`` (the paper gives no PI
    structure; see docs/assumptions.md (PADOB section)).

The desired velocity entering ``e'`` is taken at ``t_k - Ts/2`` (``xd' - Ts/2 xd''``) to
match the backward-difference velocity estimate, which is the mean velocity over the last
interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from ..components import check_fields, spec
from ..jit import njit
from ..kernels import iir_step
from ..layout import Block, Layout, block
from ..reference.base import RF
from .base import CompiledController, ControlContext, Controller
from .linear import LinearPart, gain, integrator, zinv, ztf
from .registry import preset

__all__ = ["FILTER", "FILTER_STATE", "QFilter", "DOBController", "design_dob_filters", "dob_block", "pack_dob",
           "sensitivity"]


# --------------------------------------------------------------------------------------
# Q-filter design
# --------------------------------------------------------------------------------------
#: the kinds of Q-filter
Q_KINDS = ("binomial", "butterworth", "custom")
#: the highest Q-filter order: polynomial (transfer-function) coefficients of higher orders
#: lose most of their digits when discretized
MAX_Q_ORDER = 8
#: the accepted values of ``velocity`` (DOB, PI-DOB, PADOB)
VELOCITY_MODES = ("half_sample", "raw")


@dataclass(frozen=True)
class QFilter:
    """Low-pass Q-filter of the DOB.

    Parameters
    ----------
    kind : {'binomial', 'butterworth', 'custom'}
        ``binomial``: ``1/(tau s + 1)^order`` with ``tau = 1/(2 pi bandwidth)`` (every pole at
        the bandwidth); ``butterworth``: ``scipy.signal.butter(order, 2 pi bandwidth,
        analog=True)``; ``custom``: ``num``/``den`` polynomial coefficients in s (descending).
    order : int
        Filter order (= relative degree for binomial and Butterworth), >= 2.
    bandwidth : float
        Pole (binomial) or -3 dB (Butterworth) frequency [Hz], > 0 and below Nyquist.
    num, den : tuple of float
        Only for ``kind='custom'``; DC gain must be 1, relative degree >= 2.
    """

    kind: str = "binomial"
    order: int = 3
    bandwidth: float = 100.0
    num: tuple | None = None
    den: tuple | None = None

    def __post_init__(self):
        V.choice("q_kind", self.kind, Q_KINDS)
        if self.kind == "custom":
            if self.num is None or self.den is None:
                raise ValueError("q_num/q_den = None is invalid: accepted is two coefficient lists for kind='custom'")
            num = np.trim_zeros(V.finite_array("q_num", self.num), "f")
            den = np.trim_zeros(V.finite_array("q_den", self.den), "f")
            if den.size == 0 or num.size == 0:
                raise ValueError(f"q_den = {self.den!r} is invalid: accepted is a nonzero polynomial")
            rd = den.size - num.size
            if rd < 2:
                raise ValueError(
                    f"Q relative degree = {rd} (num={self.num!r}, den={self.den!r}) is invalid: "
                    "accepted is a relative degree >= 2 (Q Pn^-1 from position must be proper)")
            if not math.isclose(num[-1] / den[-1], 1.0, rel_tol=1e-9):
                raise ValueError(f"Q DC gain = {num[-1] / den[-1]!r} is invalid: accepted is 1")
            object.__setattr__(self, "num", tuple(float(x) for x in num))
            object.__setattr__(self, "den", tuple(float(x) for x in den))
        else:
            V.integer("q_order", self.order, minimum=0)
            if not 2 <= self.order <= MAX_Q_ORDER:
                raise ValueError(
                    f"q_order = {self.order!r} is invalid: accepted is an integer from 2 to {MAX_Q_ORDER} "
                    "(Q needs a relative degree >= 2 so that Q Pn^-1 from position is proper; above "
                    f"{MAX_Q_ORDER} the transfer-function coefficients are too ill-conditioned to discretize)")
            V.positive("q_bandwidth", self.bandwidth)

    @property
    def relative_degree(self) -> int:
        if self.kind == "custom":
            return len(self.den) - len(self.num)
        return int(self.order)

    @property
    def n(self) -> int:
        """Denominator degree (the number of filter states)."""
        return len(self.den) - 1 if self.kind == "custom" else int(self.order)

    def tf(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time ``(num, den)`` of Q(s), descending powers of s, ``den[0] = 1``."""
        from scipy import signal  # slow to import: only when a filter is designed

        if self.kind == "custom":
            num, den = np.array(self.num), np.array(self.den)
        elif self.kind == "binomial":
            w = 2.0 * math.pi * self.bandwidth
            den = np.array([1.0])
            for _ in range(self.order):
                den = np.polymul(den, [1.0 / w, 1.0])
            num = np.array([1.0])
        else:
            num, den = signal.butter(self.order, 2.0 * math.pi * self.bandwidth, analog=True)
        return num / den[0], den / den[0]

    def check_nyquist(self, Ts: float) -> None:
        """ValueError if the bandwidth is at or above the Nyquist frequency 1/(2 Ts)."""
        nyq = 0.5 / Ts
        if self.kind != "custom" and not self.bandwidth < nyq:
            raise ValueError(
                f"q_bandwidth = {self.bandwidth!r} Hz is invalid: accepted is a bandwidth > 0 and below "
                f"the Nyquist frequency {nyq:g} Hz (Ts = {Ts:g} s)")


def _pad(b: np.ndarray, n: int) -> np.ndarray:
    b = np.atleast_1d(np.squeeze(np.asarray(b, float)))
    return np.concatenate((np.zeros(n + 1 - b.size), b)) if b.size < n + 1 else b


def design_dob_filters(q: QFilter, Mn: float, Bn: float, Ts: float) -> dict:
    """Discrete DOB filters at Ts: ``{'bu','au','bx','ax','n'}`` (each of length n+1, a[0] = 1).

    ``bu/au``: ZOH equivalent of Q(s) (u path); ``bx/ax``: Tustin equivalent of
    ``Q(s)(Mn s^2 + Bn s)`` (x path, position in metres -> force).
    """
    from scipy import signal  # slow to import: only when a filter is designed

    V.positive("Mn", Mn)
    V.nonnegative("Bn", Bn)
    V.positive("Ts", Ts)
    q.check_nyquist(Ts)
    num, den = q.tf()
    n = den.size - 1
    bu, au, _ = signal.cont2discrete((num, den), Ts, method="zoh")
    numx = np.polymul(num, [Mn, Bn, 0.0])
    bx, ax, _ = signal.cont2discrete((numx, den), Ts, method="bilinear")
    bu, au, bx, ax = (_pad(c, n) for c in (bu, au, bx, ax))
    bu, au = bu / au[0], au / au[0]
    bx, ax = bx / ax[0], ax / ax[0]
    for name, a in (("u path", au), ("x path", ax)):
        if n and np.max(np.abs(np.roots(a))) >= 1.0:
            raise ValueError(f"Q-filter {q!r} discretized at Ts = {Ts:g} s is unstable ({name}): accepted is a stable Q")
    return {"bu": bu, "au": au, "bx": bx, "ax": ax, "n": n}


#: the DOB's filters (``n + 1`` coefficients each, ``a[0] = 1``): what :func:`dob_block` reads;
#: ``bxd``: the x path's numerator divided by ``1 - z^-1`` (its zero at z = 1, the s of Pn^-1), the
#: filter of the position's increments that the single-precision C export runs instead (docs/deploy.md)
FILTER = Layout("DOBFilter", Block("bu"), Block("au"), Block("bx"), Block("ax"), Block("bxd"))
#: the filters' states (``n`` each): u path, x path; ``y_hi + y_lo``: the last position as two
#: floats (the single-precision C export's increments; unused here)
FILTER_STATE = Layout("DOBFilterState", "y_hi", "y_lo", Block("zu"), Block("zx"))
F, FS = FILTER.at, FILTER_STATE.at


def increment_numerator(bx: np.ndarray) -> np.ndarray:
    """``bxd`` with ``bx(z) = (1 - z^-1) bxd(z)`` (``n + 1`` entries, the last 0): the x path as a
    filter of the position's increments ``y_k - y_{k-1}``."""
    bx = np.asarray(bx, float)
    out = np.zeros(bx.size)
    acc = 0.0
    for i in range(bx.size - 1):
        acc += bx[i]
        out[i] = acc
    return out


def pack_dob(f: dict, y0: float) -> tuple[np.ndarray, np.ndarray]:
    """The :data:`FILTER` array of the filters ``f`` and the :data:`FILTER_STATE` array (the x path
    at the steady state of the position ``y0``) that :func:`dob_block` reads."""
    from scipy import signal  # slow to import: only when a filter is designed

    n = f["n"]
    p = FILTER.pack(bu=f["bu"], au=f["au"], bx=f["bx"], ax=f["ax"], bxd=increment_numerator(f["bx"]))
    zx = signal.lfilter_zi(f["bx"], f["ax"]) * y0 if n else np.zeros(0)
    hi = float(np.float32(y0))
    s = FILTER_STATE.pack(y_hi=hi, y_lo=float(np.float32(y0 - hi)), zu=np.zeros(n), zx=zx)
    return p, s


@njit(cache=True)
def dob_block(y, u_prev, p, s):
    """DOB output tau_hat at t_k (eq (7) filtered by Q): ``Q[u](t_k) - Q Pn^-1 [y](t_k)``.

    ``p`` is a :data:`FILTER` array, ``s`` a :data:`FILTER_STATE` array (a controller passes
    the views ``block(p, P.dob)``, ``block(s, S.dob)`` of its own arrays).
    """
    bu = block(p, F.bu)
    au = block(p, F.au)
    bx = block(p, F.bx)
    ax = block(p, F.ax)
    zu = block(s, FS.zu)
    zx = block(s, FS.zx)
    n = zu.shape[0]
    iir_step(u_prev, bu, au, zu)          # advance with u_{k-1}; b[0] = 0 so zu[0] = Q[u](t_k)
    qu = zu[0] if n > 0 else u_prev
    qx = iir_step(y, bx, ax, zx)
    return qu - qx


# --------------------------------------------------------------------------------------
# DOB and PI-DOB controllers
# --------------------------------------------------------------------------------------
#: half_sample: 1/2 with ``velocity = 'half_sample'``, else 0; dob: a :data:`FILTER` array
PARAMS = Layout("DOBParams", "Ts", "Mn", "Bn", "K0", "lam", "KI", "half_sample", Block("dob"))
#: int_S: int S dt (PI-DOB); dob: a :data:`FILTER_STATE` array
STATE = Layout("DOBState", "int_S", Block("dob"))
SIGNALS = Layout("DOBSignals", "tau_hat", "S", "int_S", header=False)
#: the signals' units ({u}: the run's input unit, N in the PADOB paper's scenarios)
SIGNAL_UNITS = {"tau_hat": "{u}", "S": "m/s", "int_S": "m"}
P, S, G = PARAMS.at, STATE.at, SIGNALS.at


@njit(cache=True)
def dob_step(k, t, y, v, ref, u_prev, p, s, sig):
    """eq (14) + DOB (+ integral of S for PI-DOB): u = Mn xd'' + Bn xd' - K0 S - Mn lam e' - KI int S + tau_hat."""
    Ts = p[P.Ts]
    Mn = p[P.Mn]
    lam = p[P.lam]
    tau_hat = dob_block(y, u_prev, block(p, P.dob), block(s, S.dob))
    e = y - ref[RF.pos]
    de = v - (ref[RF.vel] - p[P.half_sample] * Ts * ref[RF.acc])  # half_sample = 1/2: xd' at t_k - Ts/2, where v is
    Sk = de + lam * e                                   # S of eq (14)
    s[S.int_S] += Ts * Sk
    u = Mn * ref[RF.acc] + p[P.Bn] * ref[RF.vel] - p[P.K0] * Sk - Mn * lam * de - p[P.KI] * s[S.int_S] + tau_hat
    sig[G.tau_hat] = tau_hat
    sig[G.S] = Sk
    sig[G.int_S] = s[S.int_S]
    return u


@dataclass(frozen=True)
class DOBLaw(Controller):
    """What the DOB-based laws share: the nominal model, the gains of eq (14), the Q-filter.

    Parameters
    ----------
    Mn, Bn : float
        Nominal mass [kg] (> 0) and viscous coefficient [N/(m/s)] (>= 0), eq (4).
    K0, lam : float
        Gains of eq (14), > 0 (closed-loop poles near -lam and -K0/Mn).
    q_kind, q_order, q_bandwidth, q_num, q_den :
        The Q-filter (see :class:`QFilter`).
    velocity : {'half_sample', 'raw'}
        The velocity error of S: ``'half_sample'`` compares the backward-difference velocity
        (the mean over [t_k - Ts, t_k], i.e. the velocity at t_k - Ts/2) with
        ``xd'(t_k) - Ts/2 xd''(t_k)``; ``'raw'`` with ``xd'(t_k)`` (docs/padob.md compares them).
    """

    @property
    def half_sample(self) -> float:
        """1/2 with ``velocity = 'half_sample'``, else 0 (the factor of Ts xd'' in e')."""
        return 0.5 if self.velocity == "half_sample" else 0.0

    Mn: float = field(default=12.0, metadata=spec("V/(m/s^2)", gt=0.0, force=True,
                                                  doc="nominal mass, eq (4) (kg where kf = 1 N/V)"))
    Bn: float = field(default=72.68, metadata=spec("V/(m/s)", ge=0.0, force=True,
                                                   doc="nominal viscous coefficient, eq (4)"))
    K0: float = field(default=2400.0, metadata=spec("V/(m/s)", gt=0.0, force=True, doc="gain K0 on S, eq (14)"))
    lam: float = field(default=60.0, metadata=spec("1/s", gt=0.0, doc="lambda of S = e' + lambda e, eq (14)"))
    q_kind: str = field(default="binomial", metadata=spec(choices=Q_KINDS, check=False,
                                                          doc="the Q-filter: 1/(tau s + 1)^order, Butterworth, "
                                                              "or q_num/q_den"))
    q_order: int = field(default=3, metadata=spec(integer=True, ge=2, le=MAX_Q_ORDER, check=False,
                                                  doc="order (relative degree) of a binomial or Butterworth Q"))
    q_bandwidth: float = field(default=100.0, metadata=spec("Hz", gt=0.0, check=False,
                                                            doc="pole (binomial) or -3 dB (Butterworth) frequency of "
                                                                "Q, below Nyquist"))
    q_num: tuple | None = field(default=None, metadata=spec(item=float, check=False,
                                                            doc="numerator of a custom Q(s), descending powers"))
    q_den: tuple | None = field(default=None, metadata=spec(item=float, check=False,
                                                            doc="denominator of a custom Q(s): DC gain 1, relative "
                                                                "degree >= 2"))
    velocity: str = field(default="half_sample", metadata=spec(
        choices=VELOCITY_MODES, doc="compare v with y_d' at t_k - Ts/2 (half_sample) or at t_k (raw)"))

    def __post_init__(self):
        check_fields(self)
        self.qfilter  # the Q-filter checks its fields (q_kind, ...) with messages of its own

    @property
    def qfilter(self) -> QFilter:
        return QFilter(self.q_kind, self.q_order, self.q_bandwidth,
                       None if self.q_num is None else tuple(self.q_num),
                       None if self.q_den is None else tuple(self.q_den))

    def dob_arrays(self, ctx: ControlContext) -> tuple[np.ndarray, np.ndarray]:
        """The DOB's packed filter parameters and states for a run (see :func:`pack_dob`)."""
        return pack_dob(design_dob_filters(self.qfilter, self.Mn, self.Bn, ctx.Ts), ctx.y0)


@dataclass(frozen=True)
class DOBController(DOBLaw):
    """Law (14) of the PADOB paper with the classical linear DOB of Fig. 2 (eqs (3)-(8)).

    ``u = Mn xd'' + Bn xd' - K0 S - Mn lambda e' - KI int_0^t S + tau_hat`` with
    ``S = e' + lambda e`` (eq (14)), ``tau_hat = Q[u] - Q Pn^-1[x]`` (eq (7) with Q, Fig. 2).
    ``KI = 0`` is the preset ``DOB``; ``KI > 0`` the preset ``PI-DOB``. The nominal model,
    gains and Q-filter are those of :class:`DOBLaw`.

    Parameters
    ----------
    KI : float
        Integral gain on S [N/m], >= 0.

    Signals: ``tau_hat`` [N], ``S`` [m/s], ``int_S`` [m].
    """

    KI: float = field(default=0.0, metadata=spec("V/m", ge=0.0, force=True,
                                                 doc="integral gain on S (0: DOB, > 0: PI-DOB)"))
    name: str = "DOB"

    def compile(self, ctx: ControlContext) -> CompiledController:
        pb, sb = self.dob_arrays(ctx)
        p = PARAMS.pack(Ts=ctx.Ts, Mn=self.Mn, Bn=self.Bn, K0=self.K0, lam=self.lam, KI=self.KI,
                        half_sample=self.half_sample, dob=pb)
        s = STATE.pack(int_S=0.0, dob=sb)
        return CompiledController(dob_step, p, s, params_layout=PARAMS, state_layout=STATE, signals_layout=SIGNALS,
                                  signal_units=SIGNAL_UNITS)

    def linear_model(self, Ts: float, velocity: float) -> LinearPart:
        """Eq (14) with the DOB of Fig. 2: the Q-filter's ZOH (u path) and Tustin (x path) forms as
        the step runs them; nothing here depends on ``velocity``."""
        f = design_dob_filters(self.qfilter, self.Mn, self.Bn, Ts)
        n = f["n"]
        # u path: the step advances the ZOH filter with u_prev and reads its next output, z Hu(z)
        bu = f["bu"]
        numu = np.concatenate((bu[1:], [0.0]))
        blocks = [
            gain(["y", "r0"], [1, -1], "e", Ts),
            gain(["v", "r1", "r2"], [1, -1, self.half_sample * Ts], "de", Ts),   # desired velocity at t_k - Ts/2
            gain(["de", "e"], [1, self.lam], "S", Ts),
            integrator("S", "iS", Ts) if self.KI else gain(["S"], [0.0], "iS", Ts),
            ztf(numu, f["au"], "uprev", "qu", Ts) if n else gain(["uprev"], [1.0], "qu", Ts),
            ztf(*zinv(f["bx"], f["ax"]), "y", "qx", Ts) if n else gain(["y"], [0.0], "qx", Ts),
            gain(["r2", "r1", "S", "de", "iS", "qu", "qx"],
                 [self.Mn, self.Bn, -self.K0, -self.Mn * self.lam, -self.KI, 1.0, -1.0], "u", Ts),
        ]
        info = {"Mn": self.Mn, "Bn": self.Bn, "K0": self.K0, "lam": self.lam, "KI": self.KI,
                "q_filter": f"{self.q_kind} order {self.q_order}, {self.q_bandwidth:g} Hz"}
        return LinearPart(blocks, info)


def sensitivity(Mn: float, Bn: float, M: float, B: float, q: QFilter, omega: np.ndarray):
    """Frequency responses of the DOB loop (python-control): S = 1 - T and T.

    The DOB inner loop around the true plant P = 1/(Ms+B) (input -> velocity) with nominal
    Pn = 1/(Mn s + Bn): with ``u = u_r + tau_hat``, ``v = P (u_r - S d)`` where
    ``S = (1 - Q)/(1 - Q + Q P/Pn)`` is the transfer from the disturbance d to the
    equivalent disturbance (loop gain ``L = Q (P/Pn)/(1 - Q)``, ``S = 1/(1 + L)``) and
    ``T = 1 - S`` the transfer of measurement noise. For P = Pn, ``S = 1 - Q``, ``T = Q``.
    Returns (|S|, |T|) at ``omega`` [rad/s].
    """
    import control as ct

    num, den = q.tf()
    Q = ct.tf(num, den)
    P = ct.tf([1.0], [M, B])
    Pn = ct.tf([1.0], [Mn, Bn])
    R = ct.minreal(P / Pn, verbose=False)
    S_ = ct.minreal((1 - Q) / (1 - Q + Q * R), verbose=False)
    T_ = ct.minreal(1 - S_, verbose=False)
    s_mag = np.abs(S_(1j * omega))
    t_mag = np.abs(T_(1j * omega))
    return s_mag, t_mag


# --------------------------------------------------------------------------------------
# presets
# --------------------------------------------------------------------------------------
preset("DOB", DOBController, "PADOB paper eq (14) with a classical linear DOB (binomial Q, 100 Hz)")
preset("PI-DOB", DOBController, "PADOB paper Section IV baseline: PI on S with a classical linear DOB",
       KI=36000.0)
