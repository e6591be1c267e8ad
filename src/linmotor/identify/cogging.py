"""Cogging map identification: pitch, harmonic amplitudes and phases from a blocked-force map.

The DCARC paper (Section V.A, Fig. 2) blocks the motor, reads an external force sensor at
zero input every 1 mm over 0.05-0.38 m, finds the magnet pitch P = 50 mm by a frequency
analysis and keeps the harmonics that dominate, which fixes the basis S_r of eq (3)/(38).
A map row (x, F) is the resisting cogging force of the plant at x, modelled as

    F(x) = c + sum_{h=1..N} a_h sin(2 pi h x / P) + b_h cos(2 pi h x / P)
         = c + sum_h A_h sin(2 pi h x / P + phi_h),  A_h = hypot(a_h, b_h), phi_h = atan2(b_h, a_h)

(the convention of :class:`linmotor.plant.CoggingHarmonics`; ``c`` absorbs a sensor offset).

Method
------
* pitch ``auto``: Lomb-Scargle periodogram (scipy.signal.lombscargle, which takes irregular
  spacing and gaps), its significant peaks, and the fundamental as the largest spatial
  frequency of which every significant peak is an integer multiple; then refined by
  nonlinear least squares over P (scipy.optimize.minimize_scalar on the residual of the
  linear fit, variable projection), not left at the FFT bin;
* number of harmonics ``auto``: the N in 1..N_max that minimizes the Bayesian information
  criterion BIC = n ln(RSS/n) + k ln n;
* amplitudes, phases and their 95 % intervals: the linear least squares at the refined
  pitch, with the Gauss-Newton covariance of all parameters (pitch included) and the delta
  method for (A_h, phi_h).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .plausible import map_warnings

from .ols import covariance, ols, t_quantile


@dataclass(frozen=True)
class CoggingEstimate:
    """The identified cogging series and its 95 % intervals (SI units of the map)."""

    pitch: float
    harmonics: tuple
    amplitudes: tuple
    phases: tuple
    offset: float
    ci95: dict                 # name -> (lo, hi): pitch, A1.., phi1.., a1, b1, .., offset
    residual_rms: float
    condition_number: float
    n_rows: int
    harmonics_rule: str        # 'given' or 'BIC'
    pitch_rule: str            # 'given' or 'Lomb-Scargle + least squares'
    spectrum: tuple = field(default=(), repr=False)   # (spatial frequency [1/m], amplitude [N])
    bic: dict = field(default_factory=dict, repr=False)
    warnings: tuple = ()

    def force(self, x) -> np.ndarray:
        """The identified series (without the offset) at positions x."""
        x = np.asarray(x, float)
        w = 2 * np.pi / self.pitch
        return sum(a * np.sin(h * w * x + p) for a, p, h in zip(self.amplitudes, self.phases, self.harmonics))

    def weights(self) -> list:
        """[a_1, b_1, ..., a_N, b_N]: the sin/cos weights of eq (3) (A_r of the DCARC paper)."""
        out = []
        for a, p in zip(self.amplitudes, self.phases):
            out += [a * math.cos(p), a * math.sin(p)]
        return out

    def to_json(self) -> dict:
        return {"cogging": {"pitch": self.pitch, "harmonics": list(self.harmonics),
                            "amplitudes": list(self.amplitudes), "phases": list(self.phases)},
                "offset": self.offset, "ci95": {k: list(v) for k, v in self.ci95.items()},
                "residual_rms": self.residual_rms, "condition_number": self.condition_number,
                "n_rows": self.n_rows, "harmonics_rule": self.harmonics_rule, "pitch_rule": self.pitch_rule,
                "warnings": list(self.warnings)}


def basis(x, pitch: float, harmonics) -> np.ndarray:
    """Columns sin(2 pi h x/P), cos(2 pi h x/P) for each h (eq (3), eq (38) for h = 1, 2, 3)."""
    x = np.asarray(x, float)
    w = 2 * np.pi / pitch
    cols = []
    for h in harmonics:
        cols += [np.sin(h * w * x), np.cos(h * w * x)]
    return np.column_stack(cols) if cols else np.zeros((x.size, 0))


#: rows from which the residual of a trial pitch is solved by the normal equations (a few times
#: faster than the SVD of lstsq on a long map, whose sin/cos columns over many pitches are
#: close to orthogonal, so nothing is lost); shorter maps keep lstsq
NORMAL_EQUATIONS_ROWS = 20_000


def _design(x, pitch, n):
    if x.size < NORMAL_EQUATIONS_ROWS:
        return np.column_stack((basis(x, pitch, range(1, n + 1)), np.ones(x.size)))
    return _design_rows(x, pitch, n)


def _design_rows(x, pitch, n):
    """The design of a long map: one sin and cos, the higher harmonics by the angle-addition
    recurrence, in place."""
    X = np.empty((x.size, 2 * n + 1), order="F")  # contiguous columns
    th = (2 * np.pi / pitch) * x
    s1, c1 = np.sin(th), np.cos(th)
    X[:, 0], X[:, 1] = s1, c1
    for h in range(1, n):
        s, c = X[:, 2 * h - 2], X[:, 2 * h - 1]
        np.multiply(s, c1, out=X[:, 2 * h])
        X[:, 2 * h] += c * s1
        np.multiply(c, c1, out=X[:, 2 * h + 1])
        X[:, 2 * h + 1] -= s * s1
    X[:, -1] = 1.0
    return X


#: rows of the design matrix built at a time for the normal equations of a long map
_BLOCK = 65_536


def _gram(x, f, pitch, n):
    """(X^T X, X^T f, f.f) of the design of ``n`` harmonics, built a block of rows at a time."""
    G, b = np.zeros((2 * n + 1, 2 * n + 1)), np.zeros(2 * n + 1)
    for i in range(0, x.size, _BLOCK):
        X = _design_rows(x[i:i + _BLOCK], pitch, n)
        G += X.T @ X
        b += X.T @ f[i:i + _BLOCK]
    return G, b, float(f @ f)


def _rss(x, f, pitch, n):
    if x.size >= NORMAL_EQUATIONS_ROWS:
        G, b, ff = _gram(x, f, pitch, n)
        rss = _gram_rss(G, b, ff)
        if rss >= 1e-6 * ff:
            return rss
    X = _design(x, pitch, n)
    th, *_ = np.linalg.lstsq(X, f, rcond=None)
    r = f - X @ th
    return float(r @ r)


def _gram_rss(G, b, ff) -> float:
    """RSS = f.f - b.theta of the normal equations G theta = b (G = X^T X, b = X^T f); the
    caller computes it from the residual itself when it is below 1e-6 f.f (digits lost)."""
    from scipy.linalg import LinAlgError, solve

    try:
        th = solve(G, b, assume_a="pos")
    except LinAlgError:
        th = np.linalg.lstsq(G, b, rcond=None)[0]
    return max(ff - float(b @ th), 0.0)


def check_map(x, f) -> tuple[np.ndarray, np.ndarray]:
    """Finite, sorted, distinct positions; raises ValueError naming the problem."""
    x = np.asarray(x, float).ravel()
    f = np.asarray(f, float).ravel()
    if x.size != f.size:
        raise ValueError(f"positions and forces differ in length ({x.size} and {f.size})")
    bad = ~(np.isfinite(x) & np.isfinite(f))
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"row {i + 1} is not finite (position {float(x[i])!r}, force {float(f[i])!r}): accepted are finite numbers")
    for name, a, unit, bound in (("position", x, "m", 1e3), ("force", f, "N", 1e9)):
        big = float(np.max(np.abs(a))) if a.size else 0.0
        if big > bound:
            raise ValueError(f"a {name} is {big:g} {unit}: accepted are {name}s within {bound:g} {unit} "
                             f"({name} in {'metres' if unit == 'm' else 'newtons'})")
    order = np.argsort(x, kind="stable")
    x, f = x[order], f[order]
    if np.any(np.diff(x) == 0):
        i = int(np.argmax(np.diff(x) == 0))
        raise ValueError(f"position {float(x[i])!r} appears twice: accepted is one row per position")
    return x, f


#: the most (rows x frequencies) evaluated by the exact Lomb-Scargle periodogram; a larger map's
#: spectrum is the FFT of its bin-averaged grid (work and memory linear in the rows, N log N time)
EXACT_WORK = 2e6
#: rows x frequencies of one call of scipy's lombscargle (it holds a few such arrays at once)
_CHUNK = 2e6
#: the most cells of the grid of a large map
MAX_GRID = 2**22


class Periodogram:
    """Amplitude spectrum [N] of a map's values at a fixed grid of spatial frequencies [1/m]
    (:attr:`freqs`, from 1/span to the Nyquist limit of the median spacing, ``oversample``
    points per Rayleigh resolution 1/span).

    Up to :data:`EXACT_WORK` rows x frequencies: the Lomb-Scargle periodogram (irregular spacing
    and gaps taken as they are; 2 sqrt(P/n) is the amplitude of the sinusoid fitted at each
    frequency), evaluated a block of frequencies at a time so that its memory stays bounded.
    Beyond: the values are averaged into cells of four median spacings (empty cells are zero,
    the classical gapped periodogram), zero-padded to ``oversample`` times the span and
    transformed by an FFT; the amplitude is 2 |F| / (filled cells), and :meth:`peak` places a
    maximum between the bins (a parabola through the three largest). Its peaks are only the
    start of the pitch's least-squares refinement, which uses every row.
    """

    def __init__(self, x, oversample: int = 10):
        self.x = x
        span = float(x[-1] - x[0])
        dx = float(np.median(np.diff(x)))
        fmax = 0.5 / dx
        n_freq = (fmax - 1.0 / span) * oversample * span
        self.exact = x.size * n_freq <= EXACT_WORK
        if self.exact:
            self.freqs = np.arange(1.0 / span, fmax, 1.0 / (oversample * span))
            return
        from scipy.fft import next_fast_len

        # cells of about four rows: a cell left empty by jitter in the positions would be a
        # periodic gap, whose images in the spectrum could be taken for harmonics
        cell = max(4 * dx, span / (MAX_GRID - 1))
        self.cells = np.rint((x - x[0]) / cell).astype(np.int64)
        n_cells = int(self.cells[-1]) + 1
        self.counts = np.bincount(self.cells, minlength=n_cells).astype(float)
        self.filled = int(np.count_nonzero(self.counts))
        self.n_fft = next_fast_len(oversample * n_cells, real=True)
        k = np.arange(self.n_fft // 2 + 1)
        fk = k / (self.n_fft * cell)
        self.keep = (fk >= 1.0 / span * (1 - 1e-12)) & (fk < 0.5 / cell)
        self.freqs = fk[self.keep]

    def peak(self, a) -> float:
        """The frequency of the largest value of spectrum ``a`` (between bins for the FFT)."""
        k = int(np.argmax(a))
        if self.exact or not 0 < k < a.size - 1:
            return float(self.freqs[k])
        y0, y1, y2 = a[k - 1], a[k], a[k + 1]
        den = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / den if den < 0 else 0.0
        return float(self.freqs[k] + shift * (self.freqs[1] - self.freqs[0]))

    def __call__(self, r) -> np.ndarray:
        """The amplitude spectrum of values ``r`` (their mean removed first) at the rows' positions."""
        r = np.asarray(r, float)
        if self.exact:
            from scipy.signal import lombscargle

            step = max(1, int(_CHUNK // max(self.x.size, 1)))
            w = 2 * np.pi * self.freqs
            p = np.concatenate([lombscargle(self.x, r, w[i:i + step]) for i in range(0, w.size, step)]) \
                if w.size else np.zeros(0)
            return 2.0 * np.sqrt(np.clip(p, 0.0, None) / self.x.size)
        sums = np.bincount(self.cells, weights=r - float(np.mean(r)), minlength=self.counts.size)
        grid = np.divide(sums, self.counts, out=np.zeros_like(sums), where=self.counts > 0)
        spec = np.abs(np.fft.rfft(grid, self.n_fft))[self.keep]
        return 2.0 * spec / max(self.filled, 1)


def spectrum(x, f, oversample: int = 10):
    """Amplitude spectrum of a map (irregular spacing allowed; see :class:`Periodogram`).

    Returns spatial frequencies [1/m] from 1/span to the Nyquist of the median spacing and
    the amplitude [N] of a sinusoid fitted at each.
    """
    pg = Periodogram(x, oversample)
    return pg.freqs, pg(f - f.mean())


def spectral_peaks(x, f, periodogram: Periodogram, rel_height: float = 0.1, max_peaks: int = 8):
    """Frequencies of the significant sinusoids of a map, by prewhitening: take the largest
    peak of the periodogram, fit every peak found so far by least squares, subtract, repeat while
    the next peak is at least ``rel_height`` of the first (so that a strong harmonic's
    side lobes are never taken for harmonics of their own)."""
    found, first = [], None
    r = f - f.mean()
    for _ in range(max_peaks):
        a = periodogram(r)
        k = int(np.argmax(a))
        if first is None:
            first = a[k]
        elif a[k] < rel_height * first:
            break
        found.append(periodogram.peak(a))
        X = np.column_stack([np.ones(x.size)] + [g(2 * np.pi * fk * x) for fk in found for g in (np.sin, np.cos)])
        th, *_ = np.linalg.lstsq(X, f, rcond=None)
        r = f - X @ th
    return np.array(found)


def fundamental(peaks, span: float, max_harmonic: int = 12):
    """The fundamental spatial frequency: the largest f0 >= 1/span of which every peak is an
    integer multiple (to half the Rayleigh resolution 1/span). Returns (f0, highest harmonic)."""
    tol = 0.5 / span
    best = None
    for fk in peaks:
        for n in range(1, max_harmonic + 1):
            f0 = fk / n
            if f0 < 1.0 / span * 0.999:
                break
            m = np.round(peaks / f0)
            if np.all(m >= 1) and np.all(np.abs(peaks - m * f0) <= tol * np.maximum(1.0, m / 2)):
                if best is None or f0 > best[0]:
                    best = (f0, int(m.max()))
    if best is None:
        best = (float(peaks[0]), 1)
    return best


def _refine_pitch(x, f, p0, n, span):
    from scipy.optimize import minimize_scalar

    f0 = 1.0 / p0
    half = 0.5 / (span * max(n, 1))
    res = minimize_scalar(lambda fr: _rss(x, f, 1.0 / fr, n), bounds=(f0 - half, f0 + half), method="bounded",
                          options={"xatol": 1e-9 * f0})
    return 1.0 / float(res.x)


def identify_cogging(x, f, pitch: float | str = "auto", harmonics: int | str = "auto",
                     max_harmonics: int = 12) -> CoggingEstimate:
    """Identify the cogging series from a blocked-force map (position x [m], force F [N]).

    ``pitch``: a number [m] or ``'auto'``; ``harmonics``: a number N (harmonics 1..N) or
    ``'auto'`` (BIC). Raises ValueError for a map that cannot determine the series.
    """
    x, f = check_map(x, f)
    span = float(x[-1] - x[0]) if x.size else 0.0
    if x.size < 5:
        raise ValueError(f"the map has {x.size} rows: accepted is at least 5 (one pitch sampled well)")
    warnings = []
    if float(np.ptp(f)) <= 1e-12 * max(1.0, float(np.max(np.abs(f)))):
        raise ValueError("the force column is constant: a cogging map varies with position (accepted is a map "
                         "of the holding force at each position)")
    pg = Periodogram(x)
    freqs, amp = pg.freqs, pg(f - f.mean())
    if pitch == "auto":
        f0, hi = fundamental(spectral_peaks(x, f, pg), span)
        p0 = 1.0 / f0
        if span < p0 * (1 - 1e-9):
            raise ValueError(f"the map spans {span:g} m, shorter than one pitch ({p0:g} m)")
        n_ref = max(1, hi)
        pitch_rule = "Lomb-Scargle + least squares"
    else:
        p0 = float(pitch)
        if not (math.isfinite(p0) and p0 > 0):
            raise ValueError(f"pitch = {pitch!r}: accepted is a number > 0 [m] or auto")
        if span < p0 * (1 - 1e-9):
            raise ValueError(f"the map spans {span:g} m, shorter than one pitch ({p0:g} m): "
                             "accepted is a map over at least one pitch")
        dx = float(np.median(np.diff(x)))
        if p0 < 2.0 * dx:  # the fundamental itself above the map's spatial Nyquist limit
            raise ValueError(f"pitch = {p0:g} m is invalid for a map sampled every {dx:g} m: accepted is a "
                             f"pitch of at least two map steps ({2 * dx:g} m)")
        n_ref = None
        pitch_rule = "given"
    dx_max = float(np.max(np.diff(x)))
    dx_med = float(np.median(np.diff(x)))
    n_nyq = max(1, int(math.floor(p0 / (2.0 * dx_med) * 0.999)))
    n_rows_cap = max(1, (x.size - 3) // 2 - 1)
    if harmonics == "auto":
        n_max = max(1, min(max_harmonics, n_nyq, n_rows_cap))
    else:
        n_given = int(harmonics)
        if n_given < 1 or n_given != harmonics:
            raise ValueError(f"harmonics = {harmonics!r}: accepted is an integer >= 1 or auto")
        if 2 * n_given + 1 + (pitch == "auto") >= x.size:
            raise ValueError(f"the map has {x.size} rows for {2 * n_given + 1} parameters "
                             f"(harmonics = {n_given}): accepted is more rows than parameters")
        if n_given > n_nyq:
            raise ValueError(f"harmonics = {n_given} is invalid for pitch {p0:g} m and a map sampled every "
                             f"{dx_med:g} m: harmonic {n_given} is above the map's spatial Nyquist limit (it would "
                             f"alias onto a lower one); accepted is at most {n_nyq} harmonics")
        n_max = n_given
    if pitch == "auto":
        p_hat = _refine_pitch(x, f, p0, min(n_ref, n_max), span)
    else:
        p_hat = p0
    bic = {}
    if harmonics == "auto":
        n = x.size
        if n >= NORMAL_EQUATIONS_ROWS:  # one design of n_max harmonics; each k a block of its Gram matrix
            Gb, bb, ff = _gram(x, f, p_hat, n_max)
        for k in range(1, n_max + 1):
            if n >= NORMAL_EQUATIONS_ROWS:
                cols = [*range(2 * k), 2 * n_max]
                rss = _gram_rss(Gb[np.ix_(cols, cols)], bb[cols], ff)
                if rss < 1e-6 * ff:
                    rss = _rss(x, f, p_hat, k)
            else:
                rss = _rss(x, f, p_hat, k)
            npar = 2 * k + 1 + (pitch == "auto")
            bic[k] = n * math.log(max(rss, 1e-300) / n) + npar * math.log(n)
        n_h = min(bic, key=bic.get)
        if pitch == "auto" and n_h != n_ref:
            p_hat = _refine_pitch(x, f, p_hat, n_h, span)
        h_rule = "BIC"
    else:
        n_h = n_max
        h_rule = "given"
    if pitch == "auto" and span < 2 * p_hat:
        raise ValueError(f"the map spans {span:g} m, less than two periods of the pitch found ({p_hat:.4g} m): a "
                         "period is not determined by less than two of it; accepted is a map over at least two "
                         "pitches, or the pitch given (--pitch P)")
    if pitch != "auto" and span < 2 * p_hat:
        warnings.append(f"the map spans {span:g} m, less than two pitches ({p_hat:g} m): the series is fitted to "
                        "less than two periods of it")
    if dx_max > p_hat / 2:
        warnings.append(f"the map has a gap of {dx_max:g} m, more than half a pitch: the fit relies on the "
                        "periodicity across it")
    names = [nm for h in range(1, n_h + 1) for nm in (f"a{h}", f"b{h}")] + ["offset"]
    X = _design(x, p_hat, n_h)
    fit = ols(X, f, names)
    if fit.rank < X.shape[1] or fit.condition_number > 1e8:
        raise ValueError(f"the map does not resolve {n_h} harmonics of pitch {p_hat:.4g} m (condition number "
                         f"{fit.condition_number:.3g} of the regression): accepted are fewer harmonics, or a "
                         "longer or denser map")
    th = fit.theta
    # Gauss-Newton covariance with the pitch as a parameter (when it was estimated)
    if pitch == "auto":
        w = 2 * np.pi / p_hat
        dP = np.zeros(x.size)
        for h in range(1, n_h + 1):
            a, b = th[2 * h - 2], th[2 * h - 1]
            dP += (a * np.cos(h * w * x) - b * np.sin(h * w * x)) * (-h * w * x / p_hat)
        J = np.column_stack((X, dP))
        dof = x.size - J.shape[1]
        cov, cond, _ = covariance(J, fit.residuals, dof)
    else:
        dof = x.size - X.shape[1]
        cov, cond = fit.cov, fit.condition_number
    tq = t_quantile(dof)
    ci = {}
    if pitch == "auto":
        hw = tq * math.sqrt(max(cov[-1, -1], 0.0))
        ci["pitch"] = (p_hat - hw, p_hat + hw)
    amps, phs = [], []
    for h in range(1, n_h + 1):
        i = 2 * h - 2
        a, b = th[i], th[i + 1]
        A = math.hypot(a, b)
        phi = math.atan2(b, a)
        C = cov[i:i + 2, i:i + 2]
        ga = np.array([a, b]) / A if A > 0 else np.array([1.0, 0.0])
        gp = np.array([-b, a]) / A**2 if A > 0 else np.array([0.0, 0.0])
        hA = tq * math.sqrt(max(float(ga @ C @ ga), 0.0))
        hP = tq * math.sqrt(max(float(gp @ C @ gp), 0.0)) if A > 0 else math.pi
        amps.append(A)
        phs.append(phi)
        ci[f"A{h}"] = (A - hA, A + hA)
        ci[f"phi{h}"] = (phi - hP, phi + hP)
    for k, nm in enumerate(names):
        hk = tq * math.sqrt(max(cov[k, k], 0.0))
        ci[nm] = (th[k] - hk, th[k] + hk)
    if all(ci[f"{w}{h}"][0] <= 0.0 <= ci[f"{w}{h}"][1] for h in range(1, n_h + 1) for w in "ab"):
        warnings.append("no harmonic stands out of the map's noise (every sin/cos weight's interval holds 0): "
                        "the pitch and the series are not determined by this map")
    warnings += map_warnings((float(x[0]), float(x[-1])), float(p_hat))
    return CoggingEstimate(
        pitch=float(p_hat), harmonics=tuple(range(1, n_h + 1)), amplitudes=tuple(amps), phases=tuple(phs),
        offset=float(th[-1]), ci95={k: (float(a), float(b)) for k, (a, b) in ci.items()},
        residual_rms=fit.residual_rms, condition_number=float(cond), n_rows=int(x.size), harmonics_rule=h_rule,
        pitch_rule=pitch_rule, spectrum=(freqs, amp), bic=bic, warnings=tuple(warnings))
