"""The loop's frequency response measured on the full nonlinear simulation.

What a servo engineer does on the machine: a small periodic multisine ``w`` is added to the
controller's output (the current command) while the stage moves at a constant speed; the
loop gain and sensitivity at the plant input follow from the cross-spectra with ``w``
(``scipy.signal.csd`` / ``welch``, one excitation period per segment, rectangular window:
no leakage on the excited lines)::

    ut = uc + w                     (the input sent to the actuator)
    S  = P_w,ut / P_w,w             L = -P_w,uc / P_w,ut          P = P_w,y / P_w,ua

(``ua``: the input applied to the plant, ``ut`` after the computation delay; ``y``: the measured
position about the constant-speed ramp; ``P``: the plant from its input to the sensed position, what a
servo analyser measures on a machine and ``linmotor experiment frf`` writes). The result is a
python-control ``FrequencyResponseData`` (:class:`linmotor.analysis.frf.FRF`) of L.

The controller sees its own output as ``u_prev`` (``w`` removed), exactly as the model's
loop is broken. Friction, cogging, quantization and the adaptation of ARC/DCARC all act in
the simulation, so their effect shows as the distance between measurement and model.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .. import validate as V
from ..control.base import CompiledController, Controller
from ..layout import Block, Layout, block
from .model import loop_model
from .operating import DEFAULT_VELOCITY
from .signals import Ramp

_STEPS: dict = {}
#: the fraction of an encoder step the constant-speed mover travels per excitation period beyond whole steps
GOLDEN_FRACTION = (math.sqrt(5.0) - 1.0) / 2.0
#: the excited controller's parameters: the inner controller's array, the sequence w (per sample)
EXCITED = Layout("ExcitedParams", Block("inner"), Block("w"))
E = EXCITED.at


def _excited_step(inner, delay: int):
    """A step function ``u = inner(..., u_prev - w_{k-1-delay}, ...) + w_k`` (compiled if inner is)."""
    from numba.core.registry import CPUDispatcher

    key = (inner, delay)
    if key in _STEPS:
        return _STEPS[key]
    lag = 1 + int(delay)

    def step(k, t, y, v, ref, u_prev, p, s, sig):
        w = block(p, E.w)
        wp = w[k - lag] if k >= lag else 0.0
        return inner(k, t, y, v, ref, u_prev - wp, block(p, E.inner), s, sig) + w[k]

    if isinstance(inner, CPUDispatcher):
        from numba import njit

        step = njit(step)
    _STEPS[key] = step
    return step


class Excited(Controller):
    """``controller`` with the sequence ``w`` [V] added to its output (and removed from its u_prev)."""

    def __init__(self, controller: Controller, w, delay: int):
        self.controller = controller
        self.w = np.asarray(w, float)
        self.delay = int(delay)
        self.name = controller.name

    def compile(self, ctx) -> CompiledController:
        cc = self.controller.compile(ctx)
        w = np.zeros(ctx.n_samples)
        n = min(w.size, self.w.size)
        w[:n] = self.w[:n]
        return CompiledController(_excited_step(cc.step, self.delay), EXCITED.pack(inner=cc.params, w=w), cc.state,
                                  cc.signal_names, params_layout=EXCITED, state_layout=cc.state_layout,
                                  signals_layout=cc.signals_layout)


def multisine(period: int, Ts: float, f_lo: float, f_hi: float, lines: int, seed: int):
    """One period (``period`` samples) of a unit-peak multisine on ~``lines`` log-spaced FFT bins
    in [f_lo, f_hi] with random phases (``numpy.random.default_rng(seed)``); (signal, bin indices)."""
    df = 1.0 / (period * Ts)
    lo = max(1, int(math.ceil(f_lo / df - 1e-9)))
    hi = int(math.floor(f_hi / df + 1e-9))
    if hi < lo:
        raise ValueError(f"f_lo = {f_lo!r} Hz is invalid: accepted is a band [f_lo, f_hi] holding at least one "
                         f"frequency line (spacing {df:g} Hz, f_hi = {f_hi:g} Hz)")
    bins = np.unique(np.round(np.logspace(math.log10(lo), math.log10(hi), lines)).astype(int))
    ph = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, bins.size)
    spec = np.zeros(period // 2 + 1, complex)
    spec[bins] = np.exp(1j * ph)
    x = np.fft.irfft(spec, period)
    return x / np.max(np.abs(x)), bins


def measure_frf(stage, controller, options, *, velocity: float = DEFAULT_VELOCITY, amplitude: float | None = None,
                f_lo: float = 1.0, f_hi: float | None = None, resolution: float = 1.0, periods: int = 8,
                settle: float = 1.0, lines: int = 80, seed: int = 0):
    """Measure L and S at the plant input on the simulation of ``controller`` on ``stage``.

    The stage starts at, and the reference is, a constant speed ``velocity`` [m/s]; after
    ``settle`` seconds ``periods`` periods of a multisine (line spacing ``resolution`` Hz,
    ``lines`` log-spaced lines from ``f_lo`` to ``f_hi``, default a third of Nyquist) are
    averaged; lines within 2.5 line spacings of a cogging harmonic (``velocity h / pitch``) are
    left out. The lines are weighted with the model so that each perturbs the velocity
    (at standstill: the position) equally; ``amplitude`` [V] is the peak of ``w``, by default
    chosen so that the predicted velocity perturbation peaks at 20 % of ``velocity`` (the
    mover never reverses, so Coulomb friction stays a constant force; at standstill: 200
    encoder steps of position). Returns the measured loop gain L as an
    :class:`linmotor.analysis.frf.FRF` (a python-control ``FrequencyResponseData``; ``f_hz``,
    ``values``, ``coherence`` of w and ut) with the attributes ``S`` and ``plant`` (FRFs of the
    sensitivity and of the plant, the plant's coherence that of w and y), ``L_model``, ``S_model``
    (the model's responses at ``f_hz``), ``amplitude``, ``velocity``, ``model``, ``result``.
    """
    from scipy import signal

    from ..sim import simulate
    from ..plant.stage import Stage

    Ts = options.Ts
    V.finite("velocity", velocity)
    V.positive("resolution", resolution)
    V.integer("periods", periods, minimum=1)
    V.nonnegative("settle", settle)
    fn = 0.5 / Ts
    f_hi = fn / 3 if f_hi is None else f_hi
    V.positive("f_lo", f_lo)
    if not (f_lo < f_hi < fn):
        raise ValueError(f"f_hi = {f_hi!r} Hz is invalid: accepted is f_lo < f_hi < Nyquist ({fn:g} Hz)")
    model = loop_model(stage, controller, options, velocity=velocity)
    N = int(round(1.0 / (resolution * Ts)))
    _, bins = multisine(N, Ts, f_lo, f_hi, lines, seed)
    # leave out the lines next to the cogging harmonics at this speed: a periodic disturbance
    # of the stage itself, which no averaging removes from those lines
    fcog = np.array([fk for fk, _ in cogging_lines(stage, velocity, fn)])
    if fcog.size:
        df = 1.0 / (N * Ts)
        bins = bins[np.min(np.abs(bins[:, None] * df - fcog[None, :]), axis=1) > 2.5 * df]
        if bins.size == 0:
            raise ValueError(f"velocity = {velocity!r} is invalid for this measurement: every line lies next to "
                             "a cogging harmonic; accepted is another speed or band")
    f = bins / (N * Ts)
    # weight the lines by the model so that each moves the stage by the same velocity (at
    # standstill: position); the peak is then scaled to the target perturbation
    closed = model.closed
    d = closed.input_labels.index("d")
    if velocity != 0.0:
        G = model.response(closed[closed.output_labels.index("v"), d], f)
        target = 0.2 * abs(velocity)
    else:
        G = model.response(closed[closed.output_labels.index("y"), d], f)
        q = stage.encoder.resolution
        target = 200 * q if q > 0 else 1e-6
    ph = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, bins.size)
    spec = np.zeros(N // 2 + 1, complex)
    spec[bins] = np.exp(1j * ph) / np.abs(G)
    one = np.fft.irfft(spec, N)
    one /= np.max(np.abs(one))
    out = np.zeros_like(spec)
    out[bins] = np.fft.rfft(one)[bins] * G        # the periodic steady-state response, line by line
    if amplitude is None:
        amplitude = target / max(float(np.max(np.abs(np.fft.irfft(out, N)))), 1e-300)
    V.positive("amplitude", amplitude)
    n_settle = int(math.ceil(settle / (N * Ts)))
    n = (n_settle + periods) * N
    w = amplitude * np.tile(one, n_settle + periods)
    q = stage.encoder.resolution
    if q > 0 and abs(velocity) * N * Ts >= q:   # (slower: less than one step per period, left as given)
        # the mover travels a whole number of encoder steps plus the golden fraction per period, so that
        # the quantizer meets each period at another phase: its error then varies from period to period
        # and lowers the coherence where it matters, instead of repeating as a distortion no average sees
        steps = abs(velocity) * N * Ts / q
        velocity = math.copysign((math.floor(steps) + GOLDEN_FRACTION) * q / (N * Ts), velocity)
    plant = dataclasses.replace(stage.plant, v0=float(velocity))
    st = Stage(plant, stage.encoder, stage.actuator)
    res = simulate(st, Excited(controller, w, options.delay), Ramp(velocity), n * Ts, options)
    sl = slice(n_settle * N, n)
    wk = w[sl]
    ut = res.u_cmd[sl]
    uc = ut - wk
    kw = dict(fs=1.0 / Ts, window="boxcar", nperseg=N, noverlap=0, detrend="constant")
    fr, pww = signal.welch(wk, **kw)
    _, pwt = signal.csd(wk, ut, **kw)
    _, pwc = signal.csd(wk, uc, **kw)
    yk = res.y[sl] - res.ref[sl, 0]   # the position about the constant-speed ramp (its own spectrum is no line's)
    _, pwy = signal.csd(wk, yk, **kw)
    _, pwa = signal.csd(wk, res.u[sl], **kw)   # the applied input (after the computation delay), the plant's
    with np.errstate(invalid="ignore", divide="ignore"):   # the lines not excited are 0/0
        _, coh = signal.coherence(wk, ut, **kw)
        _, coh_y = signal.coherence(wk, yk, **kw)
    L = -pwc[bins] / pwt[bins]
    S = pwt[bins] / pww[bins]
    P = pwy[bins] / pwa[bins]
    from .frf import FRF

    return FRF(L, f, dt=Ts, coherence=coh[bins], name="L", S=FRF(S, f, dt=Ts, coherence=coh[bins], name="S"),
               plant=FRF(P, f, dt=Ts, coherence=coh_y[bins], name="P"), L_model=model.response(model.L, f),
               S_model=model.response(model.S, f), amplitude=float(amplitude), velocity=float(velocity),
               model=model, result=res)


def cogging_lines(stage, velocity: float, f_max: float) -> list:
    """(frequency [Hz], label) of the position-periodic forces' harmonics (cogging:
    ``ForceTerm.position_harmonics``) at the speed ``velocity`` below ``f_max``."""
    out = []
    for t in stage.plant.forces:
        for h, period in (t.position_harmonics() if velocity else ()):
            fk = abs(velocity) * h / period
            if fk < f_max:
                out.append((fk, f"cogging ×{h}"))
    return out


def compare(meas, f_max: float | None = None) -> dict:
    """Largest magnitude [dB] and phase [deg] difference of measured and model L up to ``f_max``
    (``meas``: what :func:`measure_frf` returns)."""
    f = meas.f_hz
    m = f <= (f_max if f_max is not None else f[-1])
    r = meas.values[m] / meas.L_model[m]
    return {"L_max_abs_db": float(np.max(np.abs(20 * np.log10(np.abs(r))))),
            "L_max_abs_deg": float(np.max(np.abs(np.degrees(np.angle(r))))),
            "f_lo_hz": float(f[m][0]), "f_hi_hz": float(f[m][-1]), "lines": int(m.sum()),
            "amplitude_v": meas.amplitude, "velocity": meas.velocity}
