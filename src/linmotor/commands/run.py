"""``linmotor run FILE|NAME``: run a scenario's controllers (all unless named) and print their metrics.

Exit codes: 0 when every run finished, 1 when one diverged (the others still run and are
reported), 2 for bad input. ``--out DIR`` writes the error figure, one ``.npz`` per run,
metrics.json/.csv and report.html as one set (docs/cli.md).
"""

from __future__ import annotations

import sys

from .common import (UsageError, check_json_dest, check_out_dir, check_outputs_apart, check_stems, duration, error, info,
                     load_scenario, quiet_option, scenario_inputs, show_progress)


def register(sub) -> None:
    sp = sub.add_parser("run", help="run a scenario (all its controllers unless named) and print its metrics")
    sp.add_argument("scenario", metavar="FILE|NAME")
    sp.add_argument("--controller", "-c", action="append", metavar="NAME",
                    help="run only this controller of the scenario (repeatable)")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                    help="override a value, e.g. --set plant.motor.payload=2 (repeatable)")
    sp.add_argument("--duration", type=duration, metavar="S", help="simulated time [s] (default: the scenario's)")
    sp.add_argument("--out", metavar="DIR", help="write the error figure (PNG, SVG), results (.npz), metrics.json")
    sp.add_argument("--json", metavar="FILE", help="write the metrics records as JSON (- for stdout)")
    quiet_option(sp)
    sp.set_defaults(func=cmd_run)


def _run_controllers(s, controllers, duration, quiet, label):
    """Run controllers of a scenario; (results, records, failure message or None)."""
    from tqdm import tqdm

    from ..report.records import record
    from ..sim.engine import SimulationDiverged

    results, records, failed = [], [], None
    bar = tqdm(controllers, desc=label, unit="run", file=sys.stderr, disable=not show_progress(quiet),
               leave=False)
    for c in bar:
        bar.set_postfix_str(c)
        try:
            res = s.run(c, duration)
            status = "ok"
        except SimulationDiverged as exc:
            res, status = exc.result, str(exc)
            failed = failed or str(exc)
        results.append(res)
        rec = record(res, s.name)
        rec["status"] = status
        records.append(rec)
    bar.close()
    return results, records, failed


def cmd_run(args) -> int:
    from ..errors import ScenarioError
    from ..files import OutputSet, file_stem, print_text, write_csv, write_json
    from ..report.records import table_text

    if args.controller and len(set(args.controller)) != len(args.controller):
        raise UsageError("--controller: a controller is named twice")
    # only the chosen controllers are built and checked (another entry's error is not this run's)
    s = load_scenario(args.scenario, args.set, args.quiet, controllers=args.controller)
    names = args.controller or [c.name for c in s.controllers]
    check_stems(names, s.name)
    out = check_out_dir(args.out)
    check_json_dest(args.json)
    check_outputs_apart([("--json", args.json)], scenario_inputs(args.scenario, s))
    duration = args.duration or s.duration
    if args.duration is not None:
        try:
            s.check(duration, source=f"{args.scenario} with --duration {args.duration:g}")
        except ScenarioError as exc:
            raise UsageError(str(exc)) from None

    results, records, failed = _run_controllers(s, names, duration, args.quiet, s.name)

    table = table_text(records)
    print_text(table, sys.stderr if args.json == "-" else sys.stdout)
    if args.json:
        write_json(records, args.json)
    if out is not None:
        from ..report import html, summary

        with OutputSet(out) as staged:
            rep = summary.scenario_report(s, results, staged.path, records)
            for r in results:
                r.save(staged.path / f"{file_stem(s.name, r.controller)}.npz")
            write_json(records, staged.path / "metrics.json")
            write_csv(records, staged.path / "metrics.csv")
            html.write_report([rep], staged.path / "report.html", records=records)
            staged.publish()
        info(f"wrote {out}/: {file_stem(s.name)}_error.png/.svg, {file_stem(s.name)}_<controller>.npz, "
             "metrics.json, metrics.csv, report.html", args.quiet)
    if failed:
        error(failed)
        return 1
    return 0
