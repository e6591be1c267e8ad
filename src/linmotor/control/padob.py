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

``PADOB`` also updates the memory with a phase lead of ``d = lead`` samples, the phase lead of
repetitive control: the applied estimate stays ``a_M(t) = f Q[w](t - P_t) - K1 S(t)``, while
the stored one, ``w``, takes ``S(t)`` at the slot ``d`` samples back::

      w(t - d Ts) = f Q[w](t - d Ts - P_t) - K1 S(t)        (b_B likewise with K2)

so that a correction learned from S reaches S again in time next period: a memory input
reaches S only through the closed loop of (16) (ZOH, backward-difference velocity and the lag
``Mn/(K0 + K1 + K2)``, 12.5 samples in the paper's cases). ``lead = 0`` stores the applied value
itself, (17)-(18). The slot ``t - d Ts - P_t + m Ts`` must be written before it is read:
``d + m < N``.

Memory: ``P_t`` = the reference's repeat period (``Reference.repeat_period``: a sinusoid's
period, the cycle time of back-and-forth moves, a periodic table's span; rounded to the nearest
sample) or the ``period`` parameter (an integer number of samples to within 1e-6 sample: no
interpolation), ``N = P_t / Ts`` samples, indexed by the
absolute sample ``k`` so that ``k - N`` is exactly one period earlier. ``x_s`` is the sum of
the measured position increments ``|y_k - y_{k-1}|``; ``x_sp`` the travel of the reference
over one period (``int_0^P |xd'| dt``, 0.4 m for ``0.1 - 0.1 cos(pi t)``; ``2 |distance|`` for
back-and-forth moves, ``Reference.repeat_travel``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import validate as V
from ..components import spec
from ..jit import njit
from ..layout import Block, Layout, block
from ..reference.base import RF
from .base import CompiledController, ControlContext
from .dob import DOBLaw, dob_block
from .linear import NoLinearPart
from .registry import preset

__all__ = ["PADOB", "learning_filter"]

#: N: samples per period; L = N + m + lead + 1: length of the a_M, b_B ring buffers; m: half-width
#: of the learning filter q (2 m + 1 taps); lead: the phase lead of the memory update [samples];
#: x_sp: travel per period; switch_samples: 1.0 for ``switch = 'samples'``; dob: the DOB's filters
#: (:data:`linmotor.control.dob.FILTER`)
PARAMS = Layout("PADOBParams", "Ts", "Mn", "Bn", "K0", "lam", "K1", "K2", "N", "L", "m", "lead", "x_sp",
                "forgetting", "switch_periods", "half_sample", "switch_samples", Block("q"), Block("dob"))
#: x_s: passed trajectory; y_prev: the last position; phase: 0 (DOB), 1 (PADOB); k_switch: the
#: sample of the switch (-1 before); dob: the DOB's filter states; tau: the DOB output of the
#: last period (N, indexed k mod N); a_M, b_B: the estimates (L, indexed k mod L); x_s_c: the
#: compensation of the single-precision C export's sum x_s (docs/deploy.md; 0 here)
STATE = Layout("PADOBState", "x_s", "y_prev", "phase", "k_switch", "x_s_c", Block("dob"), Block("tau"), Block("a_M"),
               Block("b_B"))
SIGNALS = Layout("PADOBSignals", "tau_hat", "a_M", "b_B", "S", "phase", "x_s", header=False)
#: the signals' units ({u}: the run's input unit; phase is 0 or 1)
SIGNAL_UNITS = {"tau_hat": "{u}", "a_M": "{u}", "b_B": "{u}", "S": "m/s", "phase": "1", "x_s": "m"}
P, S, G = PARAMS.at, STATE.at, SIGNALS.at
#: the longest period in samples (the memory holds about three periods: 2.4 GB at this bound)
MAX_PERIOD_SAMPLES = 100_000_000
#: the accepted values of ``switch``
SWITCH_MODES = ("travel", "samples")
#: the PADOB preset's phase lead of the memory update [samples] (docs/padob.md, lead table)
DEFAULT_LEAD = 18


@njit(cache=True)
def _mem(buf, k, N, L, m, q, fg):
    """forget * sum_i q_i buf[k - N + i], i = -m..m (m = 0, q = [1]: the stored value at k - N)."""
    acc = 0.0
    for i in range(-m, m + 1):
        acc += q[i + m] * buf[(k - N + i) % L]
    return fg * acc


@njit(cache=True)
def padob_step(k, t, y, v, ref, u_prev, p, s, sig):
    """PADOB: law (14)+DOB while x_s < 2 x_sp; decomposition (12)-(13); law (16) with (17)-(18)."""
    Ts = p[P.Ts]
    Mn = p[P.Mn]
    Bn = p[P.Bn]
    K0 = p[P.K0]
    lam = p[P.lam]
    N = int(p[P.N])
    L = int(p[P.L])
    m = int(p[P.m])
    lead = int(p[P.lead])
    q = block(p, P.q)
    tau = block(s, S.tau)   # the DOB output of the last period (N)
    aM = block(s, S.a_M)    # a_M ring buffer (L)
    bB = block(s, S.b_B)    # b_B ring buffer (L)

    tau_hat = dob_block(y, u_prev, block(p, P.dob), block(s, S.dob))
    # Property 1: total passed trajectory from the measured position
    s[S.x_s] += abs(y - s[S.y_prev])
    s[S.y_prev] = y
    e = y - ref[RF.pos]
    de = v - (ref[RF.vel] - p[P.half_sample] * Ts * ref[RF.acc])
    Sk = de + lam * e                          # S of eqs (14), (16)
    a_m = 0.0
    b_b = 0.0
    if p[P.switch_samples] > 0.5:
        due = k >= p[P.switch_periods] * N                   # switch = 'samples': after switch_periods periods
    else:
        due = s[S.x_s] >= p[P.switch_periods] * p[P.x_sp]    # switch = 'travel': x_s >= switch_periods x_sp
    if s[S.phase] < 0.5 and due and k >= N + m + lead:
        # switch: eqs (12)-(13) on the DOB output of the last period -> a_M0, b_B0
        s[S.phase] = 1.0
        s[S.k_switch] = k
        for i in range(k - N - m - lead, k):
            j = i % N
            jm = (N - j) % N
            ta = tau[j]
            tm = tau[jm]
            aM[i % L] = 0.5 * (ta + tm)
            bB[i % L] = 0.5 * (ta - tm)
    if s[S.phase] < 0.5:
        # eq (14) with the DOB
        tau[k % N] = tau_hat
        u = Mn * ref[RF.acc] + Bn * ref[RF.vel] - K0 * Sk - Mn * lam * de + tau_hat
    else:
        fg = p[P.forgetting]
        a_m = _mem(aM, k, N, L, m, q, fg) - p[P.K1] * Sk      # eq (17)
        b_b = _mem(bB, k, N, L, m, q, fg) - p[P.K2] * Sk      # eq (18)
        # the memory: S(k) updates the slot `lead` samples back (lead = 0: a_M(k), b_B(k) themselves)
        j = k - lead
        aM[j % L] = _mem(aM, j, N, L, m, q, fg) - p[P.K1] * Sk
        bB[j % L] = _mem(bB, j, N, L, m, q, fg) - p[P.K2] * Sk
        u = -K0 * Sk - Mn * lam * de + Bn * v + Mn * ref[RF.acc] + a_m + b_b   # eq (16)
    sig[G.tau_hat] = tau_hat
    sig[G.a_M] = a_m
    sig[G.b_B] = b_b
    sig[G.S] = Sk
    sig[G.phase] = s[S.phase]
    sig[G.x_s] = s[S.x_s]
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
        Task period P_t [s], > 0, a whole number of samples; None takes the reference's
        (``Reference.repeat_period``: a sinusoid's period, the cycle time of point-to-point moves,
        a table's with ``periodic = true``; rounded to the nearest sample, an error if it has
        none). A ``period`` more than one sample away from the reference's is a warning of the
        run (the memory then compares the motion with another phase of itself).
    learning_cutoff : float or None
        Cut-off [Hz] of the zero-phase low-pass on the memory (robust variant); None for the
        paper's update.
    learning_taps : int
        Odd number of FIR taps (>= 1) of that low-pass.
    forgetting : float
        Factor in (0, 1] on the stored estimates (1 = none).
    lead : int
        Phase lead d >= 0 of the memory update [samples]: S(t) updates the stored estimate at
        ``t - d Ts``; 0: (17)-(18) as published. ``d + (learning_taps - 1)/2 < N``.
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

    K1: float = field(default=1200.0, metadata=spec("V/(m/s)", gt=0.0, force=True,
                                                    doc="adaptation gain of a_M, eq (17)"))
    K2: float = field(default=1200.0, metadata=spec("V/(m/s)", gt=0.0, force=True,
                                                    doc="adaptation gain of b_B, eq (18)"))
    period: float | None = field(default=None, metadata=spec("s", gt=0.0, doc="task period P_t (none: the "
                                                                               "reference's period)"))
    learning_cutoff: float | None = field(default=150.0, metadata=spec(
        "Hz", gt=0.0, doc="cut-off of the zero-phase low-pass on the memory (none: the paper's update)"))
    learning_taps: int = field(default=81, metadata=spec(integer=True, ge=1, doc="FIR taps of that low-pass, odd"))
    forgetting: float = field(default=1.0, metadata=spec(gt=0.0, le=1.0, doc="factor on the stored estimates "
                                                                            "(1: none)"))
    lead: int = field(default=0, metadata=spec("samples", integer=True, ge=0, doc="phase lead of the memory "
                                               "update: S(t) updates the stored estimate at t - lead Ts"))
    switch: str = field(default="travel", metadata=spec(
        choices=SWITCH_MODES, doc="the learning law takes over after switch_periods periods of travel x_s "
                                  "(Property 1) or of samples"))
    switch_periods: float = field(default=2.0, metadata=spec(ge=1.0, le=1e6, doc="periods before the switch"))
    name: str = "PADOB"

    def __post_init__(self):
        super().__post_init__()
        if self.learning_taps % 2 != 1:
            raise ValueError(f"learning_taps = {self.learning_taps!r} is invalid: accepted is an odd integer >= 1")

    def compile(self, ctx: ControlContext) -> CompiledController:
        Ts = ctx.Ts
        ref_period = ctx.reference.repeat_period
        period = self.period if self.period is not None else ref_period
        if period is None:
            raise ValueError(
                f"reference.period = None is invalid for {self.name}: accepted is a periodic reference (a "
                "sinusoid, point-to-point moves, a table with periodic = true), or the controller parameter "
                "period > 0")
        V.positive("period", period)
        what = "period" if self.period is not None else "the reference's period"
        Nf = period / Ts
        N = int(round(Nf))
        # the parameter must be a whole number of samples; the reference's is rounded (<= half a sample)
        if (self.period is not None and abs(Nf - N) > 1e-6) or N < 2:
            raise ValueError(
                f"{what} = {period!r} s is invalid at Ts = {Ts!r} s: accepted is an integer number (>= 2) of "
                f"sample periods (period/Ts = {Nf!r}); change sim.Ts, the reference or the parameter period")
        if N > MAX_PERIOD_SAMPLES:
            raise ValueError(
                f"{what} = {period!r} s is invalid at Ts = {Ts!r} s: accepted is at most {MAX_PERIOD_SAMPLES:.0e} "
                f"samples per period (the learning memory holds three periods of samples; got {N})")
        warnings = ()
        if self.period is not None and ref_period is not None and abs(self.period - ref_period) > Ts * (1 + 1e-9):
            warnings = (f"period: {self.name}'s period = {self.period:g} s differs from the reference's period "
                        f"{ref_period:.6g} s by {abs(self.period - ref_period) / Ts:.4g} samples (more than one): its "
                        "memory compares each sample with another phase of the motion (leave period out to use "
                        "the reference's)",)
        m = (self.learning_taps - 1) // 2 if self.learning_cutoff is not None else 0
        if m >= N:
            raise ValueError(
                f"learning_taps = {self.learning_taps!r} is invalid: accepted is fewer than 2 N = {2 * N} "
                "taps (one period of samples)")
        q = learning_filter(self.learning_cutoff, self.learning_taps, Ts)
        m = (q.size - 1) // 2
        if m + self.lead >= N:
            raise ValueError(
                f"lead = {self.lead!r} is invalid: accepted is an integer from 0 to {N - 1 - m} samples (the "
                f"lead plus the learning filter's half-width {m} must be shorter than the period, N = {N})")
        xsp = ctx.reference.repeat_travel()
        if xsp is None:  # the travel of the first period, on the sample grid
            tt = np.arange(N + 1) * Ts
            xsp = float(np.trapezoid(np.abs(ctx.reference.evaluate(tt)[:, 1]), tt))
        if not xsp > 0.0:
            raise ValueError(f"x_sp = {xsp!r} m is invalid: accepted is a reference that moves (travel per period > 0)")
        pb, sb = self.dob_arrays(ctx)
        L = N + m + self.lead + 1
        p = PARAMS.pack(Ts=Ts, Mn=self.Mn, Bn=self.Bn, K0=self.K0, lam=self.lam, K1=self.K1, K2=self.K2, N=N, L=L,
                        m=m, lead=self.lead, x_sp=xsp, forgetting=self.forgetting,
                        switch_periods=self.switch_periods,
                        half_sample=self.half_sample, switch_samples=1.0 if self.switch == "samples" else 0.0,
                        q=q, dob=pb)
        s = STATE.pack(x_s=0.0, y_prev=ctx.y0, phase=0.0, k_switch=-1.0, x_s_c=0.0, dob=sb, tau=np.zeros(N), a_M=np.zeros(L),
                       b_B=np.zeros(L))
        return CompiledController(padob_step, p, s, params_layout=PARAMS, state_layout=STATE,
                                  signals_layout=SIGNALS, signal_units=SIGNAL_UNITS, warnings=warnings)

    def linear_model(self, Ts: float, velocity: float):
        raise NoLinearPart(
            f"controller = {self.name!r} is invalid for the loop analysis: its periodic adaptation "
            "(17)-(18) is a one-period memory, not a linear part; accepted are PID-FF, DOB/PI-DOB, ARC and "
            "DCARC (analyze DOB for PADOB's first phase)")


# the switch after two periods of time rather than of measured travel, and the memory's phase lead:
# docs/padob.md measures both (benchmarks/padob_conventions.py, benchmarks/padob_lead.py)
preset("PADOB", PADOB, "PADOB paper (12)-(18) with a zero-phase low-pass and a phase lead on the memory (robust, "
       "default)", switch="samples", lead=DEFAULT_LEAD)
preset("PADOB-paper", PADOB, "PADOB paper (12)-(18) exactly as published (pure periodic update)",
       learning_cutoff=None, learning_taps=1, forgetting=1.0, switch="travel", lead=0)
