"""Bode and Nyquist figures of a loop model, with its margins and an optional measured FRF."""

from __future__ import annotations

import numpy as np

from ..report.figures import plt  # Agg backend, set once in report.figures


def frequencies(model, f_lo: float = 0.1, n: int = 1500) -> np.ndarray:
    return np.logspace(np.log10(f_lo), np.log10(model.nyquist_hz * 0.995), n)


def bode_figure(model, m: dict, measured: dict | None = None, title: str = "", marks=()):
    """|L|, |S|, |T| and the phase of L against frequency; crossover, phase crossover and the
    sensitivity peak marked; a measured L and S drawn as points; ``marks``: (frequency, label)
    vertical lines (e.g. cogging harmonics at the measurement speed)."""
    f = frequencies(model)
    L = model.response(model.L, f)
    S = model.response(model.S, f)
    T = model.response(model.T, f)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6.2), sharex=True)
    a1.semilogx(f, 20 * np.log10(np.abs(L)), "C0", lw=1.2, label="L (model)")
    a1.semilogx(f, 20 * np.log10(np.abs(S)), "C1", lw=1.2, label="S (model)")
    a1.semilogx(f, 20 * np.log10(np.abs(T)), "C2", lw=0.8, ls="--", label="T (model)")
    ph = np.degrees(np.unwrap(np.angle(L)))
    if m.get("crossover_hz"):   # the branch with the crossover's phase in (-360, 0]
        ph -= 360.0 * np.ceil(np.interp(m["crossover_hz"], f, ph) / 360.0)
    a2.semilogx(f, ph, "C0", lw=1.2, label="∠L (model)")
    if measured is not None:
        fm = measured.f_hz
        a1.semilogx(fm, 20 * np.log10(np.abs(measured.values)), "o", color="C0", ms=3, mfc="none",
                    label="L (measured, simulation)")
        a1.semilogx(fm, 20 * np.log10(np.abs(measured.S.values)), "s", color="C1", ms=3, mfc="none",
                    label="S (measured, simulation)")
        pm_ = np.degrees(np.angle(measured.values))
        model_ph = np.interp(fm, f, ph)
        pm_ = pm_ + 360.0 * np.round((model_ph - pm_) / 360.0)   # the model's branch of the phase
        a2.semilogx(fm, pm_, "o", color="C0", ms=3, mfc="none", label="∠L (measured)")
    a1.axhline(0, color="k", lw=0.6)
    a2.axhline(-180, color="k", lw=0.6)
    _margin_marks(a1, a2, m)
    lim = 20 * np.log10(np.abs(L))
    a1.set_ylim(max(-60.0, float(np.min(lim)) - 5), min(120.0, float(np.max(lim)) + 5))
    for fk, lab in marks:
        for a in (a1, a2):
            a.axvline(fk, color="0.6", lw=0.6, ls="-.")
        a1.annotate(lab, (fk, a1.get_ylim()[0]), xytext=(2, 4), textcoords="offset points", fontsize=6,
                    color="0.4", rotation=90)
    a1.set_ylabel("magnitude [dB]")
    a2.set_ylabel("phase of L [deg]")
    a2.set_xlabel("frequency [Hz]")
    stable = "stable" if m.get("closed_loop_stable") else "UNSTABLE"
    a1.set_title(f"{title} — closed loop {stable}; Nyquist {model.nyquist_hz:g} Hz", fontsize=10)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def nyquist_figure(model, m: dict, title: str = ""):
    """L(e^{jwTs}) from 0.1 Hz to Nyquist (and its mirror), the unit circle and the modulus margin circle."""
    f = frequencies(model, 0.1, 4000)
    L = model.response(model.L, f)
    fig, ax = plt.subplots(figsize=(5.6, 5.2))
    ax.plot(L.real, L.imag, "C0", lw=1.2, label="L, 0 → Nyquist")
    ax.plot(L.real, -L.imag, "C0", lw=0.6, ls="--", label="mirror")
    return _nyquist_frame(fig, ax, m, title)


def frf_bode_figure(loop, m: dict, title: str = ""):
    """A controller around a measured plant (:class:`linmotor.analysis.frf.FRFLoop`): |P| and its
    phase (measured lines, and the scenario's model plant), |L| and |S| at the lines with the
    model's L and S beside them; crossover, gain margin and the sensitivity peak marked."""
    f = loop.f_hz
    fine = np.logspace(np.log10(f[0]), np.log10(f[-1]), 800)
    model = loop.model
    Lm = model.response(model.L, fine)
    Sm = model.response(model.S, fine)
    Pm = model.response(model.plant, fine)
    Lf = loop.loop_gain(fine)
    fig, (a0, a1, a2) = plt.subplots(3, 1, figsize=(8, 8.4), sharex=True)
    a0.semilogx(fine, 20 * np.log10(np.abs(Pm)), "0.5", lw=1.0, ls="--", label="P (scenario's model)")
    a0.semilogx(f, 20 * np.log10(np.abs(loop.plant.values)), "o", color="C3", ms=3, mfc="none", label="P (measured)")
    a0.set_ylabel("|P| [dB, m per input unit]")
    a1.semilogx(fine, 20 * np.log10(np.abs(Lm)), "0.5", lw=1.0, ls="--", label="L (model plant)")
    a1.semilogx(fine, 20 * np.log10(np.abs(Sm)), "0.7", lw=1.0, ls=":", label="S (model plant)")
    a1.semilogx(fine, 20 * np.log10(np.abs(Lf)), "C0", lw=0.8)
    a1.semilogx(f, 20 * np.log10(np.abs(loop.L)), "o", color="C0", ms=3, mfc="none", label="L (measured plant)")
    a1.semilogx(f, 20 * np.log10(np.abs(loop.S)), "s", color="C1", ms=3, mfc="none", label="S (measured plant)")
    a1.axhline(0, color="k", lw=0.6)
    ph_m = np.degrees(np.unwrap(np.angle(Lm)))
    ph = np.degrees(np.unwrap(np.angle(Lf)))
    ph += 360.0 * np.round((ph_m[0] - ph[0]) / 360.0)
    ph_pts = np.degrees(np.angle(loop.L))
    ph_pts += 360.0 * np.round((np.interp(f, fine, ph) - ph_pts) / 360.0)
    if m.get("crossover_hz"):   # the branch with the crossover's phase in (-360, 0]
        shift = 360.0 * np.ceil(np.interp(m["crossover_hz"], fine, ph) / 360.0)
        ph, ph_pts, ph_m = ph - shift, ph_pts - shift, ph_m - shift
    a2.semilogx(fine, ph_m, "0.5", lw=1.0, ls="--", label="∠L (model plant)")
    a2.semilogx(fine, ph, "C0", lw=0.8)
    a2.semilogx(f, ph_pts, "o", color="C0", ms=3, mfc="none", label="∠L (measured plant)")
    a2.axhline(-180, color="k", lw=0.6)
    _margin_marks(a1, a2, m)
    a1.set_ylabel("magnitude [dB]")
    a2.set_ylabel("phase of L [deg]")
    a2.set_xlabel("frequency [Hz]")
    stable = {True: "stable", False: "UNSTABLE", None: "stability not decided"}[m.get("closed_loop_stable")]
    a0.set_title(f"{title} — {stable}; measured band {f[0]:g} .. {f[-1]:g} Hz", fontsize=10)
    for a in (a0, a1, a2):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def frf_nyquist_figure(loop, m: dict, title: str = ""):
    """L around the measured plant over its band (line: interpolated plant; points: the lines), the
    model plant's L, the unit circle and the modulus margin circle."""
    f = loop.f_hz
    fine = np.logspace(np.log10(f[0]), np.log10(f[-1]), 3000)
    L = loop.loop_gain(fine)
    Lm = loop.model.response(loop.model.L, fine)
    fig, ax = plt.subplots(figsize=(5.6, 5.2))
    ax.plot(Lm.real, Lm.imag, "0.5", lw=0.8, ls="--", label="L, model plant")
    ax.plot(L.real, L.imag, "C0", lw=1.2, label=f"L, measured plant ({f[0]:g} .. {f[-1]:g} Hz)")
    ax.plot(loop.L.real, loop.L.imag, "o", color="C0", ms=3, mfc="none")
    return _nyquist_frame(fig, ax, m, title)



def _margin_marks(a1, a2, m: dict) -> None:
    """The crossover and phase margin, the gain margin and the peak of |S| marked on a Bode pair of
    the loop gain (magnitude ``a1`` in dB, phase ``a2``), from the margins ``m``."""
    if m.get("crossover_hz"):
        fc = m["crossover_hz"]
        for a in (a1, a2):
            a.axvline(fc, color="C0", lw=0.6, ls=":")
        a2.annotate(f"PM {m['phase_margin_deg']:.1f}° at {fc:.1f} Hz", (fc, -180), xytext=(5, 12),
                    textcoords="offset points", fontsize=8, color="C0")
    if m.get("gain_margin_hz"):
        fg = m["gain_margin_hz"]
        a1.axvline(fg, color="C3", lw=0.6, ls=":")
        a1.annotate(f"GM {m['gain_margin_db']:.1f} dB at {fg:.0f} Hz", (fg, 0), xytext=(-150, 12),
                    textcoords="offset points", fontsize=8, color="C3")
    if m.get("sensitivity_peak_hz"):
        a1.plot([m["sensitivity_peak_hz"]], [m["sensitivity_peak_db"]], "v", color="C1", ms=6,
                label=f"max |S| {m['sensitivity_peak_db']:.2f} dB at {m['sensitivity_peak_hz']:.0f} Hz")


def _nyquist_frame(fig, ax, m: dict, title: str):
    """The unit circle, the modulus-margin circle about -1, the axes and the title of a Nyquist figure."""
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), "k", lw=0.5)
    mm = m.get("modulus_margin")
    if mm:
        ax.plot(-1 + mm * np.cos(t), mm * np.sin(t), "C1", lw=0.8, label=f"modulus margin {mm:.3f}")
    ax.plot([-1], [0], "r+", ms=10)
    ax.set_xlim(-3, 1.5)
    ax.set_ylim(-2.5, 2.5)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(f"{title}: Nyquist (near -1)", fontsize=10)
    fig.tight_layout()
    return fig
