"""Rigid-body identification from a logged run (DCARC paper, Section V.A, eq (4)/(6)).

The model, in the units of the logged input (volts for the paper's normalized parameters)::

    M x'' + B x' + A_f S_f(x') + sum_h (a_h sin(2 pi h x/P) + b_h cos(2 pi h x/P)) - d = u

with S_f(v) = sgn(v) (Coulomb friction of level A_f, the plant's ``friction.fc``), the
cogging basis S_r of eq (3)/(38) and d the constant lumped disturbance (the plant's
``external.bias``, theta_5 = d_n of eq (6)). It is linear in theta = [M, B, A_f, a, b, d].

Filtering (why and how)
-----------------------
A quantized position differenced twice is mostly noise (q/Ts^2 = 12.5 m/s^2 per count for a
0.5 um encoder at 5 kHz). The equation is linear in its signals, so applying one linear
filter L to every term keeps it exact: M L[x''] + B L[x'] + A_f L[S_f] + ... = L[u]. L is a
Butterworth low-pass run forwards and backwards (scipy.signal.sosfiltfilt: zero phase, so
no term is delayed against another); L[x'] and L[x''] are derivatives of L[x] (an LTI filter
commutes with d/dt), the nonlinear regressors S_f(x') and S_r(x) are formed from the
(filtered) velocity and the measured position and then filtered by the same L, and so is u.

The input of a digital controller is held over [t_k, t_{k+1}) (zero-order hold), so it acts
on average at t_k + Ts/2; with ``input_timing='hold'`` (default) it is moved to t_k as
(u_{k-1} + u_k)/2 before filtering. Rows near standstill (|x'| < min_speed, where the Coulomb
model is ambiguous: sticking, pre-sliding) are dropped together with the filter's memory
around them, and so are the filter's start and end transients.

Rows: the filtered signals hold nothing above f_c, so the fit uses rows at a spacing of
1/(2 f_c) (little is lost).

Intervals: the equation error is almost entirely the encoder noise differentiated twice and
low-passed (M L[n'']): its power sits near the cut-off, none where the slow regressors (B, A_f,
d) live, and the standard s^2 (X^T X)^-1 overstates their variance many times. The covariance
is therefore that noise propagated through the (linear) estimator, with the noise level taken
from the log (:mod:`linmotor.identify.noise`). A quantized position is not white noise: its share
of the equation error is computed by quantizing the log's smoothed motion again with the log's
step (:func:`linmotor.identify.noise.quantization_prediction`). An equation error clearly beyond
what noise and quantization explain (ratio > RESIDUAL_EXCESS) is model error, and its share is
added with the standard formula, with a warning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .cogging import basis
from .noise import propagated_covariance, quantization_prediction, quantum, sensor_noise_variance
from .ols import ols, separability_warnings, t_quantile
from .plausible import motion_warnings

LABELS = {"mass": "the mass M", "viscous": "the viscous coefficient B", "coulomb": "the Coulomb level A_f",
          "bias": "the bias d"}

# Equation-error RMS over the RMS that the position noise and quantization predict, above which
# the rest is model error. Over seeds of encoder noise the ratio spreads by about +-0.05 around 1
# (334 fitted rows, docs/identify.md), so 1.5 is far beyond what noise alone reaches.
RESIDUAL_EXCESS = 1.5
# The quantization's predicted equation error over what white noise of its variance q^2/12 would
# leave, above which the log moves near whole encoder steps per sample (an aliased sawtooth in the
# pass band). Measured on a 1 um, 10 kHz stage: 5.3 for an excitation at 5/10/20/40 steps per
# sample, 1.7 for an S-curve run, 0.5 at non-integer steps, 1.0 with 1 um of noise (docs/identify.md).
QUANTIZATION_ALIASED = 3.0

#: what a log of a linear-motor stage can hold: sample periods [s] from 10 ns (100 MHz) to 1 s, positions
#: within 1 km, a travel of at least 1 nm (below any encoder's resolution), inputs within 1e9 (V or N)
TS_RANGE = (1e-8, 1.0)
MAX_POSITION = 1e3
MIN_TRAVEL = 1e-9
MAX_INPUT = 1e9
#: the most floats of the regression's columns (rows x columns), about 2 GB
MAX_REGRESSION_FLOATS = 2.5e8


@dataclass(frozen=True)
class MotionEstimate:
    """Estimates of the rigid-body model with 95 % intervals, in ``units`` (N: SI; V: per volt)."""

    units: str
    kf: float
    mass: float
    viscous: float
    coulomb: float
    bias: float
    cogging: dict | None       # pitch, harmonics, amplitudes, phases (None: not fitted)
    ci95: dict
    residual_rms: float
    condition_number: float
    n_rows: int
    n_used: int
    cutoff: float
    Ts: float
    warnings: tuple = ()
    correlation: dict = field(default_factory=dict)
    input_peak: float = 0.0          # max |u| of the log, in the estimate's units
    position_range: tuple = (0.0, 0.0)
    speed_peak: float = 0.0
    position_noise: float = 0.0      # sigma of the white position noise found in the log [m]
    residual_ratio: float = 0.0      # equation-error RMS / the RMS that noise and quantization predict
    quantum: float | None = None     # the position's quantization step [m] (None: not quantized)
    predicted_rms: float = 0.0       # the equation-error RMS that noise and quantization predict

    def to_json(self) -> dict:
        return {"units": self.units, "kf": self.kf, "mass": self.mass, "viscous": self.viscous,
                "coulomb": self.coulomb, "bias": self.bias, "cogging": self.cogging,
                "ci95": {k: list(v) for k, v in self.ci95.items()}, "residual_rms": self.residual_rms,
                "condition_number": self.condition_number, "n_rows": self.n_rows, "n_used": self.n_used,
                "cutoff_hz": self.cutoff, "Ts": self.Ts, "position_noise_m": self.position_noise,
                "residual_ratio": self.residual_ratio if math.isfinite(self.residual_ratio) else None,
                "quantum_m": self.quantum, "predicted_residual_rms": self.predicted_rms,
                "warnings": list(self.warnings)}

    def weights(self) -> list:
        """[a_1, b_1, ...] of the cogging basis (A_r of eq (3)), in the estimate's units."""
        if not self.cogging:
            return []
        out = []
        for a, p in zip(self.cogging["amplitudes"], self.cogging["phases"]):
            out += [a * math.cos(p), a * math.sin(p)]
        return out


def check_log(t, x, u):
    """Finite arrays of one length, strictly increasing, near-uniform time; ValueError otherwise."""
    t, x, u = (np.asarray(a, float).ravel() for a in (t, x, u))
    if not (t.size == x.size == u.size):
        raise ValueError(f"time, position and input differ in length ({t.size}, {x.size}, {u.size})")
    for name, a in (("time", t), ("position", x), ("input", u)):
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"row {i + 1}: {name} = {float(a[i])!r} is not finite: accepted are finite numbers "
                             "(remove or fill the row)")
    if t.size < 3:
        raise ValueError(f"the log has {t.size} rows: accepted is a log of many samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.argmax(dt <= 0))
        raise ValueError(f"time is not strictly increasing at row {i + 2} (t = {float(t[i + 1])!r} after {float(t[i])!r}): "
                         "accepted is one row per sample, in time order")
    Ts = float(np.median(dt))
    if np.max(np.abs(dt - Ts)) > 0.01 * Ts:
        i = int(np.argmax(np.abs(dt - Ts)))
        raise ValueError(f"time step at row {i + 2} is {float(dt[i])!r} s against a median of {Ts!r} s: "
                         "accepted is a uniformly sampled log (resample it first)")
    if np.ptp(u) == 0:
        raise ValueError(f"the input is constant ({float(u[0])!r}): accepted is a log of a run that excites the stage")
    if not TS_RANGE[0] <= Ts <= TS_RANGE[1]:
        raise ValueError(f"the sample period is {Ts:g} s: accepted is a log sampled every {TS_RANGE[0]:g} to "
                         f"{TS_RANGE[1]:g} s (time in seconds)")
    big = float(np.max(np.abs(x)))
    if big > MAX_POSITION:
        raise ValueError(f"a position is {big:g} m: accepted are positions within {MAX_POSITION:g} m (position "
                         "in metres)")
    travel = float(np.ptp(x))
    if travel < MIN_TRAVEL:
        raise ValueError(f"the position moves over {travel:g} m: accepted is a log in which the stage moves "
                         f"(at least {MIN_TRAVEL:g} m; position in metres)")
    peak = float(np.max(np.abs(u)))
    if peak > MAX_INPUT:
        raise ValueError(f"an input is {peak:g}: accepted are inputs within {MAX_INPUT:g} (volts or newtons)")
    return t, x, u, Ts


def regression(t, x, u, *, pitch=None, harmonics: int = 3, cutoff: float | None = None, order: int = 4,
               min_speed: float | None = None, input_timing: str = "hold"):
    """The filtered regression (X, y, names, mask, info) of the model; see the module text."""
    from scipy.ndimage import binary_dilation
    from scipy.signal import butter, sosfiltfilt

    t, x, u, Ts = check_log(t, x, u)
    fs = 1.0 / Ts
    fc = float(cutoff) if cutoff is not None else min(50.0, fs / 20.0)
    if not (0 < fc < fs / 4):  # above half the Nyquist limit, differencing twice no longer tracks x''
        raise ValueError(f"cutoff = {cutoff!r} Hz: accepted is 0 < cutoff < {fs / 4:g} Hz (half the Nyquist "
                         "frequency of the log)")
    n_cols = 4 + (2 * harmonics if pitch is not None else 0)
    if x.size * n_cols > MAX_REGRESSION_FLOATS:
        raise ValueError(f"the log has {x.size} rows for {n_cols} regressors ({x.size * n_cols * 8 / 1e9:.3g} GB): "
                         f"accepted is at most {int(MAX_REGRESSION_FLOATS / n_cols)} rows with these harmonics "
                         "(decimate the log or fit fewer harmonics)")
    if x.size <= n_cols:
        raise ValueError(f"the log has {x.size} rows for {n_cols} parameters: accepted is a longer log with motion")
    span = float(t[-1] - t[0])
    if fc * span < 4.0:  # fewer than four cycles of the cut-off over the log: the filtered signals are its trend
        raise ValueError(f"cutoff = {fc:g} Hz is invalid for a log of {span:g} s: accepted is a cut-off of at least "
                         f"{4.0 / span:.3g} Hz (four cycles over the log) and below {fs / 4:g} Hz")
    if pitch is not None:
        step = float(np.max(np.abs(np.diff(x))))
        travel = float(np.ptp(x))
        if not 2 * step <= float(pitch) <= travel:
            raise ValueError(f"pitch = {pitch!r} m: accepted is a pitch from two samples' travel ({2 * step:.4g} m, "
                             f"the largest position step of the log doubled) to the log's travel ({travel:.4g} m)")
    if input_timing not in ("hold", "sample"):
        raise ValueError(f"input_timing = {input_timing!r}: accepted is hold or sample")
    sos = butter(order, fc, fs=fs, output="sos")
    pad = min(x.size - 1, int(3 * fs / fc))

    def L(s):
        return sosfiltfilt(sos, s, padtype="odd", padlen=pad)

    xf = L(x)
    v = np.gradient(xf, Ts)
    a = np.gradient(v, Ts)
    um = u.copy()
    if input_timing == "hold":
        um[1:] = 0.5 * (u[1:] + u[:-1])
    vpk = float(np.max(np.abs(v)))
    vmin = 0.02 * vpk if min_speed is None else float(min_speed)
    if min_speed is not None and not vmin < vpk:
        raise ValueError(f"min_speed = {min_speed!r} m/s is invalid: it drops every row, the log's peak speed being "
                         f"{vpk:.4g} m/s; accepted is a speed below the peak (default 2 % of it)")
    sf = np.sign(v)
    cols = [a, v, L(sf)]
    names = ["mass", "viscous", "coulomb"]
    if pitch is not None:
        B = basis(x, float(pitch), range(1, harmonics + 1))
        for j in range(B.shape[1]):
            cols.append(L(B[:, j]))
        names += [nm for h in range(1, harmonics + 1) for nm in (f"a{h}", f"b{h}")]
    cols.append(-L(np.ones(x.size)))
    names.append("bias")
    X = np.column_stack(cols)
    y = L(um)
    memory = max(1, int(round(2.0 * fs / fc)))
    keep = np.ones(x.size, bool)
    slow = np.abs(v) < vmin
    if slow.any():
        keep &= ~binary_dilation(slow, iterations=memory)
    edge = min(x.size // 4, memory * 2)
    keep[:edge] = False
    keep[x.size - edge:] = False
    step = max(1, int(fs / (2 * fc)))
    idx = np.flatnonzero(keep)[::step]
    info = {"Ts": Ts, "cutoff": fc, "min_speed": vmin, "speed_peak": vpk, "n_rows": x.size,
            "position_range": (float(x.min()), float(x.max())), "input_peak": float(np.max(np.abs(u))),
            "rows": idx, "moving": keep, "filter": L, "x": x, "pitch": pitch, "harmonics": harmonics}
    return X[idx], y[idx], names, info


def identify_motion(t, x, u, *, pitch: float | None = None, harmonics: int = 3, units: str = "N",
                    kf: float = 1.0, cutoff: float | None = None, order: int = 4, min_speed: float | None = None,
                    input_timing: str = "hold", resolution: float | None = None) -> MotionEstimate:
    """Least squares of the rigid-body model from a log: time t [s], measured position x [m],
    applied input u (volts, or newtons when ``kf = 1`` and ``units = 'N'``).

    ``units='N'`` gives SI estimates (the input times ``kf`` [N/V]); ``units='V'`` the DCARC
    paper's normalized ones (per volt of input). ``pitch`` [m] and ``harmonics`` add the
    cogging basis 1..harmonics; without a pitch the cogging is not fitted. ``resolution`` [m] is
    the encoder's step (None: the log's smallest position step when every step is a multiple of it;
    0: not quantized), whose share of the equation error is predicted (module text).
    """
    if units not in ("N", "V"):
        raise ValueError(f"units = {units!r}: accepted is N or V")
    if not (math.isfinite(kf) and kf > 0):
        raise ValueError(f"kf = {kf!r}: accepted is a number > 0 [N/V]")
    if pitch is not None and not (math.isfinite(pitch) and pitch > 0):
        raise ValueError(f"pitch = {pitch!r}: accepted is a number > 0 [m]")
    if int(harmonics) != harmonics or harmonics < 1:
        raise ValueError(f"harmonics = {harmonics!r}: accepted is an integer >= 1")
    X, y, names, info = regression(t, x, u, pitch=pitch, harmonics=int(harmonics), cutoff=cutoff, order=order,
                                   min_speed=min_speed, input_timing=input_timing)
    if X.shape[0] <= X.shape[1]:
        raise ValueError(f"only {X.shape[0]} usable rows for {X.shape[1]} parameters after dropping standstill "
                         f"and filter transients (the log has {info['n_rows']} rows): accepted is a longer log "
                         "with motion")
    if resolution is None:
        resolution = quantum(info["x"])
    elif not (math.isfinite(resolution) and resolution >= 0):
        raise ValueError(f"resolution = {resolution!r}: accepted is a number >= 0 [m] (0: not quantized)")
    fit, sigma2, ratio, excess, predicted, aliased = _noise_fit(X, y, names, info, resolution or None)
    _check_determined(fit, names)
    scale = kf if units == "N" else 1.0
    th = fit.theta * scale
    ci = {n: (float(lo * scale), float(hi * scale)) for n, (lo, hi) in zip(names, fit.ci95)}
    warnings = separability_warnings(fit, LABELS)
    if excess and sigma2 == 0.0:
        warnings.append("the log shows no position noise, so the intervals are the standard least-squares ones, "
                        "which count the equation error as uncorrelated between rows")
    elif excess:
        what = (f"the position noise ({math.sqrt(sigma2) * 1e9:.3g} nm RMS) and its quantization step of "
                f"{resolution * 1e9:.4g} nm explain" if resolution else
                f"the position noise ({math.sqrt(sigma2) * 1e9:.3g} nm RMS) explains")
        warnings.append(f"the equation error is {ratio:.3g} times what {what}: "
                        "the model leaves something out (cogging "
                        "harmonics not fitted, compliance, friction beyond Coulomb, input timing), and the intervals "
                        "count that part as uncorrelated between rows")
    if aliased > QUANTIZATION_ALIASED:
        warnings.append(f"the position's quantization leaves {aliased:.3g} times the equation error that white noise "
                        f"of its size (q/sqrt(12), q = {resolution * 1e9:.4g} nm) would: the motion runs near whole "
                        "encoder steps per sample, where the quantization error falls in the fit's pass band and can "
                        "hide model errors of that size; excite at speeds with a fractional number of steps per "
                        "sample (v Ts / q not an integer)")
    est = dict(zip(names, th))
    cog = None
    if pitch is not None:
        amps, phs = [], []
        C = fit.cov * scale * scale
        tq = t_quantile(fit.dof)
        for h in range(1, int(harmonics) + 1):
            i = names.index(f"a{h}")
            a, b = th[i], th[i + 1]
            A, phi = math.hypot(a, b), math.atan2(b, a)
            Ci = C[i:i + 2, i:i + 2]
            ga = np.array([a, b]) / A if A > 0 else np.array([1.0, 0.0])
            gp = np.array([-b, a]) / A**2 if A > 0 else np.zeros(2)
            hA = tq * math.sqrt(max(float(ga @ Ci @ ga), 0.0)) if np.all(np.isfinite(Ci)) else math.inf
            hP = tq * math.sqrt(max(float(gp @ Ci @ gp), 0.0)) if np.all(np.isfinite(Ci)) else math.inf
            amps.append(float(A))
            phs.append(float(phi))
            ci[f"A{h}"] = (A - hA, A + hA)
            ci[f"phi{h}"] = (phi - hP, phi + hP)
        cog = {"pitch": float(pitch), "harmonics": list(range(1, int(harmonics) + 1)), "amplitudes": amps,
               "phases": phs}
    for n in ("mass", "viscous", "coulomb"):
        lo, hi = ci[n]
        if not (hi - lo < 2 * abs(est[n])):
            warnings.append(f"{LABELS[n]} is not determined by this log: its 95 % interval [{lo:.4g}, {hi:.4g}] "
                            "includes zero")
    warnings += motion_warnings(info["Ts"], info["position_range"], info["speed_peak"], math.sqrt(sigma2),
                                resolution or None)
    corr = fit.correlation()
    return MotionEstimate(
        units=units, kf=float(kf), mass=float(est["mass"]), viscous=float(est["viscous"]),
        coulomb=float(est["coulomb"]), bias=float(est["bias"]), cogging=cog, ci95=ci,
        residual_rms=fit.residual_rms * scale, condition_number=fit.condition_number, n_rows=info["n_rows"],
        n_used=int(X.shape[0]), cutoff=info["cutoff"], Ts=info["Ts"], warnings=tuple(dict.fromkeys(warnings)),
        correlation={f"{names[i]}/{names[j]}": float(corr[i, j]) for i in range(len(names))
                     for j in range(i + 1, len(names))},
        input_peak=info["input_peak"] * scale, position_range=info["position_range"], speed_peak=info["speed_peak"],
        position_noise=math.sqrt(sigma2), residual_ratio=float(ratio), quantum=resolution or None,
        predicted_rms=predicted * scale)


def _check_determined(fit, names) -> None:
    """ValueError unless the log determines the fit: every estimate finite with a bounded
    interval, and a mass whose interval excludes zero (every stage has a mass; a log whose
    acceleration is noise does not say which)."""
    bad = [n for n, th, (lo, hi) in zip(names, fit.theta, fit.ci95)
           if not (math.isfinite(th) and math.isfinite(lo) and math.isfinite(hi))]
    if bad:
        raise ValueError(f"the log does not determine {', '.join(LABELS.get(n, n) for n in bad)}: "
                         f"{'its' if len(bad) == 1 else 'their'} 95 % interval is unbounded (the regression has "
                         f"{fit.rank} independent directions for {len(names)} parameters); accepted is a log whose "
                         "motion excites every parameter (speeds in both directions, accelerations)")
    i = names.index("mass")
    lo, hi = fit.ci95[i]
    if not lo > 0:
        raise ValueError(f"the log does not determine the mass M: its estimate {fit.theta[i]:.4g} has the 95 % "
                         f"interval [{lo:.4g}, {hi:.4g}], which reaches zero or below (the acceleration in the log is "
                         "mostly noise); accepted is a log with accelerations that stand out of the position noise")


def _noise_fit(X, y, names, info, q: float | None = None):
    """The least-squares fit with the covariance of :mod:`linmotor.identify.noise`.

    Returns (fit, sigma^2, ratio, excess, predicted, aliased): the fit with its covariance and
    intervals replaced, the position-noise variance found in the log, the equation-error RMS over
    the RMS that noise and quantization predict, whether the ratio exceeds RESIDUAL_EXCESS, that
    predicted RMS, and its ratio to the white-noise prediction with the quantizer's q^2/12 (0 when
    not quantized). A quantized log (step ``q``) predicts with
    :func:`linmotor.identify.noise.quantization_prediction`, and the white-noise covariance is
    scaled by the predicted variance over the white prediction when that is larger (quantization
    error passing the filter). Then the excess share (1 - 1/ratio^2) of the standard covariance is
    added; a log without noise (ratio infinite) gets the standard covariance.
    """
    import dataclasses

    fit = ols(X, y, names)
    sigma2 = sensor_noise_variance(info["x"], info["moving"])
    cov, e_noise = propagated_covariance(X, fit.theta, names, info, sigma2)
    predicted, aliased = e_noise, 0.0
    if q:
        predicted, sw2 = quantization_prediction(fit.theta, names, info, q, sigma2)
        if sigma2 > 0 and e_noise > 0:
            aliased = predicted / (e_noise * math.sqrt((sw2 + q * q / 12.0) / sigma2))
        if e_noise > 0 and predicted > e_noise:
            cov = cov * (predicted / e_noise) ** 2
    ratio = fit.residual_rms / predicted if predicted > 0 else math.inf
    excess = ratio > RESIDUAL_EXCESS
    if excess:
        cov = cov + (1.0 - 1.0 / ratio ** 2) * np.where(np.isfinite(fit.cov), fit.cov, 0.0)
    cov[~np.isfinite(fit.cov)] = np.inf  # directions the data do not see stay unbounded
    hw = t_quantile(fit.dof) * np.sqrt(np.clip(np.diag(cov), 0.0, None))
    ci = np.column_stack((fit.theta - hw, fit.theta + hw))
    return dataclasses.replace(fit, cov=cov, ci95=ci), sigma2, ratio, excess, predicted, aliased
