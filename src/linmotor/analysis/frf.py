"""The loop against a measured plant: frequency response data, its CSV file, and margins.

A servo engineer knows the real plant through a measured frequency response P(f) from the input
(the current or voltage command, in the scenario's input units) to the measured position [m].
:class:`FRF` holds one as a python-control ``FrequencyResponseData`` (with the coherence of each
line); :func:`read_csv` / :func:`write_csv` are its file format (docs/analysis.md, *Measured
FRF*). :func:`frf_loop` closes the scenario's controller, exactly as the loop model has it (its
linear part, the velocity filter, the computation delay and ``u_prev``: :func:`controller_response`),
around the measured plant, ``L(f) = -K(f) P(f)``; :func:`frf_margins` gives the same fields as
:func:`linmotor.analysis.margins`, found on the measured band.

Between the measured lines, P is interpolated in log-magnitude and unwrapped phase against log
frequency (``scipy.interpolate.PchipInterpolator``: monotone, no overshoot between lines); the
controller is evaluated exactly. Nothing is extrapolated outside the band.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from .. import validate as V
from .operating import DEFAULT_VELOCITY

#: coherence above which a line counts as well measured (docs/analysis.md)
GOOD_COHERENCE = 0.99
#: the columns of the CSV format: frequency, then one pair of the two, then the optional coherence
F_COLUMN = "f_hz"
POLAR = ("magnitude", "phase_deg")
POLAR_DB = ("magnitude_db", "phase_deg")
CARTESIAN = ("real", "imag")
COHERENCE = "coherence"


class FRF(ct.FrequencyResponseData):
    """A SISO python-control ``FrequencyResponseData`` at the frequencies ``f_hz`` [Hz] (``omega``
    = 2 pi f), with ``coherence`` per line (None: not known) and named extras as attributes."""

    def __init__(self, response, f_hz, *, dt=True, coherence=None, name=None, **extra):
        f = np.asarray(f_hz, float).ravel()
        r = np.asarray(response, complex).ravel()
        super().__init__(r, 2 * np.pi * f, dt=dt, name=name)
        self.coherence = None if coherence is None else np.asarray(coherence, float).ravel()
        self.extra = dict(extra)
        for k, v in extra.items():
            setattr(self, k, v)

    @property
    def f_hz(self) -> np.ndarray:
        return np.asarray(self.omega, float) / (2 * np.pi)

    @property
    def values(self) -> np.ndarray:
        """The complex response at ``f_hz`` (1-D)."""
        return np.asarray(self.complex, complex).ravel()

    def good(self, threshold: float = GOOD_COHERENCE) -> np.ndarray:
        """Boolean mask of the lines with coherence >= ``threshold`` (all when it is not known)."""
        if self.coherence is None:
            return np.ones(self.f_hz.size, bool)
        return self.coherence >= threshold


# ---- the file -----------------------------------------------------------------------------

def write_csv(frf: FRF, path, header: str = "") -> None:
    """``f_hz,magnitude,phase_deg[,coherence]`` rows of ``frf`` (magnitude linear, in m per input
    unit for a plant), after ``# `` comment lines of ``header``."""
    from ..files import atomic_write

    cols = [F_COLUMN, *POLAR] + ([COHERENCE] if frf.coherence is not None else [])
    lines = [f"# {h}" for h in header.splitlines() if h] + [",".join(cols)]
    v = frf.values
    for i, f in enumerate(frf.f_hz):
        row = [f"{f:.9g}", f"{abs(v[i]):.9g}", f"{math.degrees(np.angle(v[i])):.6f}"]
        if frf.coherence is not None:
            row.append(f"{frf.coherence[i]:.6f}")
        lines.append(",".join(row))
    text = "\n".join(lines) + "\n"
    if str(path) == "-":
        import sys

        sys.stdout.write(text)
        return
    from pathlib import Path

    with atomic_write(Path(path)) as fh:
        fh.write(text)


def read_csv(path, Ts: float | None = None) -> FRF:
    """The FRF of a CSV file: ``f_hz`` and either ``magnitude`` (linear) or ``magnitude_db`` with
    ``phase_deg``, or ``real`` and ``imag``; optional ``coherence`` (0..1); ``#`` lines are
    comments. ValueError naming the file, row and column for every bad case."""
    import pandas as pd

    from ..files import check_input_file

    what = "a CSV file of a frequency response (f_hz and magnitude,phase_deg or real,imag)"
    p = check_input_file(path, what)
    try:
        df = pd.read_csv(p, skipinitialspace=True, comment="#")
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError, OSError) as exc:
        from ..files import csv_error

        raise ValueError(csv_error(path, exc, what)) from None
    from ..files import csv_duplicate

    dup = csv_duplicate(p)
    if dup is not None:
        raise ValueError(f"{path}: column {dup!r} appears twice in the header: accepted is a CSV whose columns have "
                         "distinct names")
    df.columns = [str(c).strip() for c in df.columns]
    heads = ", ".join(df.columns) or "none"
    accepted = (f"accepted are the columns {F_COLUMN} and either {'/'.join(POLAR)}, {'/'.join(POLAR_DB)} or "
                f"{'/'.join(CARTESIAN)} (optional {COHERENCE})")
    pair = next((c for c in (POLAR, POLAR_DB, CARTESIAN) if set(c) <= set(df.columns)), None)
    if F_COLUMN not in df.columns or pair is None:
        raise ValueError(f"{path}: the columns are {heads}: {accepted}")
    if len(df) < 2:
        raise ValueError(f"{path}: has {len(df)} data rows: accepted is a response at 2 or more frequencies")
    cols = {}
    for c in (F_COLUMN, *pair) + ((COHERENCE,) if COHERENCE in df.columns else ()):
        s = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float)
        bad = ~np.isfinite(s)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"{path}: row {i + 2}, column {c!r}: {df[c].iloc[i]!r} is not a finite number: "
                             "accepted are finite numbers in every row")
        cols[c] = s
    f = cols[F_COLUMN]
    if np.any(f <= 0) or np.any(np.diff(f) <= 0):
        i = int(np.argmax(f <= 0)) if np.any(f <= 0) else int(np.argmax(np.diff(f) <= 0)) + 1
        raise ValueError(f"{path}: row {i + 2}, column {F_COLUMN!r}: {f[i]!r}: accepted are frequencies > 0 Hz in "
                         "increasing order")
    if Ts is not None and f[-1] >= 0.5 / Ts:
        raise ValueError(f"{path}: frequency {f[-1]:g} Hz is at or above the scenario's Nyquist frequency "
                         f"{0.5 / Ts:g} Hz: accepted are frequencies below it (a response measured at the loop's rate)")
    if pair == CARTESIAN:
        r = cols["real"] + 1j * cols["imag"]
    else:
        mag = cols[pair[0]] if pair == POLAR else 10.0 ** (cols["magnitude_db"] / 20.0)
        if pair == POLAR and np.any(mag <= 0):
            i = int(np.argmax(mag <= 0))
            raise ValueError(f"{path}: row {i + 2}, column 'magnitude': {mag[i]!r}: accepted is a magnitude > 0 "
                             "(linear; magnitude_db for decibels)")
        r = mag * np.exp(1j * np.radians(cols["phase_deg"]))
    if np.any(r == 0):
        i = int(np.argmax(r == 0))
        raise ValueError(f"{path}: row {i + 2}: the response is 0: accepted is a nonzero response at every line")
    coh = cols.get(COHERENCE)
    if coh is not None and (np.any(coh < 0) or np.any(coh > 1 + 1e-9)):
        i = int(np.argmax((coh < 0) | (coh > 1 + 1e-9)))
        raise ValueError(f"{path}: row {i + 2}, column 'coherence': {coh[i]!r}: accepted is 0 .. 1")
    return FRF(r, f, dt=Ts if Ts is not None else True, coherence=coh, name="P", source=str(path))


# ---- the loop -------------------------------------------------------------------------------

class FRFLoop:
    """The scenario's controller around a measured plant: ``L = -K P`` on the measured band.

    ``f_hz``, ``L``, ``S`` (= 1/(1 + L)), ``T`` at the measured lines; :meth:`loop_gain` at any
    frequency of the band (P interpolated, K exact); ``plant`` the :class:`FRF`; ``model`` the loop
    model of the scenario's own plant (for comparison); ``info`` as the model's.
    """

    def __init__(self, plant: FRF, K, Ts: float, model=None, info=None):
        from scipy.interpolate import PchipInterpolator

        self.plant, self.K, self.Ts, self.model, self.info = plant, K, Ts, model, dict(info or {})
        self.f_hz = plant.f_hz
        p = plant.values
        lf = np.log(self.f_hz)
        self._mag = PchipInterpolator(lf, np.log(np.abs(p)))
        self._ph = PchipInterpolator(lf, np.unwrap(np.angle(p)))
        self.L = self.loop_gain(self.f_hz, exact=True)
        self.S = 1.0 / (1.0 + self.L)
        self.T = 1.0 - self.S

    @property
    def band(self) -> tuple[float, float]:
        return float(self.f_hz[0]), float(self.f_hz[-1])

    def plant_at(self, f_hz) -> np.ndarray:
        f = np.clip(np.asarray(f_hz, float), *self.band)
        lf = np.log(f)
        return np.exp(self._mag(lf) + 1j * self._ph(lf))

    def loop_gain(self, f_hz, exact: bool = False) -> np.ndarray:
        from .model import evaluate

        f = np.atleast_1d(np.asarray(f_hz, float))
        p = self.plant.values if exact else self.plant_at(f)
        return -evaluate(self.K, f, self.Ts) * p


def frf_loop(stage, controller, options, plant: FRF, velocity: float = DEFAULT_VELOCITY) -> FRFLoop:
    """:class:`FRFLoop` of ``controller`` (as simulated with ``options``) around the measured ``plant``."""
    from .model import controller_side, loop_model

    if not isinstance(plant, ct.FrequencyResponseData):
        raise ValueError(f"plant = {plant!r} is invalid: accepted is a python-control FrequencyResponseData")
    if not isinstance(plant, FRF):
        plant = FRF(np.asarray(plant.complex).ravel(), np.asarray(plant.omega) / (2 * np.pi), dt=plant.dt)
    fn = 0.5 / options.Ts
    if plant.f_hz[-1] >= fn:
        raise ValueError(f"the FRF reaches {plant.f_hz[-1]:g} Hz, at or above the loop's Nyquist frequency "
                         f"{fn:g} Hz: accepted is a response below it")
    V.finite("velocity", velocity)
    K, info = controller_side(stage, controller, options, velocity)
    model = loop_model(stage, controller, options, velocity=velocity)
    return FRFLoop(plant, K, options.Ts, model=model, info=info)


def frf_margins(loop: FRFLoop) -> dict:
    """The fields of :func:`linmotor.analysis.margins` for the loop around the measured plant, found
    on its band, plus ``frf_band_hz``, ``frf_lines`` and ``stability_rule``.

    ``closed_loop_stable`` by the Nyquist criterion against the scenario's model loop, whose
    open-loop poles are those of the real loop when the model describes the plant's structure
    (the rigid body's double integrator, the controller's integrator): over the band, the measured
    ``1 + L`` must turn about the origin by the same angle as the model's (the same encirclements
    of -1), and at both ends of the band point within 90 degrees of the model's (outside the band
    the model is taken as the plant). Then the verdict is the model's; a different number of
    turns with matching ends is an encirclement the model loop does not have (False); ends that
    do not match leave it undecided (None). ``max_closed_loop_pole`` is None: poles are not measured.
    """
    from .stability import band_margins, stability_fields

    lo, hi = loop.band
    out = band_margins(lambda x: loop.loop_gain(x), lo, hi, nyquist=False)
    fine = np.logspace(math.log10(lo), math.log10(hi), 4000)
    rm = 1.0 + loop.loop_gain(fine)
    rd = 1.0 + loop.model.response(loop.model.L, fine)
    am, ad = np.unwrap(np.angle(rm)), np.unwrap(np.angle(rd))
    turns = int(round(((am[-1] - am[0]) - (ad[-1] - ad[0])) / (2 * np.pi)))
    ends = all(abs(np.angle(rm[k] / rd[k])) < np.pi / 2 for k in (0, -1))
    poles = np.abs(np.asarray(loop.model.closed.poles()))
    model_stable = bool(poles.max() < 1.0) if poles.size else True
    if not ends:
        stable, rule = None, "undecided: at an end of the band the measured 1 + L points away from the model's"
    elif turns == 0:
        stable, rule = model_stable, "as the model loop: the measured 1 + L turns about the origin as the model's"
    else:
        stable, rule = False, f"the measured 1 + L turns {turns:+d} times more about the origin than the model's"
    rec = stability_fields(out, stable, None, 0.5 / loop.Ts)
    rec.update({"frf_band_hz": [lo, hi], "frf_lines": int(loop.f_hz.size), "stability_rule": rule})
    return rec


def model_agreement(loop: FRFLoop, threshold: float = GOOD_COHERENCE) -> dict:
    """Largest |L_frf / L_model| [dB] and angle [deg] over the lines of coherence >= ``threshold``
    (the measured plant against the scenario's model plant, the controller being the same)."""
    m = loop.plant.good(threshold)
    if not m.any():
        return {"frf_vs_model_max_abs_db": None, "frf_vs_model_max_abs_deg": None, "frf_coherent_lines": 0}
    r = loop.L[m] / loop.model.response(loop.model.L, loop.f_hz[m])
    return {"frf_vs_model_max_abs_db": float(np.max(np.abs(20 * np.log10(np.abs(r))))),
            "frf_vs_model_max_abs_deg": float(np.max(np.abs(np.degrees(np.angle(r))))),
            "frf_coherent_lines": int(m.sum())}
