"""``linmotor analyze``: the loop's Bode, Nyquist and margins as simulated, and a measured FRF.

::

    linmotor analyze SCENARIO [--controller NAME ...] [--set KEY.PATH=VALUE ...] [--velocity V]
                              [--measure | --plant-frf FRF.csv] [--json FILE|-] [--out DIR] [--quiet]

For each controller (all of the scenario's that have a linear part, or those named) it builds
the discrete-time model of the loop (:func:`linmotor.analysis.loop_model`) and prints its
margins; ``--measure`` also measures the loop gain on the nonlinear simulation
(:func:`linmotor.analysis.measure.measure_frf`) and prints how far it lies from the model;
``--plant-frf`` closes each controller around a measured plant FRF instead of the scenario's
model plant (:mod:`linmotor.commands.frf`). See docs/analysis.md.
"""

from __future__ import annotations

import sys

from .common import UsageError, check_json_dest, check_out_dir, check_outputs_apart, info, number, overrides, scenario_inputs

#: the table's columns (every field is in the JSON records)
COLUMNS = ("controller", "closed_loop_stable", "crossover_hz", "phase_margin_deg", "gain_margin_db",
           "gain_margin_hz", "sensitivity_peak_db", "sensitivity_peak_hz", "modulus_margin")
MEASURED_COLUMNS = ("measured_L_max_abs_db", "measured_L_max_abs_deg")


_velocity = number("a finite speed in m/s from -1000 to 1000", lambda v: abs(v) <= 1e3)

def register(sub) -> None:
    """Add the ``analyze`` subcommand to the ``linmotor`` parser's subparsers."""
    from ..analysis import DEFAULT_VELOCITY

    sp = sub.add_parser("analyze", help="loop gain, sensitivity, margins of a scenario's controllers "
                        "(python-control model of the loop as simulated); --measure: FRF of the simulation")
    sp.add_argument("scenario", metavar="FILE|NAME")
    sp.add_argument("--controller", "-c", action="append", metavar="NAME",
                    help="analyze only this controller of the scenario (repeatable)")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                    help="override a value, e.g. --set plant.flexible.frequency=200 (repeatable)")
    sp.add_argument("--velocity", type=_velocity, default=DEFAULT_VELOCITY, metavar="V",
                    help=f"operating speed [m/s] of the linearization and the measurement (default {DEFAULT_VELOCITY:g})")
    sp.add_argument("--measure", action="store_true",
                    help="also measure L and S on the nonlinear simulation (multisine at the plant input)")
    sp.add_argument("--plant-frf", metavar="FRF.csv",
                    help="a measured plant FRF (f_hz and magnitude,phase_deg or real,imag; docs/analysis.md): the "
                    "margins of each controller around it instead of the model plant")
    sp.add_argument("--json", metavar="FILE", help="write the margin records as JSON (- for stdout)")
    sp.add_argument("--out", metavar="DIR", help="write Bode and Nyquist figures (PNG, SVG), analysis.json, FRF CSVs")
    sp.add_argument("-q", "--quiet", action="store_true", help="no notes on stderr")
    sp.set_defaults(func=cmd_analyze)


def _table(records: list) -> str:
    import pandas as pd

    from .frf import FRF_COLUMNS

    cols = list(COLUMNS) + [c for c in MEASURED_COLUMNS + FRF_COLUMNS if any(c in r for r in records)]
    df = pd.DataFrame([{k: r.get(k) for k in cols} for r in records])
    with pd.option_context("display.width", 200, "display.max_columns", 50):
        return df.to_string(index=False, float_format=lambda x: f"{x:.4g}", na_rep="-")


def analyze_controller(s, c, velocity: float, measure: bool) -> tuple[dict, object, dict | None]:
    """(record, model, measurement or None) of one controller of scenario ``s``."""
    from ..analysis import loop_model, margins
    from ..analysis.measure import compare, measure_frf

    model = loop_model(s.stage, c, s.options, velocity=velocity)
    rec = {"scenario": s.name, "controller": c.name, **margins(model), "operating_velocity": velocity,
           "Ts": s.options.Ts, "delay": s.options.delay, "model": _json_info(model.info)}
    meas = None
    if measure:
        meas = measure_frf(s.stage, c, s.options, velocity=velocity)
        cmp_ = compare(meas)
        rec.update({f"measured_{k}": v for k, v in cmp_.items()})
    return rec, model, meas


def _json_info(d: dict) -> dict:
    return {k: (_json_info(v) if isinstance(v, dict) else v) for k, v in d.items()}


def cmd_analyze(args) -> int:
    from .. import scenarios
    from ..analysis import NoLinearPart
    from ..errors import RunFailed
    from ..files import OutputSet, file_stem, write_csv, write_json
    from ..sim.engine import SimulationDiverged

    from .common import refuse_gantry

    refuse_gantry(args.scenario, "analyze")
    s = scenarios.load(args.scenario, overrides(args.set))
    named = args.controller or []
    for n in named:
        s.controller(n)  # ScenarioError naming the accepted controllers
    if len(set(named)) != len(named):
        raise UsageError("--controller: a controller is named twice")
    out = check_out_dir(args.out)
    check_json_dest(args.json)
    check_outputs_apart([("--json", args.json)], [*scenario_inputs(args.scenario, s),
                         *([("--plant-frf", args.plant_frf)] if args.plant_frf is not None else [])])
    if args.plant_frf is not None:
        if args.measure:
            raise UsageError("--measure and --plant-frf: give one of them (--measure measures L on the simulated "
                              "stage; --plant-frf analyses the controllers around a measured plant)")
        return _with_plant_frf(args, s, named, out)
    records, items, notes = [], [], []
    for c in ([s.controller(n) for n in named] or list(s.controllers)):
        try:
            rec, model, meas = analyze_controller(s, c, args.velocity, False)
        except NoLinearPart as exc:
            if named:
                raise UsageError(f"--controller {c.name}: {exc}") from None
            notes.append(f"linmotor analyze: {c.name}: skipped: {' '.join(str(exc).split())}")
            continue
        except ValueError as exc:   # e.g. a Q-filter or velocity filter that does not fit Ts
            raise UsageError(f"{s.name}: controller {c.name}: {exc}") from None
        if args.measure and rec.get("closed_loop_stable") is False:
            notes.append(f"linmotor analyze: {c.name}: not measured: the loop is unstable, so the simulation has no "
                         "frequency response to measure (its margins above are the model's)")
        elif args.measure:
            try:
                rec, model, meas = analyze_controller(s, c, args.velocity, True)
            except SimulationDiverged as exc:
                raise RunFailed(f"--measure {c.name}: {exc}") from None
            except ValueError as exc:   # e.g. every line next to a cogging harmonic at this speed
                raise UsageError(f"--measure {c.name}: {exc}") from None
        records.append(rec)
        items.append((c, model, rec, meas))
    if not records:
        raise UsageError(f"scenario {s.name!r}: none of its controllers ("
                         + ", ".join(c.name for c in s.controllers)
                         + ") has a linear part; accepted are PID-FF, DOB/PI-DOB, ARC and DCARC")
    for note in notes:
        info(note, args.quiet)
    table = _table(records)
    print(table, file=sys.stderr if args.json == "-" else sys.stdout)
    if args.json:
        write_json(records, args.json)
    if out is not None:
        from ..analysis.figures import bode_figure, nyquist_figure
        from ..analysis.measure import cogging_lines
        from ..report.figures import save

        with OutputSet(out) as staged:
            d = staged.path
            for c, model, rec, meas in items:
                stem = f"{s.name}_{c.name}"  # figures: lower case, words joined by _ (report.figures.save)
                marks = cogging_lines(s.stage, args.velocity, model.nyquist_hz) if meas is not None else ()
                save(bode_figure(model, rec, meas, f"{s.name}: {c.name}", marks), d, f"{stem}_bode")
                save(nyquist_figure(model, rec, f"{s.name}: {c.name}"), d, f"{stem}_nyquist")
                if meas is not None:
                    import numpy as np

                    rows = [{"f_hz": float(f), "L_db": float(20 * np.log10(abs(a))),
                             "L_deg": float(np.degrees(np.angle(a))), "L_model_db": float(20 * np.log10(abs(b))),
                             "L_model_deg": float(np.degrees(np.angle(b))), "S_db": float(20 * np.log10(abs(sm))),
                             "S_model_db": float(20 * np.log10(abs(smm))), "coherence": float(co)}
                            for f, a, b, sm, smm, co in zip(meas.f_hz, meas.values, meas.L_model, meas.S.values,
                                                            meas.S_model, meas.coherence)]
                    write_csv(rows, d / f"{file_stem(s.name, c.name)}_frf.csv")
            write_json(records, d / "analysis.json")
            staged.publish()
        info(f"wrote {out}/: <scenario>_<controller>_bode.png/.svg, _nyquist.png/.svg"
             + (", _frf.csv" if args.measure else "") + ", analysis.json", args.quiet)
    return 0


def _with_plant_frf(args, s, named, out) -> int:
    """``analyze --plant-frf``: each controller (with a linear part) around the measured plant."""
    from ..analysis import NoLinearPart
    from ..files import OutputSet, write_json
    from .frf import analyze_plant_frf, read_plant_frf, write_plant_frf_outputs

    plant = read_plant_frf(args.plant_frf, s.options.Ts)
    records, items, notes = [], [], []
    for c in ([s.controller(n) for n in named] or list(s.controllers)):
        try:
            rec, loop = analyze_plant_frf(s, c, plant, args.velocity, args.plant_frf)
        except NoLinearPart as exc:
            if named:
                raise UsageError(f"--controller {c.name}: {exc}") from None
            notes.append(f"linmotor analyze: {c.name}: skipped: {' '.join(str(exc).split())}")
            continue
        except ValueError as exc:
            raise UsageError(f"{s.name}: controller {c.name}: {exc}") from None
        records.append(rec)
        items.append((c, loop, rec))
    if not records:
        raise UsageError(f"scenario {s.name!r}: none of its controllers ("
                         + ", ".join(c.name for c in s.controllers)
                         + ") has a linear part; accepted are PID-FF, DOB/PI-DOB, ARC and DCARC")
    for note in notes:
        info(note, args.quiet)
    lo, hi = records[0]["frf_band_hz"]
    info(f"linmotor analyze: around the measured plant {args.plant_frf} ({records[0]['frf_lines']} lines, "
         f"{lo:g} .. {hi:g} Hz); frf_vs_model: L against the model plant's L on the lines of coherence >= 0.99",
         args.quiet)
    print(_table(records), file=sys.stderr if args.json == "-" else sys.stdout)
    if args.json:
        write_json(records, args.json)
    if out is not None:
        with OutputSet(out) as staged:
            write_plant_frf_outputs(staged.path, s, items, True)
            write_json(records, staged.path / "analysis.json")
            staged.publish()
        info(f"wrote {out}/: <scenario>_<controller>_frf_bode.png/.svg, _frf_nyquist.png/.svg, _plant_frf.csv, "
             "analysis.json", args.quiet)
    return 0
