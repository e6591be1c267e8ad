"""``linmotor tune SCENARIO --controller NAME --params kp,ki,kd``: gains by Optuna.

Minimizes L2[e] of the measured error (``e_meas_rms_um``; ``--objective e_meas_max_um`` for e_M,
``e_rms_um`` for the true error) of one scenario, or the
mean or worst case over a sweep's cases (``--robust``), under constraints on the loop's stability
margins (every trial is analysed with the loop model of ``linmotor analyze`` first and pruned,
unsimulated, when it is unstable or misses a margin on any case: default phase margin >= 30 deg,
gain margin >= 6 dB, peak |S| <= 6 dB), the saturated fraction (default: never saturate), the
chattering index and the input peak. The study is
kept in ``--storage`` (SQLite) and continues when the same command is run again. Ends with
the best parameters as a scenario snippet and a comparison with the starting gains;
``--evaluate SWEEPFILE`` also runs both on the cases of another sweep. See docs/sweeps.md.
"""

from __future__ import annotations

import math
import sys
from contextlib import contextmanager

from .common import (UsageError, check_json_dest, check_outputs_apart, info, integer, nonnegative, number, overrides,
                     scenario_inputs)


_positive_int = integer(1)
_limit = nonnegative
_positive = number("a number > 0", lambda v: v > 0)
_fraction = number("a fraction from 0 to 1", lambda v: 0 <= v <= 1)

#: the margin options: (option, Limits field, default, unit, what it bounds)
MARGIN_OPTIONS = (("--min-phase-margin", "min_phase_margin", 30.0, "DEG", "deg", "phase margin"),
                  ("--min-gain-margin", "min_gain_margin", 6.0, "DB", "dB", "gain margin"),
                  ("--max-sensitivity-db", "max_sensitivity_db", 6.0, "DB", "dB", "peak |S|"))
#: the largest value a margin limit can have and still be met: a phase margin is at most 180 deg
MARGIN_MOST = {"--min-phase-margin": 180.0}


def _margin_limit(opt: str):
    """A margin option's value: a number >= 0 (up to what a loop can have), ``0`` or ``none``
    switching the constraint off (None)."""
    import argparse

    most = MARGIN_MOST.get(opt, math.inf)

    def convert(text: str):
        if text.strip().lower() == "none":
            return None
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and 0 <= v <= most):
            upto = f" up to {most:g}" if math.isfinite(most) else ""
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is a number >= 0{upto}, or 0 or none "
                                             "to switch the constraint off")
        return None if v == 0 else v

    return convert


def register(sub) -> None:
    sp = sub.add_parser("tune", help="tune controller parameters with Optuna (resumable, robust over a sweep)",
                        description="Minimize a metric over controller parameters under constraints; "
                        "see docs/sweeps.md.")
    sp.add_argument("scenario", metavar="FILE|NAME")
    sp.add_argument("--controller", "-c", required=True, metavar="NAME", help="the scenario's controller to tune")
    sp.add_argument("--params", required=True, metavar="P1,P2,...", help="parameters to tune, e.g. kp,ki,kd")
    sp.add_argument("--range", action="append", metavar="P=LO:HI",
                    help="search range of a parameter (log-uniform; default start/10 .. 10 start)")
    sp.add_argument("--trials", type=_positive_int, default=40, metavar="N",
                    help="finished trials of the study (a rerun with the same storage continues up to N)")
    sp.add_argument("--storage", metavar="FILE.sqlite", help="Optuna storage (SQLite): resumable study")
    sp.add_argument("--robust", metavar="SWEEPFILE", help="judge each trial over the cases of this sweep")
    sp.add_argument("--aggregate", choices=("mean", "worst", "p90"), default="mean",
                    help="with --robust: the mean, the worst case or the 90th percentile of the objective over "
                         "the cases (default mean)")
    sp.add_argument("--objective", default=None, metavar="METRIC",
                    help="metric to minimize (default e_meas_rms_um = L2[e] of the measured error; e_rms_um: "
                         "of the true error; e_meas_max_um = e_M)")
    sp.add_argument("--objectives", metavar="M1,M2,...",
                    help="minimize several metrics at once (e.g. e_meas_rms_um,chattering): Optuna's "
                         "multi-objective TPE; prints the Pareto front of the feasible trials")
    sp.add_argument("--out", metavar="DIR", help="with --objectives: write the Pareto front's figure "
                    "(tune_pareto.png/.svg) and table (pareto.csv)")
    sp.add_argument("--max-saturated", type=_fraction, default=0.0, metavar="F",
                    help="constraint: saturated fraction of the samples (default 0: never saturate)")
    sp.add_argument("--max-chattering", type=_limit, metavar="X", help="constraint: chattering index")
    sp.add_argument("--max-u", type=_positive, metavar="V", help="constraint: peak input |u|")
    for opt, dest, default, metavar, unit, what in MARGIN_OPTIONS:
        sp.add_argument(opt, dest=dest, type=_margin_limit(opt), default=default, metavar=metavar,
                        help=f"constraint on every case's loop model: {what} "
                             f"{'<=' if opt.startswith('--max') else '>='} {metavar} {unit} (default {default:g}; "
                             "0 or none: off)")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a value (repeatable)")
    sp.add_argument("--duration", type=_limit, metavar="S", help="simulated time of every run [s]")
    sp.add_argument("--workers", "-j", type=_positive_int, default=1, metavar="N",
                    help="trials evaluated in parallel on N processes (default 1)")
    sp.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    sp.add_argument("--evaluate", metavar="SWEEPFILE", help="afterwards, run the start and the best "
                    "parameters on the cases of this sweep and compare them")
    sp.add_argument("--json", metavar="FILE", help="write best_params, best_value, start_value, trials, ... (- for stdout)")
    sp.add_argument("-q", "--quiet", action="store_true", help="no progress or notes on stderr")
    sp.set_defaults(func=cmd_tune)


def _ranges(args, params, start) -> dict:
    out = {}
    for r in args.range or []:
        key, eq, val = r.partition("=")
        lo, colon, hi = val.partition(":")
        try:
            lo_f, hi_f = float(lo), float(hi)
        except ValueError:
            lo_f = hi_f = math.nan
        if not eq or not colon or key.strip() not in params or not (0 < lo_f < hi_f < math.inf):
            raise UsageError(f"--range {r!r} is invalid: accepted is P=LO:HI with P one of {', '.join(params)} "
                             "and 0 < LO < HI")
        out[key.strip()] = (lo_f, hi_f)
    for p in params:
        if p not in out:
            s = float(start[p])
            if not s > 0:
                raise UsageError(f"--params {p}: the starting value is {s!r}, so no default range "
                                 f"(start/10 .. 10 start): accepted is a --range {p}=LO:HI")
            from ..sweeps.tune import SPAN

            out[p] = (s / SPAN, s * SPAN)
    return out


def _summary(rows: list, metrics=("e_meas_rms_um", "e_rms_um", "e_max_um", "saturated_fraction", "u_peak")) -> dict:
    import numpy as np

    ok = [r["record"] for r in rows if r["status"] == "ok"]
    out = {"cases": len(rows), "failed": len(rows) - len(ok)}
    for m in metrics:
        x = np.array([r[m] for r in ok], float)
        out[m] = {"p50": float(np.percentile(x, 50)), "p90": float(np.percentile(x, 90)),
                  "max": float(x.max()), "mean": float(x.mean())} if x.size else None
    return out


def cmd_tune(args) -> int:
    from .. import scenarios, sweeps
    from ..sweeps import METRICS, tune

    check_json_dest(args.json)
    if not 0 <= args.seed < 2**32:
        raise UsageError(f"--seed {args.seed} is invalid: accepted is an integer from 0 to 2**32 - 1")
    if args.aggregate != "mean" and not args.robust:
        raise UsageError(f"--aggregate {args.aggregate} is invalid without --robust SWEEPFILE: it says how the "
                         "cases of a sweep are combined")
    if args.evaluate is not None:  # checked now, not after the tuning has run
        try:
            sweeps.load(args.evaluate)
        except sweeps.SweepError as exc:
            raise UsageError(f"--evaluate {args.evaluate}: {exc}") from None
    objectives = _objectives(args, METRICS)
    if args.objective is None:
        args.objective = objectives[0] if objectives else "e_meas_rms_um"
    if args.objective not in METRICS:
        raise UsageError(f"--objective {args.objective!r} is invalid: accepted is one of {', '.join(METRICS)}")
    out_dir = None
    if args.out is not None:
        if not objectives:
            raise UsageError(f"--out {args.out}: accepted only with --objectives (it writes the Pareto front)")
        from .common import check_out_dir

        out_dir = check_out_dir(args.out)
    if args.storage is not None:
        _check_storage(args.storage)
    check_outputs_apart([("--json", args.json)],
                        [*scenario_inputs(args.scenario), ("--robust sweep file", args.robust),
                         ("--evaluate sweep file", args.evaluate), ("storage", args.storage)])
    over = overrides(args.set)
    if args.duration is not None:
        if args.duration <= 0:
            raise UsageError(f"--duration {args.duration!r} is invalid: accepted is a number of seconds > 0")
        over["duration"] = args.duration
    from .common import refuse_gantry

    refuse_gantry(args.scenario, "tune")
    s = scenarios.load(args.scenario, over)
    s.controller(args.controller)
    fields = tune.controller_fields(s, args.controller)
    params = tuple(p.strip() for p in args.params.split(",") if p.strip())
    if not params or len(set(params)) != len(params):
        raise UsageError(f"--params {args.params!r} is invalid: accepted is a comma-separated list of distinct "
                         f"parameters of {args.controller} ({', '.join(fields)})")
    for p in params:
        if p not in fields:
            raise UsageError(f"--params {p!r} is invalid for {args.controller}: accepted are {', '.join(fields)}")
    start = {p: float(fields[p]) for p in params}
    ranges = _ranges(args, params, start)

    base_text, cases, label = sweeps.scenario_text(args.scenario), [dict(over)], s.name
    plugins_at = sweeps.plugin_dir(args.scenario)
    if args.robust:
        sw = sweeps.load(args.robust)
        try:
            scenarios.load(sw.base, {**sw.cases[0].overrides, **over}).controller(args.controller)
        except scenarios.ScenarioError as exc:
            raise UsageError(f"--robust {args.robust}: {exc}") from None
        base_text, label, plugins_at = sw.base_text, f"{sw.name} ({len(sw.cases)} cases)", sw.plugin_dir
        cases = [{**c.overrides, **over} for c in sw.cases]
    limits, margin_notes = _limits(args, base_text, cases, plugins_at, start)
    problem = tune.Problem(base_text=base_text, base_label=label, controller=args.controller, params=params,
                           ranges=ranges, cases=cases, start=start, objective=args.objective,
                           aggregate=args.aggregate if args.robust else "mean",
                           max_saturated=args.max_saturated, max_chattering=args.max_chattering, max_u=args.max_u,
                           plugin_dir=plugins_at, limits=limits, objectives=objectives)
    # every parameter at both ends of its range must give a valid scenario (e.g. kd >= 0)
    for p, (lo, hi) in ranges.items():
        for v in (lo, hi):
            try:
                scenarios.load(args.scenario if not args.robust else sw.base,
                               {**cases[0], f"controllers[{args.controller}].params.{p}": v})
            except scenarios.ScenarioError as exc:
                raise UsageError(f"--range {p}: {v!r}: {exc}") from None

    info(f"tune {args.controller} on {label}: {', '.join(f'{p} in [{lo:g}, {hi:g}]' for p, (lo, hi) in ranges.items())}; "
         f"minimize {(problem.aggregate + ' ') if args.robust else ''}{' and '.join(problem.names)} "
         f"with saturated fraction <= "
         f"{args.max_saturated:g}" + (f", chattering <= {args.max_chattering:g}" if args.max_chattering is not None else "")
         + (f", |u| <= {args.max_u:g} V" if args.max_u is not None else "")
         + (f", {limits.describe()} on {'every case' if args.robust else 'the loop model'}" if limits else "")
         + f"; {args.trials} trials", args.quiet)
    for note in margin_notes:
        info(f"note: {note}", args.quiet)

    def progress(number, j):
        if not args.quiet and sys.stderr.isatty():
            v = j.get("value")
            what = f"pruned ({j['pruned']})" if "pruned" in j else "failed" if v is None else f"{v:.4g}"
            print(f"\r  trial {number}: {what}   ", end="", file=sys.stderr)

    try:
        with _storage_turn(args.storage, args.quiet):
            out = tune.tune(problem, args.trials, storage=args.storage, workers=args.workers, seed=args.seed,
                            progress=progress)
    except tune.NoFeasibleTrial as exc:
        from ..errors import RunFailed

        raise RunFailed(str(exc)) from None
    if not args.quiet and sys.stderr.isatty():
        print(file=sys.stderr)
    dest = sys.stderr if args.json == "-" else sys.stdout
    preset = s.config.controllers[[c.name for c in s.config.controllers].index(args.controller)].preset or args.controller
    for note in out.margin_notes:
        info(f"note: {note}", args.quiet)
    print(f"# best of {out.trials} trials ({out.feasible} met the constraints"
          + (f", {out.pruned} pruned by the margins before simulation" if limits else "")
          + f"), study {out.study_name}", file=dest)
    print(tune.snippet(args.controller, preset, out.best_params), file=dest, end="")
    print("# best parameters: " + ", ".join(f"{k} = {float(v)!r}" for k, v in out.best_params.items()), file=dest)
    ratio = out.start_value / out.best_value if out.start_value and out.best_value > 0 else math.nan
    if objectives:
        print(f"# the Pareto front's point of least {objectives[0]} (the whole front below)", file=dest)
    start_ok = out.start_feasible
    print(f"# {problem.names[0]}: start {out.start_value:.4g} -> best {out.best_value:.4g} "
          + (f"({ratio:.2f}x better)" if start_ok else "(the start misses a constraint, so it cannot be the best)")
          if out.start_value is not None else f"# {problem.names[0]}: best {out.best_value:.4g}", file=dest)
    for name, m in (("start", out.start_metrics), ("best", out.best_metrics)):
        if m:
            print(f"#   {name}: " + ", ".join(f"{k} {v:.4g}" for k, v in m.items()), file=dest)
    for name, m in (("start", out.start_margins), ("best", out.best_margins)):
        if m:
            print(f"#   {name} margins{' (worst case)' if args.robust else ''}: " + _margin_text(m), file=dest)
    if not limits:
        print("# margins: not constrained" + (f" ({margin_notes[0]})" if margin_notes else ""), file=dest)
    if objectives:
        table = _pareto_table(out.pareto, problem)
        print(f"# Pareto front: {len(out.pareto)} of the {out.feasible} feasible trials"
              + (" (margins: the worst case over the cases)" if args.robust else ""), file=dest)
        print(table.to_string(index=False, float_format=lambda x: f"{x:.4g}") if len(table) else "(empty)",
              file=dest)
        if out_dir is not None:
            _write_pareto(out_dir, out, problem, table, label)
            info(f"wrote {out_dir}/: tune_pareto.png/.svg, pareto.csv", args.quiet)
    result = {"scenario": label, "controller": args.controller, "objective": args.objective,
              "aggregate": problem.aggregate, "best_params": out.best_params, "best_value": out.best_value,
              "start_params": start, "start_value": out.start_value, "start_feasible": out.start_feasible,
              "improvement": ratio, "trials": out.trials,
              "feasible_trials": out.feasible, "best_metrics": out.best_metrics, "start_metrics": out.start_metrics,
              "constraints": {"max_saturated": args.max_saturated, "max_chattering": args.max_chattering,
                              "max_u": args.max_u, "min_phase_margin_deg": args.min_phase_margin,
                              "min_gain_margin_db": args.min_gain_margin,
                              "max_sensitivity_db": args.max_sensitivity_db},
              "margins_constrained": limits is not None, "margin_notes": list(margin_notes) + list(out.margin_notes),
              "pruned_trials": out.pruned, "best_margins": out.best_margins, "start_margins": out.start_margins,
              "study": out.study_name, "evaluation": None}
    if objectives:
        result.update(objectives=list(objectives), start_values=out.start_values, pareto=out.pareto)
    if args.evaluate:
        ev = sweeps.load(args.evaluate)
        ev_cases = [{**c.overrides, **({"duration": args.duration} if args.duration else {})} for c in ev.cases]
        try:
            scenarios.load(ev.base, ev_cases[0]).controller(args.controller)
        except scenarios.ScenarioError as exc:
            raise UsageError(f"--evaluate {args.evaluate}: {exc}") from None
        result["evaluation"] = {"sweep": ev.name}
        for name, vals in (("start", start), ("best", out.best_params)):
            rows = tune.evaluate(problem, vals, ev_cases, ev.base_text, args.workers)
            summ = _summary(rows)
            result["evaluation"][name] = summ
            print(f"# on {ev.name} ({summ['cases']} cases, {summ['failed']} failed), {name}: "
                  + ", ".join(f"{m} p50 {v['p50']:.4g} max {v['max']:.4g}" for m, v in summ.items()
                              if isinstance(v, dict)), file=dest)
    if args.json:
        from ..files import write_json

        write_json(result, args.json)
    return 0


def _objectives(args, metrics) -> tuple:
    """The metrics of ``--objectives`` (empty without it), checked."""
    if args.objectives is None:
        return ()
    names = tuple(x.strip() for x in args.objectives.split(",") if x.strip())
    bad = [x for x in names if x not in metrics]
    if len(names) < 2 or len(set(names)) != len(names) or bad:
        raise UsageError(f"--objectives {args.objectives!r} is invalid: accepted is two or more distinct metrics "
                         f"separated by commas, each one of {', '.join(metrics)}")
    if args.objective is not None:
        raise UsageError(f"--objective {args.objective!r} is invalid with --objectives: accepted is one of the two")
    return names


def _pareto_table(front: list, problem):
    import pandas as pd

    rows = []
    for p in front:
        m = p.get("margins") or {}
        rows.append({"trial": p["trial"], **p["objectives"], **p["params"],
                     **{k: m.get(k) for k in ("crossover_hz", "phase_margin_deg", "gain_margin_db",
                                              "sensitivity_peak_db", "modulus_margin")}})
    return pd.DataFrame(rows)


def _write_pareto(out_dir, out, problem, table, label: str) -> None:
    from ..files import OutputSet
    from ..report.figures import save
    from ..sweeps.report import pareto_figure

    with OutputSet(out_dir) as staged:
        fig = pareto_figure(problem.names, out.pareto, out.feasible_values, out.start_values,
                            f"tune {problem.controller} on {label}: Pareto front of the feasible trials")
        save(fig, staged.path, "tune_pareto")
        table.to_csv(staged.path / "pareto.csv", index=False, float_format="%.17g")
        staged.publish()


def _margin_text(m: dict) -> str:
    def f(key, fmt, unit=""):
        v = m.get(key)
        return "none" if v is None else f"{v:{fmt}}{unit}"

    return (f"stable {'yes' if m.get('closed_loop_stable') else 'no'}, crossover_hz {f('crossover_hz', '.4g')}, "
            f"phase_margin_deg {f('phase_margin_deg', '.4g')}, gain_margin_db {f('gain_margin_db', '.4g')}, "
            f"sensitivity_peak_db {f('sensitivity_peak_db', '.4g')}, modulus_margin {f('modulus_margin', '.4g')}")


def _limits(args, base_text: str, cases: list, plugin_dir, start: dict):
    """The margin constraints of the options (None: no loop model) and the notes to print."""
    from ..sweeps import margins, tune

    notes = []
    for opt, dest, _default, _mv, _unit, what in MARGIN_OPTIONS:
        if getattr(args, dest) is None:
            notes.append(f"{opt} off: the {what} is not constrained")
    probe = tune.Problem(base_text=base_text, base_label="", controller=args.controller, params=tuple(start),
                         ranges={}, cases=cases[:1], start=start, plugin_dir=plugin_dir)
    chk = margins.case_margins(probe.tasks(start)[0])
    if chk["status"] == "no_linear_part":
        return None, [f"{args.controller}: {chk['message']}: tuned without margin constraints"]
    limits = margins.Limits(args.min_phase_margin, args.min_gain_margin, args.max_sensitivity_db)
    return limits, notes


@contextmanager
def _storage_turn(path: str | None, quiet: bool):
    """Tunings of one storage take turns (an ``flock`` on the file, which SQLite's own locks
    ignore): a second waits until the first has finished, then continues the study, so neither
    marks the other's running trials failed."""
    if path is None:
        yield
        return
    import fcntl
    import os

    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            info(f"linmotor tune: --storage {path} is in use by another tuning: waiting for it to finish", quiet)
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _check_storage(path: str) -> None:
    """The same checks as the sweep store: a writable SQLite file or a new one."""
    from ..sweeps.store import SweepError, check_sqlite_path

    try:
        check_sqlite_path(path, "--storage", "an Optuna storage written by linmotor tune")
    except SweepError as exc:
        raise UsageError(str(exc)) from None
    import os
    import sqlite3

    if os.path.isfile(path) and os.path.getsize(path) > 0:
        try:
            db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
            try:
                tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            finally:
                db.close()
        except sqlite3.Error as exc:
            raise UsageError(f"--storage {path}: cannot be read as SQLite ({exc})") from None
        if "meta" in tables and "studies" not in tables:
            raise UsageError(f"--storage {path}: is a sweep store of linmotor sweep, not an Optuna storage: "
                             "accepted is an Optuna storage written by linmotor tune, or a new file")