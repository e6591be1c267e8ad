"""Report sections of the loop analysis for the papers' reproduction (docs/analysis.md).

:func:`dcarc_section`: Bode of L and S with margins for the Case 1 PID and DCARC1 (adaptation
frozen, eqs (40)-(41)), both load sets. :func:`padob_section`: the same for PI-DOB and DOB of
both PADOB cases, and for the Q-filter study the DOB loop's sensitivity |S| against the Q
bandwidth with its margins beside the study's time-domain errors.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .. import scenarios
from ..analysis import loop_model, margins
from ..analysis.figures import frequencies
from ..control import registry
from ..report.base import Figure, Section, Table
from ..report.figures import plt, save

_KEYS = {"closed_loop_stable": "stable", "crossover_hz": "crossover [Hz]", "phase_margin_deg": "PM [deg]",
         "gain_margin_db": "GM [dB]", "gain_margin_hz": "GM at [Hz]", "sensitivity_peak_db": "max |S| [dB]",
         "sensitivity_peak_hz": "max |S| at [Hz]", "modulus_margin": "modulus margin"}


def _row(label: str, ctrl: str, m: dict) -> dict:
    row = {"case": label, "controller": ctrl}
    for k, name in _KEYS.items():
        v = m.get(k)
        row[name] = v if not isinstance(v, float) else round(v, 3)
    return row


def _bode(entries, title: str):
    """|L| and |S| (top), phase of L (bottom) for (label, model, margins) entries."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, (label, model, m) in enumerate(entries):
        f = frequencies(model)
        L = model.response(model.L, f)
        S = model.response(model.S, f)
        col = f"C{i}"
        lw, al = (2.6, 0.5) if i == 0 else (1.1, 1.0)   # nearly equal loops stay both visible
        a1.semilogx(f, 20 * np.log10(np.abs(L)), col, lw=lw, alpha=al, label=f"L {label}")
        a1.semilogx(f, 20 * np.log10(np.abs(S)), col, lw=lw, alpha=al, ls="--",
                    label=f"S {label} (max {m['sensitivity_peak_db']:.2f} dB)")
        ph = np.degrees(np.unwrap(np.angle(L)))
        if m.get("crossover_hz"):                     # the branch with the crossover in (-360, 0]
            ph -= 360.0 * np.ceil(np.interp(m["crossover_hz"], f, ph) / 360.0)
        a2.semilogx(f, ph, col, lw=lw, alpha=al,
                    label=f"{label}: PM {m['phase_margin_deg']:.1f}° at {m['crossover_hz']:.1f} Hz, "
                          f"GM {m['gain_margin_db']:.1f} dB")
        a2.plot([m["crossover_hz"]], [np.interp(m["crossover_hz"], f, ph)], "o", color=col, ms=4)
    a1.axhline(0, color="k", lw=0.6)
    a2.axhline(-180, color="k", lw=0.6)
    a1.set_ylim(-40, 80)
    a1.set_ylabel("magnitude [dB]")
    a2.set_ylabel("phase of L [deg]")
    a2.set_xlabel("frequency [Hz]")
    a1.set_title(title, fontsize=10)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _loops(name: str, controllers: tuple, label: str, rows: list) -> list:
    """(controller, model, margins) of each named controller of scenario ``name``; a margins row
    per controller appended to ``rows``."""
    sc = scenarios.load(name)
    entries = []
    for ctrl in controllers:
        model = loop_model(sc.stage, sc.controller(ctrl), sc.options)
        m = margins(model)
        rows.append(_row(label, ctrl, m))
        entries.append((ctrl, model, m))
    return entries


def dcarc_section(out_dir, progress=None) -> Section:
    """Loop analysis of the Case 1 PID and DCARC1 (both load sets)."""
    rows, figs = [], []
    payloads = {name: scenarios.load_config(name)[0].plant.motor.payload
                for name in ("dcarc-case1-set1", "dcarc-case1-set2")}
    for name, payload in payloads.items():
        label = f"set {name[-1]}, " + ("no load" if payload == 0 else f"{payload:g} kg")
        if progress:
            progress(f"loop analysis: {name}")
        entries = _loops(name, ("PID", "DCARC1"), label, rows)
        stem = f"dcarc_loop_{name.rsplit('-', 1)[-1]}"
        figs.append(Figure(f"Case 1 {label}: loop gain L, sensitivity S and margins of PID and DCARC1 "
                           "(adaptation frozen)", save(_bode(entries, f"Case 1, {label}: PID and DCARC1 loops"),
                                                       out_dir, stem)))
    text = ("The discrete-time model of the loop as simulated (ZOH plant, Ts = 0.2 ms, no delay, backward-difference "
            "velocity), linearized at 0.05 m/s. DCARC1 enters with its physical-parameter estimates frozen at "
            "theta(0) and its disturbance estimate as the integral of p, i.e. the PID of eqs (40)-(41) with "
            "k_s = k_s1 + the robust gain at the operating point; its loop nearly coincides with the PID's, as "
            f"eqs (40)-(41) intend. The {payloads['dcarc-case1-set2']:g} kg payload lowers the crossover and the "
            "phase margin of both. See docs/analysis.md.")
    return Section(title="Loop analysis: Case 1 PID and DCARC1", text=text,
                   tables=[Table("Case 1 margins (model of the loop as simulated)", pd.DataFrame(rows))],
                   figures=figs)


def padob_section(out_dir, cases: dict, q_table=None, progress=None) -> Section:
    """Loop analysis of PI-DOB and DOB (``cases``: {case number: scenario name}), and of the
    DOB against the Q bandwidth beside the Q-filter study's errors ``q_table``."""
    rows, figs = [], []
    for case, name in cases.items():
        if progress:
            progress(f"loop analysis: {name}")
        entries = _loops(name, ("PI-DOB", "DOB"), f"Case {case}", rows)
        figs.append(Figure(f"Case {case}: loop gain L, sensitivity S and margins of PI-DOB and DOB",
                           save(_bode(entries, f"PADOB Case {case}: PI-DOB and DOB loops"), out_dir,
                                f"padob_loop_case{case}")))
    tables = [Table("PI-DOB and DOB margins (model of the loop as simulated)", pd.DataFrame(rows))]
    if q_table is not None:
        qrows = []
        fig, axes = plt.subplots(1, len(cases), figsize=(10, 3.8), sharey=True, squeeze=False)
        for j, (case, name) in enumerate(cases.items()):
            sc = scenarios.load(name)
            base = sc.controller("DOB")
            ax = axes[0, j]
            for i, bw in enumerate(q_table.index):
                c = registry.make("DOB", Mn=base.Mn, Bn=base.Bn, q_bandwidth=float(bw), name="DOB")
                try:
                    model = loop_model(sc.stage, c, sc.options)
                except ValueError:
                    continue
                m = margins(model)
                f = frequencies(model)
                ax.semilogx(f, 20 * np.log10(np.abs(model.response(model.S, f))), color=plt.cm.viridis(i / len(q_table)),
                            lw=1, label=f"Q {bw:g} Hz")
                qrows.append({"q_bandwidth_Hz": bw, "case": case, "stable": m["closed_loop_stable"],
                              "PM [deg]": round(m["phase_margin_deg"], 2) if m["phase_margin_deg"] is not None else math.nan,
                              "max |S| [dB]": round(m["sensitivity_peak_db"], 2) if m["sensitivity_peak_db"] is not None else math.nan})
            ax.set_title(f"Case {case}: DOB loop S = 1/(1+L) vs Q bandwidth", fontsize=9)
            ax.set_xlabel("frequency [Hz]")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_ylim(-80, 10)
        axes[0, 0].set_ylabel("|S| [dB]")
        axes[0, -1].legend(fontsize=6)
        fig.tight_layout()
        figs.append(Figure("Q-filter study: sensitivity of the whole DOB loop (model as simulated) for each Q bandwidth",
                           save(fig, out_dir, "padob_loop_q_study")))
        q = pd.DataFrame(qrows).pivot(index="q_bandwidth_Hz", columns="case")
        q.columns = [f"Case {c} {k}" for k, c in q.columns]
        err = q_table[[c for c in q_table.columns if "DOB" in c and "PADOB" not in c]]
        tables.append(Table("Q-filter study: DOB loop margins beside its last-period max |e| [µm]",
                            err.join(q).reset_index()))
    text = ("PI-DOB and DOB (eq (14) with the Q-filter of Fig. 2, the ZOH u path and the Tustin x path exactly as "
            "the step computes them) on the true plant, linearized at 0.05 m/s (the Stribeck slope of the "
            "friction included). PADOB itself has no linear part (its periodic memory (17)-(18)); its first phase "
            "is the DOB. The Q-filter study's sensitivity is that of the whole loop, not only the DOB inner loop.")
    return Section(title="Loop analysis: PI-DOB and DOB", text=text, tables=tables, figures=figs)
