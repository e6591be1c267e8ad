"""Reproduction of the DCARC paper's Section V (Cases 1, 2 and 3) in simulation.

``reproduce(out_dir)`` loads the built-in ``dcarc-*`` scenarios, runs every controller,
writes the figures (error panels like Figs 3, 4, 6-13 and parameter-estimate plots) into
``out_dir`` and returns a :class:`linmotor.report.base.PaperReport` with tables of our
numbers beside the paper's Tables I and II, a velocity-timing study and one metrics record
per run. It never changes a scenario except for ``duration`` (shorter quick runs).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .. import scenarios
from ..control import registry
from ..metrics import e_max, l2
from ..report.base import Figure, PaperReport, Section, Table
from ..report.figures import error_panels, plt, save
from ..report.records import record
from ..sim.result import pretty_unit
from ..sim import simulate
from .dcarc_truth import true_theta
from .reuse import same_run

#: Tables I and II of the paper (experiments): controller -> (e_M, L2[e]) in um
PAPER_TABLES = {
    "set1": {"PID": (14.753, 5.5050), "DCARC1": (7.5479, 2.1967), "DCARC2": (14.920, 5.4707)},
    "set2": {"PID": (19.285, 7.7753), "DCARC1": (6.4224, 2.0617), "DCARC2": (14.111, 5.5676)},
}
CASE1_PERIOD = 2 * math.pi / 5.0


def last_period_l2_um(res, period: float = CASE1_PERIOD) -> float:
    """L2[e] over the last full period of a run [um]."""
    m = res.t >= res.t[-1] - period + 1e-12
    return l2(res.e[m]) * 1e6


def _say(progress, msg):
    if progress is not None:
        progress(msg)


def _run(sc, name, duration, progress):
    _say(progress, f"{sc.name}: {name}")
    return sc.run(name, duration=duration)


def _theta_figure(results: list, truth: dict, title: str):
    """Parameter estimates over time: one panel per group, true values dotted.

    Scalar panels: one colour per controller. The cogging panel: one colour per weight, one line
    style per controller. Legends sit to the right of the panels, never over the curves.
    """
    groups = [("mass M", ["M"]), ("viscous B", ["B"]), ("Coulomb A_f", ["Af"]), ("disturbance d_n", ["dn"]),
              ("cogging A_r", [k for k in truth if k.startswith("Ar")])]
    units = results[0].info.signal_units or {} if results else {}
    fig, axes = plt.subplots(len(groups), 1, figsize=(9.5, 1.8 * len(groups) + 0.6), sharex=True)
    styles = ["-", (0, (4, 1.5)), ":", "-."]
    for ax, (label, keys) in zip(axes, groups):
        many = len(keys) > 1
        for j, r in enumerate(results):
            for ci, k in enumerate(keys):
                if k in r.signals:
                    ax.plot(r.t, r.signals[k], lw=0.9, ls=styles[j % 4] if many else "-",
                            color=f"C{ci}" if many else f"C{j}",
                            label=f"{r.controller} {k}" if many or len(results) > 1 else k)
        for ci, k in enumerate(keys):
            ax.axhline(truth[k], color=f"C{ci}" if many else "k", lw=0.7, ls=(0, (1, 3)), alpha=0.9)
        unit = units.get(keys[0]) if keys else None
        ax.set_ylabel(f"{label}\n[{pretty_unit(unit)}]" if unit else label, fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, ncol=2 if many else 1, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  borderaxespad=0.0)
    axes[-1].set_xlabel("time t [s]")
    fig.suptitle(title + f" (dotted: true values; d_n's true value is the bias d = {truth['dn']:g} V only)", fontsize=9)
    fig.tight_layout()
    return fig


def _case1(out_dir, duration, progress, report, known: dict):
    sec_results = {}
    for setn, fig_no in (("set1", 3), ("set2", 4)):
        sc = scenarios.load(f"dcarc-case1-{setn}")
        payload = sc.stage.plant.motor.payload
        res = {c.name: _run(sc, c.name, duration, progress) for c in sc.controllers}
        sec_results[setn] = res
        for c in sc.controllers:
            known[(setn, c.name)] = (c, duration or sc.duration, res[c.name])
        for r in res.values():
            report.records.append(record(r, sc.name))
        rows = []
        for name, r in res.items():
            pe, pl = PAPER_TABLES[setn].get(name, (np.nan, np.nan))
            rows.append({"controller": name, "e_M ours [um]": e_max(r.e) * 1e6, "e_M paper [um]": pe,
                         "L2[e] ours [um]": l2(r.e) * 1e6, "L2[e] paper [um]": pl,
                         "L2[e] last period ours [um]": last_period_l2_um(r)})
        table = pd.DataFrame(rows).set_index("controller")
        paper_ctrls = [res[n] for n in ("PID", "DCARC1", "DCARC2") if n in res]
        figs = [Figure(f"Tracking errors, Case 1 {setn} (PID, DCARC1, DCARC2; like Fig. {fig_no})",
                       save(error_panels(paper_ctrls, f"Case 1 {setn}: tracking error (like Fig. {fig_no})"),
                            out_dir, f"dcarc_case1_{setn}_error"))]
        if "DCARC1-fast" in res:
            figs.append(Figure(f"Tracking errors, Case 1 {setn}, with the DCARC1-fast variant",
                               save(error_panels([res["DCARC1"], res["DCARC1-fast"]],
                                                 f"Case 1 {setn}: DCARC1 (paper) vs DCARC1-fast"),
                                    out_dir, f"dcarc_case1_{setn}_fast")))
        truth = true_theta(sc)
        est = [res[n] for n in ("DCARC1", "DCARC1-fast") if n in res]
        figs.append(Figure(f"Parameter estimates, Case 1 {setn}",
                           save(_theta_figure(est, truth, f"Case 1 {setn}: parameter estimates"),
                                out_dir, f"dcarc_case1_{setn}_theta")))
        fin = pd.DataFrame({"true": pd.Series(truth)})
        for r in est:
            fin[f"{r.controller} final"] = pd.Series({k: float(r.signals[k][-1]) for k in truth})
        text = ("Sinusoid 0.15 sin(5t - pi/2) + 0.15 m through the initialization filter (23), "
                f"{'no payload' if payload == 0 else f'{payload:g} kg payload'}; {sc.duration if duration is None else duration:g} s. "
                "The paper's numbers are experiments on the real gantry; ours are simulations of the plant "
                "of docs/assumptions.md (DCARC section), so only the ordering and ratios are comparable."
                + ("" if payload == 0 else
                   " Where this reproduction differs: the paper's DCARC1 errors with the payload are as small "
                   "as without it, ours are not. Our DCARC1 e_M is the start-up transient of the mass error: "
                   "with the paper's adaptation rate gamma_M = 1 the mass estimate climbs only slowly from "
                   f"theta_1(0) = 0.1 towards the true {truth['M']:.4f} (see the estimates figure), and B and A_f "
                   "drift meanwhile to absorb the missing inertia; the paper's mass estimate must have "
                   "adapted faster, or started from an updated theta. DCARC1-fast (gamma_M = 100) shows "
                   "what faster mass adaptation gives (docs/dcarc.md)."))
        report.sections.append(Section(
            title=f"Case 1, {setn} ({'Table I' if setn == 'set1' else 'Table II'})", text=text,
            tables=[Table(f"Case 1 {setn}: ours vs the paper's {'Table I' if setn == 'set1' else 'Table II'}", table),
                    Table(f"Case 1 {setn}: final parameter estimates vs the true plant", fin)],
            figures=figs))
    return sec_results


def velocity_timing_study(duration=None, progress=None, known: dict | None = None) -> pd.DataFrame:
    """DCARC1 in Case 1 with each velocity option and adaptation form (and gamma_M = 1 or 100).

    Rows: (set, gamma_M, velocity, adaptation); columns L2[e] and last-period L2[e] [um]. ``known``:
    runs made already, ``(set, controller name) -> (controller, duration, result)``: a variant that is one
    of them (the paper's DCARC1) takes its result instead of running it again.
    """
    rows = []
    for setn in ("set1", "set2"):
        sc = scenarios.load(f"dcarc-case1-{setn}")
        dur = duration or sc.duration
        for gm in (1.0, 100.0):
            for vel in ("raw", "error_difference"):
                for ad in ("p", "integration_by_parts"):
                    g = list(registry.make("DCARC1").gamma)
                    g[0] = gm
                    c = registry.make("DCARC1", velocity=vel, adaptation=ad, gamma=g,
                                      name=f"DCARC1[{vel},{ad},gM={gm:g}]")
                    r = same_run(known or {}, (setn, "DCARC1"), c, dur)
                    if r is None:
                        _say(progress, f"velocity study {setn}: {c.name}")
                        r = simulate(sc.stage, c, sc.reference, dur, sc.options)
                    rows.append({"set": setn, "gamma_M": gm, "velocity": vel, "adaptation": ad,
                                 "L2[e] [um]": l2(r.e) * 1e6, "L2[e] last period [um]": last_period_l2_um(r),
                                 "M final": float(r.signals["M"][-1])})
    return pd.DataFrame(rows).set_index(["set", "gamma_M", "velocity", "adaptation"])


def _case2(out_dir, duration, progress, report):
    for nm, figs_no in (("dcarc-case2", (6, 7)), ("dcarc-case2-payload", (8, 9))):
        sc = scenarios.load(nm)
        res = {c.name: _run(sc, c.name, duration, progress) for c in sc.controllers}
        rows = []
        for name, r in res.items():
            rec = record(r, sc.name)
            report.records.append(rec)
            rows.append({"controller": name, "e_M [um]": rec["e_max_um"], "L2[e] [um]": rec["e_rms_um"],
                         "e_M const. speed [um]": rec.get("constant_speed_e_max_um", np.nan),
                         "L2[e] const. speed [um]": rec.get("constant_speed_e_rms_um", np.nan),
                         "max |u| [V]": rec["u_peak"], "saturated fraction": rec["saturated_fraction"]})
        table = pd.DataFrame(rows).set_index("controller")
        paper = [res[n] for n in ("PID", "DCARC1", "DCARC2") if n in res]
        figs = [Figure(f"{nm}: tracking errors (like Fig. {figs_no[0]})",
                       save(error_panels(paper, f"{nm}: tracking error (like Fig. {figs_no[0]})"), out_dir, f"{nm}_error"))]
        wins = paper[0].windows.get("constant_speed", [])
        if wins:
            w = wins[0]
            figs.append(Figure(f"{nm}: constant-speed portion of the first move (like Fig. {figs_no[1]})",
                               save(error_panels(paper, f"{nm}: constant-speed portion (like Fig. {figs_no[1]})", window=w),
                                    out_dir, f"{nm}_constant_speed")))
        if "DCARC1-fast" in res:
            figs.append(Figure(f"{nm}: DCARC1 vs DCARC1-fast",
                               save(error_panels([res["DCARC1"], res["DCARC1-fast"]], f"{nm}: DCARC1 vs DCARC1-fast"),
                                    out_dir, f"{nm}_fast")))
        ref = sc.reference
        base = getattr(ref, "inner", ref)
        report.sections.append(Section(
            title=f"Case 2: {nm}",
            text=(f"Back-and-forth point-to-point, {base.distance:g} m, v_max = {base.v_max:g} m/s, a_max = {base.a_max:g} m/s^2, "
                  f"dwell {base.dwell:g} s, {base.repeats} cycles (travel, dwell, cycles assumed). The paper gives "
                  "no numbers for Case 2, only Figs 6-9. Where this reproduction differs: without the payload "
                  "our DCARC1's whole-run L2[e] is not better than PID's (it is at constant speed, as in the "
                  "paper): the raw backward-difference velocity lags y_d' by Ts/2 y_d'' (about 4 mm/s at "
                  "40 m/s^2) and the robust term's gain grows with ||phi_d|| while accelerating; "
                  "DCARC1-fast, with the velocity from the error difference, removes both (docs/dcarc.md)."),
            tables=[Table(f"{nm}: whole run and constant-speed portions", table)], figures=figs))


def _case3(out_dir, duration, progress, report):
    for payload, figs_no in (("", (10, 11)), ("-payload", (12, 13))):
        results, rows = [], []
        for tag in ("v0.02", "v0.002", "v0.0002"):
            sc = scenarios.load(f"dcarc-case3-{tag}{payload}")
            for c in sc.controllers:
                r = _run(sc, c.name, duration, progress)
                rec = record(r, sc.name)
                report.records.append(rec)
                rows.append({"scenario": sc.name, "controller": c.name, "e_M [um]": rec["e_max_um"],
                             "L2[e] [um]": rec["e_rms_um"],
                             "e_M const. speed [um]": rec.get("constant_speed_e_max_um", np.nan),
                             "L2[e] const. speed [um]": rec.get("constant_speed_e_rms_um", np.nan)})
                if c.name == "DCARC1":
                    results.append(r)  # titled "<scenario>: DCARC1" by Scenario.run
        table = pd.DataFrame(rows).set_index(["scenario", "controller"])
        figs = [Figure(f"Case 3{payload}: DCARC1 tracking errors (like Fig. {figs_no[0]})",
                       save(error_panels(results, f"Case 3{payload}: DCARC1 (like Fig. {figs_no[0]})", sharex=False), out_dir,
                            f"dcarc_case3{payload}_error"))]
        figs.append(Figure(f"Case 3{payload}: constant-speed portions (like Fig. {figs_no[1]})",
                           save(error_panels(results, f"Case 3{payload}: constant-speed portions (like Fig. {figs_no[1]})",
                                            window="constant_speed", sharex=False), out_dir, f"dcarc_case3{payload}_constant_speed")))
        report.sections.append(Section(
            title=f"Case 3{payload or ' (no payload)'}",
            text=("Low-speed point-to-point out and back at 0.02, 0.002, 0.0002 m/s (a_max 0.5, 0.05, 0.005 m/s^2, "
                  "travel 0.1, 0.01, 0.001 m) with a 20 nm measurement. The paper reports errors within 10 um "
                  "during acceleration and within 3 um at constant speed. Where this reproduction differs: "
                  "at 0.002 and 0.0002 m/s our constant-speed e_M (up to about 8 um) is the break-away "
                  "transient of the first ~0.2 s of the cruise, after which the error settles to tens of nm "
                  "as in the paper; it comes from the controller's friction shape (2/pi) arctan(1000 v), only "
                  "0.13 of full Coulomb at 0.2 mm/s, so d_n must learn the rest (docs/dcarc.md)."),
            tables=[Table(f"Case 3{payload}: metrics", table)], figures=figs))


def reproduce(out_dir, duration=None, progress=None) -> PaperReport:
    """Run the paper's Section V in simulation; figures go to ``out_dir``.

    ``duration`` [s] overrides every scenario's duration (quick runs); ``progress`` is an
    optional ``callable(str)`` called before each run.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = PaperReport(paper="dcarc", title="Yao, Hu, Lu, Wang (IEEE TCST 2011): DCARC with cogging compensation")
    known = {}  # (set, controller) -> (controller, duration, result) of Case 1, for the velocity study
    _case1(out_dir, duration, progress, report, known)
    from . import dcarc_studies  # payload x friction Monte Carlo, tuned PID (linmotor.sweeps)

    report.sections += dcarc_studies.sections(out_dir, duration, progress)
    study = velocity_timing_study(duration, progress, known)
    report.sections.append(Section(
        title="Velocity timing (Case 1, DCARC1)",
        text=("The engine's velocity is the backward difference (y_k - y_{k-1})/Ts: the velocity at t_k - Ts/2. "
              "'raw' uses e' = v - y_d'(t_k) (a bias of about y_d'' Ts/2); 'error_difference' differences the "
              "tracking error itself; 'integration_by_parts' is the eq (37) update, free of the velocity. "
              "gamma_M = 1 is the paper's rate, 100 the DCARC1-fast variant's."),
        tables=[Table("Velocity option and adaptation form vs L2[e] (Case 1)", study.reset_index())]))
    _case2(out_dir, duration, progress, report)
    _case3(out_dir, duration, progress, report)
    from .loop_analysis import dcarc_section

    report.sections.append(dcarc_section(out_dir, progress))
    from .dcarc_identify import identification_section

    identification_section(out_dir, duration, progress, report)
    return report
