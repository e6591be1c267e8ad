"""Stability margins of a discrete-time loop gain, found on the unit circle.

Gain crossovers (|L| = 1) and phase crossovers (L real and negative) are bracketed on a dense
logarithmic grid up to the Nyquist frequency and refined with ``scipy.optimize.brentq``; the
modulus margin ``min |1 + L|`` (= 1 / max |S|) is the grid minimum refined by a bounded scalar
minimization. With several crossovers (a structural mode) the worst margin is reported and
every crossover is listed: the phase margin is ``angle(-L)`` in (-180, 180] degrees at the gain
crossover where its magnitude is smallest (a negative value there: adding that much phase
*lead* reaches -1); the gain margin is the smallest positive ``-20 log10 |L|`` over the phase
crossovers (the gain increase that destabilizes), or, with none positive, the one of
smallest magnitude (a gain reduction margin).
"""

from __future__ import annotations

import math

import numpy as np

#: grid points per decade of the search
PER_DECADE = 400


def _grid(fn: float, f_lo: float) -> np.ndarray:
    n = int(PER_DECADE * math.log10(fn / f_lo)) + 2
    return np.unique(np.concatenate((np.logspace(math.log10(f_lo), math.log10(fn), n)[:-1], [fn * (1 - 1e-12)])))


def margins(model, f_lo: float = 1e-2) -> dict:
    """Margins of ``model.L`` (a :class:`linmotor.analysis.LoopModel`) as a JSON-ready dict.

    Keys: ``closed_loop_stable``, ``crossover_hz``, ``phase_margin_deg``, ``gain_margin_db``,
    ``gain_margin_hz`` (the phase crossover where it is found), ``sensitivity_peak_db``,
    ``sensitivity_peak_hz``, ``modulus_margin``, ``modulus_margin_hz`` (the same frequency),
    ``gain_crossovers_hz``, ``phase_crossovers_hz`` (all of them), ``max_closed_loop_pole``
    (largest |z| of the closed loop), ``nyquist_hz``. A margin with no crossover is None
    (JSON null), and so are the sensitivity peak and modulus margin of an unstable loop.
    """
    fn = model.nyquist_hz

    def L(x):
        return model.response(model.L, np.atleast_1d(x))

    out = band_margins(L, f_lo, fn, nyquist=True)
    poles = np.abs(np.asarray(model.closed.poles()))
    pmax = float(poles.max()) if poles.size else 0.0
    return stability_fields(out, bool(pmax < 1.0), pmax, fn)


def stability_fields(out: dict, stable, pmax, fn) -> dict:
    """``out`` of :func:`band_margins` in the record's order, with the stability verdict ``stable``
    (True, False or None: unknown), the largest closed-loop pole ``pmax`` and Nyquist ``fn``; the
    sensitivity peak and modulus margin are kept only for a loop not known to be unstable."""
    keep = stable is not False   # |S| is a steady-state gain only for a stable loop
    rec = {"closed_loop_stable": stable}
    rec.update({k: out[k] for k in ("crossover_hz", "phase_margin_deg", "gain_margin_db", "gain_margin_hz")})
    rec.update({
        "sensitivity_peak_db": float(-20 * np.log10(out["modulus_margin"])) if keep else None,
        "sensitivity_peak_hz": out["modulus_margin_hz"] if keep else None,
        "modulus_margin": out["modulus_margin"] if keep else None,
        "modulus_margin_hz": out["modulus_margin_hz"] if keep else None,
        "gain_crossovers_hz": out["gain_crossovers_hz"],
        "phase_crossovers_hz": out["phase_crossovers_hz"],
        "max_closed_loop_pole": pmax,
        "nyquist_hz": fn,
    })
    return rec


def band_margins(L, f_lo: float, f_hi: float, nyquist: bool) -> dict:
    """Crossovers, margins and ``min |1 + L|`` of the loop gain ``L`` (a function of frequencies
    [Hz] returning complex values) between ``f_lo`` and ``f_hi``; ``nyquist``: ``f_hi`` is the
    Nyquist frequency, where a discrete L is real (a phase crossover if negative)."""
    from scipy.optimize import brentq, minimize_scalar

    f = _grid(f_hi, f_lo)
    Lf = L(f)
    mag = np.log(np.abs(Lf))
    gcs = []
    for i in np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:])):
        gcs.append(brentq(lambda x: float(np.log(np.abs(L(x)[0]))), f[i], f[i + 1], xtol=1e-12 * f[i]))
    pcs = []
    im = Lf.imag
    for i in np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:])):
        if Lf.real[i] < 0 or Lf.real[i + 1] < 0:
            x = brentq(lambda x: float(L(x)[0].imag), f[i], f[i + 1], xtol=1e-12 * f[i])
            if L(x)[0].real < 0:
                pcs.append(x)
    if nyquist:
        fn = f_hi
        Lfn = L(fn)[0]   # at Nyquist L is real: a phase crossover if negative
        if abs(Lfn.imag) < 1e-9 * abs(Lfn) and Lfn.real < 0 and (not pcs or abs(pcs[-1] / fn - 1) > 1e-6):
            pcs.append(fn)
    pm = [float(np.degrees(np.angle(-L(x)[0]))) for x in gcs]
    gm = [float(-20 * np.log10(np.abs(L(x)[0]))) for x in pcs]
    out = {"crossover_hz": None, "phase_margin_deg": None, "gain_margin_db": None, "gain_margin_hz": None}
    if pm:  # the crossover nearest to -1 in phase, either way (a resonance peak crossing 0 dB can sit at +-150 deg)
        i = int(np.argmin(np.abs(pm)))
        out["crossover_hz"], out["phase_margin_deg"] = float(gcs[i]), pm[i]
    if gm:
        pos = [j for j, g in enumerate(gm) if g > 0]
        j = min(pos, key=lambda j: gm[j]) if pos else int(np.argmin(np.abs(gm)))
        out["gain_margin_db"], out["gain_margin_hz"] = gm[j], float(pcs[j])
    d = np.abs(1 + Lf)
    i = int(np.argmin(d))
    lo, hi = f[max(i - 1, 0)], f[min(i + 1, f.size - 1)]
    r = minimize_scalar(lambda x: float(np.abs(1 + L(x)[0])), bounds=(lo, hi), method="bounded",
                        options={"xatol": 1e-10 * hi})
    fm, mm = (float(r.x), float(r.fun)) if r.fun < d[i] else (float(f[i]), float(d[i]))
    out.update({"modulus_margin": mm, "modulus_margin_hz": fm, "gain_crossovers_hz": [float(x) for x in gcs],
                "phase_crossovers_hz": [float(x) for x in pcs], "phase_margins_deg": pm})
    return out
