"""The DCARC paper's identification step (Section V.A, Fig. 2, eq (38)) in the reproduction.

On the simulated plant of the built-in ``dcarc-case1-set1`` scenario: the blocked-force map
(1 mm steps over 0.05-0.38 m, a force sensor with 0.05 N noise) and its spectrum, which give
the pitch and the dominant harmonics; a closed-loop excitation run identified by least
squares for theta_hat(0) = (M, B, A_f) beside the paper's 0.1, 0.2, 0.1; and DCARC1 of
Case 1 set 1 started from the identified theta_hat(0) beside the paper's theta_hat(0).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import scenarios
from ..control import registry
from ..identify import dcarc_params, identify_cogging, identify_motion
from ..identify.experiments import blocked_force_map, excitation_run, map_positions
from ..metrics import e_max, l2
from ..report.base import Figure, Section, Table
from ..report.figures import error_panels, plt, save
from ..report.records import record
from ..sim import simulate
from .dcarc_truth import true_plant

MAP_NOISE_N = 0.05
PAPER_THETA0 = {"M": 0.1, "B": 0.2, "Af": 0.1}


def _map_figure(x, f, est, kf):
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.6))
    xs = np.linspace(x[0], x[-1], 2000)
    a1.plot(x, f, ".", ms=3, label="blocked-force map (simulated sensor)")
    a1.plot(xs, est.force(xs) + est.offset, lw=1.0, label=f"identified, {len(est.harmonics)} harmonics")
    a1.set_xlabel("x [m]")
    a1.set_ylabel("cogging force [N]")
    a1.set_title(f"Blocked-force map (like Fig. 2); identified pitch {est.pitch * 1e3:.3f} mm", fontsize=9)
    a1.grid(True, alpha=0.3)
    lo, hi = a1.get_ylim()
    a1.set_ylim(lo, hi + 0.3 * (hi - lo))  # headroom: the legend sits above the map, not on it
    a1.legend(fontsize=7, ncol=2, loc="upper center")
    fr, amp = est.spectrum
    a2.plot(fr * est.pitch, amp, lw=0.8, label="Lomb-Scargle amplitude")
    a2.stem(est.harmonics, est.amplitudes, linefmt="C1-", markerfmt="C1o", basefmt=" ",
            label="least-squares amplitudes A_h")
    for h, a in zip(est.harmonics, est.amplitudes):
        a2.annotate(f"{a:.2f} N\n({a / kf:.4f} V)", (h, a), textcoords="offset points", xytext=(4, 4), fontsize=6)
    a2.set_xlim(0, max(est.harmonics) + 3)
    a2.set_xlabel("spatial frequency x pitch (harmonic number)")
    a2.set_ylabel("amplitude [N]")
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=7)
    fig.tight_layout()
    return fig


def identification_section(out_dir, duration, progress, report) -> None:
    """Append the identification section (figures into ``out_dir``) and its records to ``report``."""
    sc = scenarios.load("dcarc-case1-set1")
    kf = sc.stage.plant.motor.kf
    true = true_plant(sc)  # the simulated plant in volts (force / kf)
    true_cog = dict(zip(true["harmonics"], zip(true["amplitudes"], true["phases"])))
    if progress is not None:
        progress("identification: blocked-force map")
    x = map_positions(0.05, 0.38, 0.001)
    f = blocked_force_map(sc.stage.plant, x, MAP_NOISE_N, seed=0)
    cog = identify_cogging(x, f, pitch="auto", harmonics="auto")
    rows = []
    for i, h in enumerate(cog.harmonics):
        ta, tp = true_cog.get(h, (0.0, np.nan))
        lo, hi = cog.ci95[f"A{h}"]
        rows.append({"harmonic": h, "A identified [V]": cog.amplitudes[i] / kf,
                     "A 95 % interval [V]": f"[{lo / kf:.4f}, {hi / kf:.4f}]", "A true [V]": ta,
                     "phase identified [rad]": cog.phases[i], "phase true [rad]": tp})
    cog_table = pd.DataFrame(rows).set_index("harmonic")
    pitch_lo, pitch_hi = cog.ci95["pitch"]
    fig_map = Figure("Blocked-force map of the simulated plant and its spectrum (like Fig. 2)",
                     save(_map_figure(x, f, cog, kf), out_dir, "dcarc_identify_cogging"))

    if progress is not None:
        progress("identification: excitation run")
    exc = excitation_run(sc.stage, sc.options)
    q = 3  # the paper's basis (38): harmonics 1, 2, 3
    est = identify_motion(exc.t, exc.y, exc.u, pitch=cog.pitch, harmonics=q, units="V")
    u_max = float(sc.stage.actuator.u_max)
    params = dcarc_params(est, u_max=u_max)
    truth = {"M": true["M"], "B": true["B"], "Af": true["Af"], "dn": true["d"]}
    th_rows = []
    for key, nm in (("mass", "M"), ("viscous", "B"), ("coulomb", "Af"), ("bias", "dn")):
        lo, hi = est.ci95[key]
        th_rows.append({"parameter": nm, "identified": getattr(est, key), "95 % interval": f"[{lo:.4f}, {hi:.4f}]",
                        "paper theta_hat(0)": PAPER_THETA0.get(nm, 0.0), "true plant": truth[nm]})
    theta_table = pd.DataFrame(th_rows).set_index("parameter")
    bounds = pd.DataFrame({"theta_min suggested": params["theta_min"], "theta0 suggested": params["theta0"],
                           "theta_max suggested": params["theta_max"],
                           "paper theta_min": list(registry.make("DCARC1").theta_min),
                           "paper theta_max": list(registry.make("DCARC1").theta_max)},
                          index=list(registry.make("DCARC1").theta_names))

    runs = {}
    for label, kw in (("DCARC1 (paper theta_hat(0))", {}),
                      ("DCARC1 (identified theta_hat(0))", {k: params[k] for k in ("theta0", "theta_min",
                                                                                   "theta_max", "pitch")})):
        if progress is not None:
            progress(f"identification: {label}")
        c = registry.make("DCARC1", name=label, **kw)
        r = simulate(sc.stage, c, sc.reference, duration or sc.duration, sc.options, title=f"{sc.name}: {label}")
        runs[label] = r
        rec = record(r, f"{sc.name}-identified" if "identified" in label else f"{sc.name}-paper-theta0")
        report.records.append(rec)
    run_table = pd.DataFrame([{"run": k, "e_M [um]": e_max(r.e) * 1e6, "L2[e] [um]": l2(r.e) * 1e6,
                               "L2[e] last second [um]": l2(r.e[r.t >= r.t[-1] - 1.0]) * 1e6}
                              for k, r in runs.items()]).set_index("run")
    fig_runs = Figure("Case 1 set 1: DCARC1 from the paper's and from the identified theta_hat(0)",
                      save(error_panels(list(runs.values()), "Case 1 set 1: DCARC1, paper vs identified theta_hat(0)"),
                           out_dir, "dcarc_identify_dcarc1"))
    text = (f"The paper identifies its X axis offline (Section V.A): least squares for M, B, A_f (0.1, 0.2, 0.1 in "
            f"volts), and a blocked-force map every 1 mm over 0.05-0.38 m whose frequency analysis gives the magnet "
            f"pitch P = 50 mm and the dominant 2nd and 3rd harmonics, hence the basis (38). Here the same step runs "
            f"on the simulated plant of dcarc-case1-set1 (docs/identify.md). The map (force-sensor noise "
            f"{MAP_NOISE_N} N) gives P = {cog.pitch * 1e3:.3f} mm (95 %: {pitch_lo * 1e3:.3f}-{pitch_hi * 1e3:.3f}) "
            f"and {len(cog.harmonics)} harmonics by BIC; the 2nd and 3rd are the largest, as in the paper. The "
            f"excitation run ({exc.t[-1]:.1f} s, speeds 0.05-0.4 m/s both ways under a 20 Hz PID) identified with "
            f"the basis (38) gives theta_hat(0); its residual RMS is {est.residual_rms:.3g} V and the condition "
            f"number {est.condition_number:.3g}.")
    report.sections.append(Section(
        title="Identification (Section V.A, Fig. 2, eq (38))", text=text,
        tables=[Table("Cogging harmonics from the blocked-force map (A in volts: N / kf)", cog_table),
                Table("theta_hat(0) from the excitation run vs the paper's offline estimates", theta_table),
                Table("Suggested bounds (docs/identify.md) beside the paper's", bounds),
                Table("DCARC1, Case 1 set 1, from the paper's and the identified theta_hat(0)", run_table)],
        figures=[fig_map, fig_runs]))
