"""Design studies beside the DCARC reproduction (report sections of ``reproduce dcarc``).

1. A payload x viscous-friction Monte Carlo of PID, DCARC1 and DCARC1-fast on Case 1: the
   base scenario dcarc-case1-set1 with the payload uniform in [0, 10] kg (the paper's set 2
   has 5 kg) and the viscous coefficient B within +-30 % of 0.2 V/(m/s), a Latin hypercube of
   24 cases (seed 7), every run the full 10.1 s.
2. A tuned PID: Optuna (30 trials) tunes Kp, Ki, Kd of the paper's PID (eq (39)) for the least
   L2[e] on Case 1 set 2 (5 kg) without saturating and within the default margins of
   ``linmotor tune`` (:class:`linmotor.sweeps.margins.Limits`); the tuned gains then run on the same Monte
   Carlo cases as the paper's PID and DCARC1, so they are judged on cases they were not tuned on.

3. The robust sweep ``dcarc-case1-robust`` (:mod:`linmotor.papers.dcarc_robust`): the paper's
   PID, DCARC1, DCARC1-fast and the PID-robust preset on 256 cases of a stage with a mode and a
   current loop known only to a band; percentiles of L2[e] and the worst margins.

``duration`` (quick runs) shortens every run and uses 4 cases and 6 trials.
"""

from __future__ import annotations

import pandas as pd

from .. import sweeps
from ..report.base import Figure, Section, Table
from ..report.figures import save
from ..sweeps import report as sweep_report
from ..sweeps import runner
from ..sweeps import margins as tuning_margins
from ..sweeps import tune as tuning
from ..sweeps.store import Store


def payload_friction(controllers, samples: int, *, design: str = "lhs", seed: int = 7, fixed: dict | None = None,
                     name: str | None = "dcarc-case1-payload-friction",
                     metrics=("e_rms_um", "e_max_um", "saturated_fraction", "chattering")) -> dict:
    """The keys of the Case 1 robustness sweep (a sweep file's keys, the arguments of
    :class:`linmotor.sweeps.Sweep`): payload U[0, 10] kg, viscous B x U[0.7, 1.3]."""
    head = {"base": "dcarc-case1-set1", "controllers": list(controllers), "design": design,
            "samples": samples, "seed": seed}
    if name is not None:
        head = {"name": name, **head}
    if metrics:
        head["metrics"] = list(metrics)
    return {**head, "set": dict(fixed or {}),
            "vary": [{"path": "plant.motor.payload", "uniform": [0.0, 10.0]},
                     {"path": "plant.motor.viscous", "uniform": [0.7, 1.3], "relative": True}]}


def payload_friction_sweep(controllers, samples: int, **options) -> str:
    """The same sweep as the text of a sweep file (for ``linmotor sweep FILE``); ``options`` as for
    :func:`payload_friction`."""
    import tomli_w

    return tomli_w.dumps(payload_friction(controllers, samples, **options))


CONTROLLERS = ["PID", "DCARC1", "DCARC1-fast"]


def _mc(controllers, samples, fixed: dict):
    return sweeps.Sweep(**payload_friction(controllers, samples, fixed=fixed), source="dcarc-case1-payload-friction")


def _run(sw, inline: bool):
    store = Store(":memory:")
    runner.run(sw, store, inline=inline)
    recs = runner.records(sw, store)
    store.close()
    return recs


def sections(out_dir, duration=None, progress=None) -> list:
    """The three study sections (Monte Carlo, tuned PID, the robust sweep)."""
    samples, trials = (24, 30) if duration is None else (4, 6)
    quick = duration is not None  # a few short runs: in this process, no worker start-up
    fixed = {} if duration is None else {"duration": float(duration)}
    if progress:
        progress(f"Monte Carlo: {samples} cases x {len(CONTROLLERS)} controllers")
    sw = _mc(CONTROLLERS, samples, fixed)
    recs = _run(sw, quick)
    mc = sweep_report.section(sw, recs, out_dir, title="Monte Carlo: payload x viscous friction (Case 1)",
                              stem="dcarc_case1_mc")
    mc.text = (f"{mc.text} The paper evaluates two payloads (0 and 5 kg); this samples the plane of payload "
               "and viscous friction the controllers' offline estimates (M = 0.1, B = 0.2) do not know.")

    # the tuned PID: on set 2, then on the Monte Carlo cases
    if progress:
        progress(f"tuning PID on dcarc-case1-set2 ({trials} trials)")
    from .. import scenarios

    base2 = sweeps.scenario_text("dcarc-case1-set2")
    s2 = scenarios.load("dcarc-case1-set2", fixed)
    start = {k: float(v) for k, v in tuning.controller_fields(s2, "PID").items() if k in ("kp", "ki", "kd")}
    problem = tuning.Problem(base_text=base2, base_label="dcarc-case1-set2", controller="PID",
                             params=("kp", "ki", "kd"), ranges={p: (v / 10, v * 10) for p, v in start.items()},
                             cases=[dict(fixed)], start=start, limits=tuning_margins.Limits())
    out = tuning.tune(problem, trials, workers=1 if quick else runner.default_workers(), seed=0)
    gains = out.best_params
    if progress:
        progress("tuned PID on the Monte Carlo cases")
    tuned_fixed = {**fixed, **{f"controllers[PID].params.{k}": v for k, v in gains.items()}}
    tuned = [dict(r, controller="PID-tuned") for r in _run(_mc(["PID"], samples, tuned_fixed), quick)]
    both = [r for r in recs if r["controller"] in ("PID", "DCARC1")] + tuned
    table = sweep_report.percentiles(both, ["e_rms_um", "e_max_um", "saturated_fraction", "chattering"])
    gains_t = pd.DataFrame({"paper (eq (39)-(41))": pd.Series(start), "tuned": pd.Series(gains)})
    gains_t.loc["L2[e] on set 2 [um]"] = [out.start_value, out.best_value]
    for key, label in (("crossover_hz", "crossover [Hz]"), ("phase_margin_deg", "phase margin [deg]"),
                       ("gain_margin_db", "gain margin [dB]"), ("sensitivity_peak_db", "peak |S| [dB]")):
        gains_t.loc[label] = [(m or {}).get(key) for m in (out.start_margins, out.best_margins)]
    figs = [Figure("L2[e] of the tuned PID beside the paper's PID and DCARC1 on the Monte Carlo cases",
                   save(sweep_report.metric_figure(sw, both, "e_rms_um"), out_dir, "dcarc_case1_tuned_pid"))]
    text = (f"Optuna (TPE, seed 0, {out.trials} trials, the paper's gains first) minimized L2[e] of PID on Case 1 set 2 "
            f"over Kp, Ki, Kd (log-uniform within a factor 10 of the paper's) subject to no saturation and to "
            f"the default margins of `linmotor tune` on the loop model (phase margin >= 30 deg, gain margin >= 6 dB, "
            f"peak |S| <= 6 dB; {out.pruned} trials pruned by them): "
            f"L2[e] {out.start_value:.3g} -> {out.best_value:.3g} um "
            f"({out.start_value / out.best_value:.1f}x). Then the tuned gains ran on the Monte Carlo cases above. "
            "Larger gains pass more of the encoder's 0.5 um quantization to the input: compare the chattering "
            "index (the paper's PID and DCARC1 keep theirs low). The stage model is a rigid mover with an ideal "
            "current loop, on which these margins allow a crossover of hundreds of Hz; with a structural mode or "
            "a slower current loop they would not (docs/analysis.md, docs/sweeps.md).")
    tuned_sec = Section("Tuned PID beside the paper's PID and DCARC1", text,
                        [Table("Gains and L2[e] on set 2 (the tuning case)", gains_t),
                         Table("Percentiles over the Monte Carlo cases", table)], figs)
    return [mc, tuned_sec, robust_section(out_dir, duration, progress)]


def robust_section(out_dir, duration=None, progress=None) -> Section:
    """The built-in sweep dcarc-case1-robust (256 cases; 4 with ``duration``) with the paper's PID,
    DCARC1, DCARC1-fast and the PID-robust preset: percentiles of L2[e] and the worst margins."""
    from . import dcarc_robust

    quick = duration is not None
    entries = dcarc_robust.study(4 if quick else None, duration)
    store = Store(":memory:")
    rows = dcarc_robust.run(entries, store, workers=None if quick else runner.default_workers(), inline=quick,
                            progress=progress)
    store.close()
    sw = entries[0][1]
    recs = [r for row in rows for r in row["records"]]
    figs = [Figure("L2[e] of the measured error against each uncertain parameter, every case of dcarc-case1-robust",
                   save(sweep_report.metric_figure(sw, recs, "e_meas_rms_um"), out_dir, "dcarc_case1_robust"))]
    text = (f"The built-in sweep `linmotor sweep dcarc-case1-robust`: Case 1 set 1 with {len(sw.cases)} scrambled "
            "Sobol' cases of payload 0-10 kg, viscous B x[0.7, 1.3], a motor-side structural mode of 400-800 Hz "
            "(damping 0.02-0.05, load fraction 0.2-0.4) and a first-order current loop of 1-3 kHz. L2[e] is that "
            "of the measured error; the margins are those of the loop model of `linmotor analyze` on every case "
            "(DCARC with its estimates frozen at theta(0)), the worst over the cases. PID-robust is the PID of "
            "eq (39) with gains chosen on the loop models of all 256 cases under phase margin >= 31.5 deg, gain "
            "margin >= 6.3 dB and peak |S| <= 5.7 dB (docs/sweeps.md); its margins on these cases are in the table.")
    return Section("Robust: Case 1 on a stage known to a band (mode, current loop, payload, friction)", text,
                   [Table("Percentiles over the cases and worst margins", dcarc_robust.frame(rows))], figs)
