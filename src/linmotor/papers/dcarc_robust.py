"""The robust study beside the DCARC reproduction: the built-in sweep ``dcarc-case1-robust``
(Case 1 set 1 with payload, viscous friction, a motor-side structural mode and a current loop
known only to a band) run with the paper's PID, DCARC1, DCARC1-fast and the ``PID-robust``
preset; per controller the percentiles of L2[e] of the measured error and the worst margins of
the loop model over the same cases (:mod:`linmotor.sweeps.margins`).

``benchmarks/robust_table.py`` prints the same table; ``reproduce dcarc`` has it as a section.
"""

from __future__ import annotations

import numpy as np

from .. import scenarios, sweeps
from ..sweeps import margins as M
from ..sweeps import runner
from ..sweeps.tune import Evaluator, Problem

SWEEP = "dcarc-case1-robust"
#: presets run on the same cases as the sweep's first controller with that preset
EXTRA = ("PID-robust",)


def study(samples: int | None = None, duration: float | None = None, extra=EXTRA):
    """[(label, sweep, controller)]: the built-in sweep (``samples`` cases, ``duration`` runs when
    given) for each of its controllers, then one sweep per extra preset."""
    base = sweeps.load(SWEEP)
    vary = [v.model_dump(exclude_none=True) for v in base.config.vary]
    fixed = {**base.fixed, **({"duration": float(duration)} if duration else {})}

    def make(name, controllers, extra_set):
        return sweeps.Sweep(base=base.config.base, controllers=list(controllers), design=base.config.design,
                            samples=samples or base.config.samples, seed=base.config.seed, name=name,
                            set={**fixed, **extra_set}, vary=vary, metrics=list(base.metrics),
                            description=base.config.description)

    sw = make(base.name, base.controllers, {})
    out = [(c, sw, c) for c in sw.controllers]
    first = sw.controllers[0]
    for preset in extra:
        out.append((preset, make(f"{base.name}-{preset}", [first], {f"controllers[{first}].preset": preset}), first))
    return out


#: what each term of the limit study changes in the built-in sweep (labels of :func:`limits_study`)
LIMIT_TERMS = ("the band", "ideal encoder (resolution 0)", "no structural mode", "no current loop",
               "mode fixed at 800 Hz, damping 0.02", "no cogging", "payload known to the feedforward")


def limits_study(preset: str = "PID-robust", samples: int | None = None, duration: float | None = None):
    """[(label, sweep, controller)]: ``preset`` on the built-in sweep's cases with one term of the
    stage removed or fixed at a time (:data:`LIMIT_TERMS`): the encoder's quantization (resolution
    0), the structural mode (its three bands dropped), the current loop (its band dropped), the mode
    only at the frequency and damping of its worst margins (800 Hz, 0.02), the cogging force
    (amplitudes 0), the payload (fixed at the mass the preset's feedforward assumes). The first
    entry is the band itself. The term whose removal lowers p99 most is what limits it."""
    from ..control import registry

    base = sweeps.load(SWEEP)
    vary = [v.model_dump(exclude_none=True) for v in base.config.vary]
    fixed = {**base.fixed, **({"duration": float(duration)} if duration else {})}
    first = base.controllers[0]
    motor = scenarios.load(base.config.base).config.plant.motor   # normalized units: mass in V/(m/s^2)
    payload_kg = (registry.make(preset).mass_ff - motor.mass) * motor.kf

    def drop(*paths):
        return [v for v in vary if v["path"] not in paths]

    variants = [
        (LIMIT_TERMS[0], vary, {}),
        (LIMIT_TERMS[1], vary, {"encoder.resolution": 0.0}),
        (LIMIT_TERMS[2], drop("plant.flexible.frequency", "plant.flexible.damping", "plant.flexible.load_fraction"), {}),
        (LIMIT_TERMS[3], drop("plant.amplifier.bandwidth"), {}),
        (LIMIT_TERMS[4], drop("plant.flexible.frequency", "plant.flexible.damping"),
         {"plant.flexible.frequency": 800.0, "plant.flexible.damping": 0.02}),
        (LIMIT_TERMS[5], vary, {"plant.forces[0].amplitudes": [0.0] * 5}),
        (LIMIT_TERMS[6], drop("plant.motor.payload"), {"plant.motor.payload": payload_kg}),
    ]
    out = []
    for i, (label, vs, extra) in enumerate(variants):
        sw = sweeps.Sweep(base=base.config.base, controllers=[first], design=base.config.design,
                          samples=samples or base.config.samples, seed=base.config.seed,
                          name=f"{base.name}-{preset}-limit{i}",
                          set={**fixed, f"controllers[{first}].preset": preset, **extra}, vary=vs,
                          metrics=list(base.metrics), description=f"{base.config.description}; {label}")
        out.append((label, sw, first))
    return out


def case_limits(index: int, preset: str = "PID-robust", duration: float | None = None) -> list:
    """The terms of :func:`limits_study` on one case of the built-in sweep (``index`` as ``linmotor sweep``
    numbers them): [(term, L2[e] of the measured error [um])], the case as it is first."""
    from ..control import registry

    base = sweeps.load(SWEEP)
    over = {k: v for k, v in base.cases[index].overrides.items()}
    first = base.controllers[0]
    motor = scenarios.load(base.config.base).config.plant.motor
    flex = ("plant.flexible.frequency", "plant.flexible.damping", "plant.flexible.load_fraction")
    variants = [
        over,
        {**over, "encoder.resolution": 0.0},
        {k: v for k, v in over.items() if k not in flex},
        {k: v for k, v in over.items() if k != "plant.amplifier.bandwidth"},
        {**over, "plant.flexible.frequency": 800.0, "plant.flexible.damping": 0.02},
        {**over, "plant.forces[0].amplitudes": [0.0] * 5},
        {**over, "plant.motor.payload": (registry.make(preset).mass_ff - motor.mass) * motor.kf},
    ]
    out = []
    for label, v in zip(LIMIT_TERMS, variants):
        s = scenarios.load(base.config.base, {**v, f"controllers[{first}].preset": preset})
        out.append((label, float(s.run(first, duration).metrics()["e_meas_rms_um"])))
    return out


def run(entries, store, workers: int | None = None, inline: bool = False, progress=None,
        margins: bool = True) -> list:
    """Run every entry's sweep into ``store`` and analyse every case (unless ``margins`` is false: the
    margin fields are then None); one row per controller:
    ``controller``, ``cases``, ``failed``, p50/p90/p99/max of ``e_meas_rms_um``, ``saturated_max``,
    ``worst_pm``, ``worst_gm``, ``max_s_db``, ``unstable``, ``margin_misses`` (cases with PM < 30 deg or
    peak |S| > 6 dB, or unstable), and ``records`` (the runs, labelled)."""
    done, rows = set(), []
    for label, sw, ctrl in entries:
        if id(sw) not in done:
            if progress:
                progress(f"{sw.name}: {len(sw.cases)} cases x {len(sw.controllers)} controllers")
            runner.run(sw, store, workers=workers, inline=inline)
            done.add(id(sw))
        recs = [dict(r, controller=label) for r in runner.records(sw, store) if r["controller"] == ctrl]
        good = [r for r in recs if r.get("status", "ok") == "ok"]
        e = np.array([r["e_meas_rms_um"] for r in good], float)

        def pct(p):
            return float(np.percentile(e, p)) if e.size else None

        row = {"controller": label, "cases": len(recs), "failed": len(recs) - len(good),
               "p50": pct(50), "p90": pct(90), "p99": pct(99), "max": float(e.max()) if e.size else None,
               "saturated_max": max((r["saturated_fraction"] for r in good), default=None), "records": recs}
        if not margins:
            rows.append({**row, "worst_pm": None, "worst_gm": None, "max_s_db": None, "unstable": None,
                         "margin_misses": None, "no_model": None})
            continue
        prob = Problem(base_text=sw.base_text, base_label=sw.name, controller=ctrl, params=(), ranges={},
                       cases=[c.overrides for c in sw.cases], start={}, plugin_dir=sw.plugin_dir)
        ev = Evaluator(prob, 1 if inline else (workers or 1))
        try:
            ms = ev.map(prob.tasks({}), M.case_margins)
        finally:
            ev.close()
        ok = [m for m in ms if m["status"] == "ok"]
        w = M.worst(ok) if ok else {}
        misses = sum(1 for m in ok if not m["closed_loop_stable"] or m["phase_margin_deg"] is None
                     or m["phase_margin_deg"] < 30 or m["sensitivity_peak_db"] is None or m["sensitivity_peak_db"] > 6)
        rows.append({**row, "worst_pm": w.get("phase_margin_deg"), "worst_gm": w.get("gain_margin_db"),
                     "max_s_db": w.get("sensitivity_peak_db"),
                     "unstable": sum(1 for m in ok if not m["closed_loop_stable"]), "margin_misses": misses,
                     "no_model": len(ms) - len(ok)})
    return rows


def frame(rows):
    """The table of :func:`run`'s rows (pandas), the columns named for a report."""
    import pandas as pd

    return pd.DataFrame([{"controller": r["controller"], "cases": r["cases"], "failed": r["failed"],
                          "L2[e] p50 [um]": r["p50"], "p90 [um]": r["p90"], "p99 [um]": r["p99"],
                          "max [um]": r["max"], "saturated (max)": r["saturated_max"],
                          "worst PM [deg]": r["worst_pm"], "worst GM [dB]": r["worst_gm"],
                          "max |S| [dB]": r["max_s_db"], "cases missing PM 30 / |S| 6 dB": r["margin_misses"]}
                         for r in rows]).set_index("controller")
