"""Reproduction of the PADOB paper's simulations (Section IV, Figs 5-8) and the Q-filter study.

:func:`reproduce` runs the built-in scenarios ``padob-case1`` (Mn = 12, Bn = 72.68) and
``padob-case2`` (Mn = 10, Bn = 60) with PI-DOB, DOB, PADOB (robust, default) and PADOB-paper
and returns a :class:`~linmotor.report.base.PaperReport`: per-period maximum error tables,
tracking-error figures (like Figs 5 and 7), estimated vs actual detent and friction (like
Figs 6 and 8), and the Q-filter study the paper names as future work (:func:`q_study`).
Values the paper leaves open are listed in docs/assumptions.md (PADOB section).
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .. import scenarios  # noqa: E402
from ..control import registry  # noqa: E402
from ..control.dob import QFilter, sensitivity  # noqa: E402
from ..metrics import per_period_max  # noqa: E402
from ..plant import CoggingHarmonics, Friction  # noqa: E402
from ..report.base import Figure, PaperReport, Section, Table  # noqa: E402
from ..report.figures import error_panels, save  # noqa: E402
from ..report.records import record  # noqa: E402
from ..sim import SimulationDiverged, simulate  # noqa: E402
from .reuse import same_run  # noqa: E402

CASES = {1: "padob-case1", 2: "padob-case2"}
CONTROLLERS = ("PI-DOB", "DOB", "PADOB", "PADOB-paper")
PERIOD = 2.0


def _say(progress, msg):
    if progress is not None:
        progress(msg)


def per_period_table(results: dict) -> pd.DataFrame:
    """max |e| [um] in each complete period, one column per controller (index: period 1..n)."""
    cols = {}
    for name, r in results.items():
        cols[name] = per_period_max(r.t, r.e, r.period or PERIOD, r.duration)
    n = max(len(v) for v in cols.values())
    df = pd.DataFrame({k: pd.Series(np.array(v) * 1e6, index=range(1, len(v) + 1)) for k, v in cols.items()},
                      index=range(1, n + 1))
    df.index.name = "period"
    return df.round(3)


def actual_disturbance(sc, r, Mn: float, Bn: float) -> dict:
    """True a_M = a(x) + dM x'' and b_B = F_fric(x') + dB x' along a run (the paper's (11))."""
    plant = sc.stage.plant
    M = plant.motor.mass + plant.motor.payload
    B = plant.motor.viscous
    x, v = r.x, r.v
    acc = np.gradient(v, r.t)
    a = np.zeros_like(x)
    b = np.zeros_like(x)
    for f in plant.forces:
        if isinstance(f, CoggingHarmonics):
            a += f.force(x)
        elif isinstance(f, Friction):
            b += f.force(x, v)
    return {"a_M": a + (M - Mn) * acc, "b_B": b + (B - Bn) * v, "detent": a, "friction": b}


def _disturbance_figure(sc, r, Mn, Bn, title):
    act = actual_disturbance(sc, r, Mn, Bn)
    t0 = r.t[-1] - PERIOD + r.t[1]
    m = r.t >= t0 - 1e-12
    tt = r.t[m] - r.t[m][0]
    aM, bB = r.signals["a_M"][m], r.signals["b_B"][m]
    tot = aM + bB
    # even/odd parts of the learned total about P/2 (eqs (12)-(13) applied to the estimate)
    ev = 0.5 * (tot + np.roll(tot[::-1], 1))
    od = 0.5 * (tot - np.roll(tot[::-1], 1))
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ax[0].plot(tt, act["a_M"][m], "k", lw=1.2, zorder=5, label="actual a(x) + ΔM x''")
    ax[0].plot(tt, aM, lw=0.7, label="â_M (memory)")
    ax[0].plot(tt, ev, "--", lw=0.8, label="even part of â_M + b̂_B")
    ax[0].set_ylabel("detent [N]")
    ax[1].plot(tt, act["b_B"][m], "k", lw=1.2, zorder=5, label="actual b sgn(x') + ΔB x'")
    ax[1].plot(tt, bB, lw=0.7, label="b̂_B (memory)")
    ax[1].plot(tt, od, "--", lw=0.8, label="odd part of â_M + b̂_B")
    ax[1].set_ylabel("friction [N]")
    ax[2].plot(tt, act["a_M"][m] + act["b_B"][m], "k", lw=1.2, zorder=5, label="actual total")
    ax[2].plot(tt, tot, lw=0.7, label="â_M + b̂_B")
    ax[2].set_ylabel("total [N]")
    ax[2].set_xlabel(f"t - {t0:.1f} s (last period)")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7, loc="upper right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _per_period_figure(tables: dict, title: str):
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for case, df in tables.items():
        for name, ls in zip(df.columns, ("-", ":", "-", "--")):
            ax.semilogy(df.index, df[name], ls, marker="o", ms=3, label=f"Case {case}: {name}")
    ax.set_xlabel(f"period number k (each P_t = {PERIOD:g} s long)")
    ax.set_ylabel("max |e| in the period [µm]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def _nominal(case: int) -> tuple[float, float]:
    sc = scenarios.load(CASES[case])
    c = sc.controller("PADOB")
    return c.Mn, c.Bn


def q_study(out_dir, duration: float = 20.0, bandwidths=(10, 20, 35, 50, 75, 100, 150, 200), progress=None,
            known: dict | None = None):
    """Tracking error of DOB and PADOB against the Q bandwidth, and the DOB loop's S and T.

    Returns ``(table, figures)``: a DataFrame (rows: bandwidth [Hz]; columns: last-period max
    |e| [um] of DOB and PADOB in both cases) and a list of :class:`Figure`. ``known``: runs made
    already, ``(case, controller name) -> (controller, duration, result)`` (the scenarios' own
    entries): a bandwidth whose controller is one of them takes its result instead of running it again.
    """
    rows = []
    for bw in bandwidths:
        row = {"q_bandwidth_Hz": bw}
        for case, name in CASES.items():
            sc = scenarios.load(name)
            Mn, Bn = _nominal(case)
            for ctrl in ("DOB", "PADOB"):
                c = registry.make(ctrl, Mn=Mn, Bn=Bn, q_bandwidth=float(bw), name=ctrl)
                r = same_run(known or {}, (case, ctrl), c, duration)
                try:
                    if r is None:
                        _say(progress, f"Q study: {name} {ctrl} Q = {bw} Hz")
                        r = simulate(sc.stage, c, sc.reference, duration, sc.options)
                    pm = per_period_max(r.t, r.e, PERIOD, r.duration)
                    val = pm[-1] * 1e6 if pm else math.nan
                except SimulationDiverged:
                    val = math.nan
                row[f"Case {case} {ctrl} [um]"] = val
        rows.append(row)
    table = pd.DataFrame(rows).set_index("q_bandwidth_Hz").round(3)

    figs = []
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for col, ls in zip(table.columns, ("-o", "-s", "--o", "--s")):
        ax.loglog(table.index, table[col], ls, ms=4, label=col)
    ax.set_xlabel("Q bandwidth [Hz]")
    ax.set_ylabel("max |e| in the last period [µm]")
    ax.set_title(f"Q-filter study: tracking error after {duration:g} s (binomial Q, order 3)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    figs.append(Figure("Q-filter study: last-period max error of DOB and PADOB against the Q bandwidth",
                       save(fig, out_dir, "padob_q_study_error")))

    sc = scenarios.load(CASES[1])
    M = sc.stage.plant.motor.total_mass
    B = sc.stage.plant.motor.viscous
    w = 2 * np.pi * np.logspace(-1, 3.3, 600)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for case in CASES:
        Mn, Bn = _nominal(case)
        for bw, ls in ((20, ":"), (100, "-"), (200, "--")):
            Sm, Tm = sensitivity(Mn, Bn, M, B, QFilter("binomial", 3, bw), w)
            ax[case - 1].semilogx(w / (2 * np.pi), 20 * np.log10(Sm), "C0" + ls, lw=1, label=f"S, Q = {bw} Hz")
            ax[case - 1].semilogx(w / (2 * np.pi), 20 * np.log10(Tm), "C3" + ls, lw=1, label=f"T, Q = {bw} Hz")
        ax[case - 1].set_title(f"Case {case}: Mn = {Mn:g}, Bn = {Bn:g} (M = {M:g}, B = {B:g})", fontsize=9)
        ax[case - 1].set_xlabel("frequency [Hz]")
        ax[case - 1].grid(True, which="both", alpha=0.3)
        ax[case - 1].set_ylim(-80, 10)
    ax[0].set_ylabel("magnitude [dB]")
    ax[1].legend(fontsize=7)
    fig.suptitle("DOB loop: sensitivity S (disturbance -> equivalent disturbance) and T = 1 - S", fontsize=10)
    fig.tight_layout()
    figs.append(Figure("DOB loop sensitivity S and complementary sensitivity T for both nominal models",
                       save(fig, out_dir, "padob_q_study_sensitivity")))
    return table, figs


def reproduce(out_dir, duration=None, progress=None) -> PaperReport:
    """Run both PADOB cases with all four controllers; tables, figures, records and the Q study.

    ``duration`` [s] overrides the scenarios' 20 s (10 periods) for quick runs.
    """
    report = PaperReport(paper="padob", title="Periodic adaptive disturbance observer (Cho, Kim, Park, Choi)")
    tables = {}
    final = {}
    known = {}  # (case, controller) -> (controller, duration, result): the Q study reuses its own cases
    for case, name in CASES.items():
        sc = scenarios.load(name)
        dur = duration or sc.duration
        period = sc.reference.period
        if dur < period:  # the per-period table needs one complete period
            raise ValueError(f"duration = {dur!r} is invalid for {name}: accepted is at least one task "
                             f"period ({period:g} s)")
        Mn, Bn = _nominal(case)
        results = {}
        for ctrl in CONTROLLERS:
            _say(progress, f"{name}: {ctrl} ({dur:g} s)")
            r = sc.run(ctrl, dur)
            results[ctrl] = r
            known[(case, ctrl)] = (sc.controller(ctrl), dur, r)
            report.records.append(record(r, sc.name))
        df = per_period_table(results)
        tables[case] = df
        final[case] = df.iloc[-1]
        figs = [
            Figure(f"Case {case}: tracking error of PI-DOB and PADOB (like Fig. {5 if case == 1 else 7})",
                   save(error_panels([results["PI-DOB"], results["PADOB"]],
                                     f"Case {case}: Mn = {Mn:g}, Bn = {Bn:g}"), out_dir, f"padob_case{case}_error")),
            Figure(f"Case {case}: DOB and PADOB-paper",
                   save(error_panels([results["DOB"], results["PADOB-paper"]],
                                     f"Case {case}: Mn = {Mn:g}, Bn = {Bn:g}"), out_dir, f"padob_case{case}_error_more")),
            Figure(f"Case {case}: estimated vs actual detent and friction, last period (like Fig. {6 if case == 1 else 8})",
                   save(_disturbance_figure(sc, results["PADOB"], Mn, Bn,
                                            f"Case {case}: PADOB estimates vs actual (last period)"),
                        out_dir, f"padob_case{case}_disturbance")),
        ]
        last = df.iloc[-1]
        motor = sc.stage.plant.motor
        pitch = next(f.pitch for f in sc.stage.plant.forces if isinstance(f, CoggingHarmonics))
        text = (f"Plant M = {motor.total_mass:g} kg, B = {motor.viscous:g} N/(m/s); nominal Mn = {Mn:g}, "
                f"Bn = {Bn:g}. Ts = {sc.options.Ts * 1e3:g} ms, {sc.stage.encoder.resolution * 1e6:g} µm "
                f"encoder, detent pitch {pitch:g} m, binomial Q of order 3 at 100 Hz, K0 = 2400, lambda = 60, "
                f"K1 = K2 = 1200 (docs/assumptions.md (PADOB section)). Last period: PI-DOB {last['PI-DOB']:.2f} µm, "
                f"PADOB {last['PADOB']:.2f} µm (ratio {last['PI-DOB'] / last['PADOB']:.1f}), PADOB-paper "
                f"{last['PADOB-paper']:.2f} µm. The split of the learned total into â_M and b̂_B is not unique "
                "after learning (both laws add a multiple of the same S); the even/odd parts of the total "
                "are the identifiable detent and friction estimates.")
        report.sections.append(Section(title=f"Case {case}: Mn = {Mn:g}, Bn = {Bn:g}", text=text,
                                       tables=[Table(f"Case {case}: max |e| [µm] in each period", df)],
                                       figures=figs))
    fig = _per_period_figure(tables, "Per-period maximum error")
    summary = Section(
        title="Per-period maximum error, both cases",
        text=(f"Case 2 / Case 1 PADOB last-period error: {final[2]['PADOB'] / final[1]['PADOB']:.2f}."),
        figures=[Figure("Per-period maximum error of all controllers, both cases",
                        save(fig, out_dir, "padob_per_period"))])
    report.sections.append(summary)
    qt, qfigs = q_study(out_dir, duration=min(duration or 20.0, 20.0), progress=progress, known=known)
    report.sections.append(Section(
        title="Q-filter study (the paper's future work)",
        text=("Last-period max error of DOB and PADOB against the bandwidth of a binomial Q of order 3; "
              "DOB loop S and T for both nominal models. NaN: the run diverged."),
        tables=[Table("Q-filter study: last-period max |e| [µm]", qt)], figures=qfigs))
    from .loop_analysis import padob_section

    report.sections.append(padob_section(out_dir, CASES, qt, progress))
    return report
