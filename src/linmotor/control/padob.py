"""Periodic adaptive disturbance observer (PADOB), Section III.B of the PADOB paper.

Two phases, switched by the total passed trajectory ``x_s`` (Property 1):

* ``x_s < 2 x_sp``: law (14) with the classical linear DOB (:mod:`linmotor.control.dob`),
  ``u_1 = Mn xd'' + Bn xd' - K0 S - Mn lambda e' + tau_hat``; the DOB output of the most
  recent period is kept in a one-period memory (one value per sample of the period);
* at the first sample with ``x_s >= 2 x_sp`` the memory is decomposed into its even and odd
  parts about ``t = P_t/2`` (eqs (12)-(13)), which become the initial conditions
  ``a_M0``, ``b_B0`` of the adaptation laws (17)-(18);
* ``x_s >= 2 x_sp``: law (16), ``u_2 = -K0 S - Mn lambda e' + Bn x' + Mn xd'' + a_M + b_B``,
  with the periodic adaptation laws (17)-(18)::

      a_M(t) = a_M(t - P_t) - K1 S(t),     b_B(t) = b_B(t - P_t) - K2 S(t)

  where ``a_M(t - P_t)``, ``b_B(t - P_t)`` are the *stored estimates* one period earlier.

``PADOB-paper`` is exactly that. ``PADOB`` (the default, robust) replaces the stored value
one period earlier by a zero-phase low-pass (FIR, symmetric, unit DC gain, designed with
``scipy.signal.firwin``) of the stored estimates around ``t - P_t``, times an optional
forgetting factor::

      a_M(t) = f * sum_i q_i a_M(t - P_t + i Ts) - K1 S(t),   i = -m..m

the Q-filter of repetitive control and ILC: the memory cannot accumulate content above the
learning cut-off (quantization noise, sampling-delay effects), which the pure periodic
integrator of (17)-(18) can. The filter is causal because ``m < N``: every sample it needs
is at least one sample old.

Memory: ``P_t`` = the reference's period (or the ``period`` parameter), ``N = P_t / Ts``
samples (must be an integer to within 1e-6 sample: no interpolation), indexed by the
absolute sample ``k`` so that ``k - N`` is exactly one period earlier. ``x_s`` is the sum of
the measured position increments ``|y_k - y_{k-1}|``; ``x_sp`` the travel of the reference
over one period (``int_0^P |xd'| dt``, 0.4 m for ``0.1 - 0.1 cos(pi t)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ..jit import njit

from .. import validate as V
from .base import CompiledController, ControlContext
from .dob import DOBLaw, dob_block
from .registry import preset

__all__ = ["PADOB", "learning_filter"]

(_TS, _MN, _BN, _K0, _LAM, _K1, _K2, _N, _L, _M, _XSP, _FG, _QO, _DO, _SW, _HS, _SWM) = range(17)
_HDR = 18
#: the longest period in samples (the memory holds about three periods: 2.4 GB at this bound)
MAX_PERIOD_SAMPLES = 100_000_000
#: the accepted values of ``switch``
SWITCH_MODES = ("travel", "samples")
# state layout
_XS, _YP, _PH, _KSW = range(4)
_SHDR = 4


@njit(cache=True)
def _mem(buf, k, N, L, m, p, qo, fg):
    """forget * sum_i q_i buf[k - N + i], i = -m..m (m = 0, q = [1]: the stored value at k - N)."""
    acc = 0.0
    for i in range(-m, m + 1):
        acc += p[qo + i + m] * buf[(k - N + i) % L]
    return fg * acc


@njit(cache=True)
def padob_step(k, t, y, v, ref, u_prev, p, s, sig):
    """PADOB: law (14)+DOB while x_s < 2 x_sp; decomposition (12)-(13); law (16) with (17)-(18)."""
    Ts = p[_TS]
    Mn = p[_MN]
    Bn = p[_BN]
    K0 = p[_K0]
    lam = p[_LAM]
    N = int(p[_N])
    L = int(p[_L])
    m = int(p[_M])
    qo = int(p[_QO])
    n = int(p[int(p[_DO])])
    so_dob = _SHDR
    to = _SHDR + 2 * n      # tau memory (N)
    ao = to + N             # a_M ring buffer (L)
    bo = ao + L             # b_B ring buffer (L)

    tau_hat = dob_block(y, u_prev, p, int(p[_DO]), s, so_dob)
    # Property 1: total passed trajectory from the measured position
    s[_XS] += abs(y - s[_YP])
    s[_YP] = y
    e = y - ref[0]
    de = v - (ref[1] - p[_HS] * Ts * ref[2])
    S = de + lam * e
    a_m = 0.0
    b_b = 0.0
    if p[_SWM] > 0.5:
        due = k >= p[_SW] * N                 # switch = 'samples': after switch_periods periods
    else:
        due = s[_XS] >= p[_SW] * p[_XSP]      # switch = 'travel': x_s >= switch_periods x_sp
    if s[_PH] < 0.5 and due and k >= N + m:
        # switch: eqs (12)-(13) on the DOB output of the last period -> a_M0, b_B0
        s[_PH] = 1.0
        s[_KSW] = k
        for i in range(k - N - m, k):
            j = i % N
            jm = (N - j) % N
            ta = s[to + j]
            tm = s[to + jm]
            s[ao + i % L] = 0.5 * (ta + tm)
            s[bo + i % L] = 0.5 * (ta - tm)
    if s[_PH] < 0.5:
        # eq (14) with the DOB
        s[to + k % N] = tau_hat
        u = Mn * ref[2] + Bn * ref[1] - K0 * S - Mn * lam * de + tau_hat
    else:
        fg = p[_FG]
        a_m = _mem(s[ao:ao + L], k, N, L, m, p, qo, fg) - p[_K1] * S      # eq (17)
        b_b = _mem(s[bo:bo + L], k, N, L, m, p, qo, fg) - p[_K2] * S      # eq (18)
        s[ao + k % L] = a_m
        s[bo + k % L] = b_b
        u = -K0 * S - Mn * lam * de + Bn * v + Mn * ref[2] + a_m + b_b   # eq (16)
    sig[0] = tau_hat
    sig[1] = a_m
    sig[2] = b_b
    sig[3] = S
    sig[4] = s[_PH]
    sig[5] = s[_XS]
    return u


def learning_filter(cutoff: float | None, taps: int, Ts: float) -> np.ndarray:
    """Zero-phase FIR of the robust memory update: ``firwin(taps, cutoff, fs=1/Ts)`` (Hamming).

    ``cutoff=None`` returns ``[1.0]`` (the paper's pure periodic update).
    """
    from scipy import signal  # slow to import: only when a filter is designed

    if cutoff is None:
        return np.array([1.0])
    nyq = 0.5 / Ts
    if not 0.0 < cutoff < nyq:
        raise ValueError(
            f"learning_cutoff = {cutoff!r} Hz is invalid: accepted is a frequency > 0 and below the "
            f"Nyquist frequency {nyq:g} Hz, or None for no filter")
    h = signal.firwin(taps, cutoff, fs=1.0 / Ts)
    return h / np.sum(h)


@dataclass(frozen=True)
class PADOB(DOBLaw):
    """Periodic adaptive DOB: eqs (7)-(8), (12)-(14), (16)-(18) of the PADOB paper.

    Parameters
    ----------
    Mn, Bn : float
        Nominal model (4): mass [kg] > 0, viscous coefficient [N/(m/s)] >= 0.
    K0, lam : float
        Gains of (14) and (16), > 0.
    K1, K2 : float
        Adaptation gains of (17) and (18) [N/(m/s)], > 0. The learning contracts at every
        frequency of the ideal loop when ``K1 + K2 < 2 K0``.
    q_kind, q_order, q_bandwidth, q_num, q_den :
        The DOB's Q-filter (:class:`linmotor.control.dob.QFilter`); these and Mn, Bn, K0,
        lam are the fields of :class:`linmotor.control.dob.DOBLaw`.
    period : float or None
        Task period P_t [s], > 0; None takes the reference's period (an error if it has none).
    learning_cutoff : float or None
        Cut-off [Hz] of the zero-phase low-pass on the memory (robust variant); None for the
        paper's update.
    learning_taps : int
        Odd number of FIR taps (>= 1) of that low-pass.
    forgetting : float
        Factor in (0, 1] on the stored estimates (1 = none).
    switch : {'travel', 'samples'}
        When the learning law takes over: ``'travel'`` at the first sample with
        ``x_s >= switch_periods x_sp`` (the paper's ``x_s >= 2 x_sp`` with the default 2,
        Property 1), ``'samples'`` at sample ``switch_periods N`` (after that many periods of
        time). Either way not before one full period plus the learning filter's half-width
        is in the memory.
    switch_periods : float
        The number of periods of that condition, >= 1 (default 2, the paper's).

    Signals: ``tau_hat``, ``a_M``, ``b_B`` [N], ``S`` [m/s], ``phase`` (0: DOB, 1: PADOB),
    ``x_s`` [m].
    """

    K1: float = 1200.0
    K2: float = 1200.0
    period: float | None = None
    learning_cutoff: float | None = 150.0
    learning_taps: int = 81
    forgetting: float = 1.0
    switch: str = "travel"
    switch_periods: float = 2.0
    name: str = "PADOB"

    def __post_init__(self):
        super().__post_init__()
        for nm in ("K1", "K2"):
            V.positive(nm, getattr(self, nm))
        if self.period is not None:
            V.positive("period", self.period)
        if self.learning_cutoff is not None:
            V.positive("learning_cutoff", self.learning_cutoff)
        V.integer("learning_taps", self.learning_taps, minimum=1)
        if self.learning_taps % 2 != 1:
            raise ValueError(f"learning_taps = {self.learning_taps!r} is invalid: accepted is an odd integer >= 1")
        V.in_range("forgetting", self.forgetting, 0.0, 1.0, lo_open=True)
        V.choice("switch", self.switch, SWITCH_MODES)
        V.in_range("switch_periods", self.switch_periods, 1.0, 1e6)

    def compile(self, ctx: ControlContext) -> CompiledController:
        Ts = ctx.Ts
        P = self.period if self.period is not None else ctx.reference.period
        if P is None:
            raise ValueError(
                f"reference.period = None is invalid for {self.name}: accepted is a periodic reference "
                "(or the controller parameter period > 0)")
        V.positive("period", P)
        Nf = P / Ts
        N = int(round(Nf))
        if abs(Nf - N) > 1e-6 or N < 2:
            what = "period" if self.period is not None else "the reference's period"
            raise ValueError(
                f"{what} = {P!r} s is invalid at Ts = {Ts!r} s: accepted is an integer number (>= 2) of "
                f"sample periods (period/Ts = {Nf!r}); change sim.Ts, the reference or the parameter period")
        if N > MAX_PERIOD_SAMPLES:
            what = "period" if self.period is not None else "the reference's period"
            raise ValueError(
                f"{what} = {P!r} s is invalid at Ts = {Ts!r} s: accepted is at most {MAX_PERIOD_SAMPLES:.0e} "
                f"samples per period (the learning memory holds three periods of samples; got {N})")
        m = (self.learning_taps - 1) // 2 if self.learning_cutoff is not None else 0
        if m >= N:
            raise ValueError(
                f"learning_taps = {self.learning_taps!r} is invalid: accepted is fewer than 2 N = {2 * N} "
                "taps (one period of samples)")
        q = learning_filter(self.learning_cutoff, self.learning_taps, Ts)
        m = (q.size - 1) // 2
        tt = np.arange(N + 1) * Ts
        xsp = float(np.trapezoid(np.abs(ctx.reference.evaluate(tt)[:, 1]), tt))
        if not xsp > 0.0:
            raise ValueError(f"x_sp = {xsp!r} m is invalid: accepted is a reference that moves (travel per period > 0)")
        pb, sb = self.dob_arrays(ctx)
        L = N + m + 1
        hdr = np.zeros(_HDR)
        hdr[[_TS, _MN, _BN, _K0, _LAM, _K1, _K2]] = Ts, self.Mn, self.Bn, self.K0, self.lam, self.K1, self.K2
        hdr[_N], hdr[_L], hdr[_M], hdr[_XSP], hdr[_FG], hdr[_SW] = N, L, m, xsp, self.forgetting, self.switch_periods
        hdr[_HS] = self.half_sample
        hdr[_SWM] = 1.0 if self.switch == "samples" else 0.0
        hdr[_QO] = _HDR
        hdr[_DO] = _HDR + q.size
        p = np.concatenate((hdr, q, pb))
        s = np.zeros(_SHDR + sb.size + N + 2 * L)
        s[_YP] = ctx.y0
        s[_KSW] = -1.0
        s[_SHDR:_SHDR + sb.size] = sb
        return CompiledController(padob_step, p, s, ("tau_hat", "a_M", "b_B", "S", "phase", "x_s"))


# the switch after two periods of time rather than of measured travel: docs/padob.md measures both
preset("PADOB", PADOB, "PADOB paper (12)-(18) with a zero-phase low-pass on the memory (robust, default)",
       switch="samples")
preset("PADOB-paper", PADOB, "PADOB paper (12)-(18) exactly as published (pure periodic update)",
       learning_cutoff=None, learning_taps=1, forgetting=1.0, switch="travel")
