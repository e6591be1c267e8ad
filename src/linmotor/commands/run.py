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
    sp.add_argument("--backend", default="compiled", metavar="B",
                    help="compiled (default: the numba loop) or c (the loop calling the exported C step, "
                         "compiled with gcc: software in the loop)")
    sp.add_argument("--precision", default="float64", metavar="P",
                    help="with --backend c: float64 (default) or float32; float32 prints the change of L2[e], e_M "
                         "and u against the double run")
    quiet_option(sp)
    sp.set_defaults(func=cmd_run)


BACKENDS = ("compiled", "c")
PRECISIONS = ("float64", "float32")


def _run_controllers(s, controllers, duration, quiet, label, runner=None):
    """Run controllers of a scenario (``runner(scenario, name, duration)``: the scenario's own by
    default); (results, records, failure message or None)."""
    from ..report.records import record
    from ..sim.engine import SimulationDiverged

    results, records, failed = [], [], None
    bar = None
    if show_progress(quiet):  # tqdm is imported only to draw the bar
        from tqdm import tqdm

        bar = tqdm(controllers, desc=label, unit="run", file=sys.stderr, leave=False)
    for c in controllers if bar is None else bar:
        if bar is not None:
            bar.set_postfix_str(c)
        try:
            res = s.run(c, duration) if runner is None else runner(s, c, duration)
            status = "ok"
        except SimulationDiverged as exc:
            res, status = exc.result, str(exc)
            failed = failed or str(exc)
        results.append(res)
        rec = record(res, s.name)
        rec["status"] = status
        records.append(rec)
    if bar is not None:
        bar.close()
    return results, records, failed


def cmd_run(args) -> int:
    from ..errors import ScenarioError
    from ..files import OutputSet, file_stem, print_text, write_csv, write_json
    from ..report.records import table_text

    if args.controller and len(set(args.controller)) != len(args.controller):
        raise UsageError("--controller: a controller is named twice")
    if args.backend not in BACKENDS:
        raise UsageError(f"--backend {args.backend!r} is invalid: accepted is one of {', '.join(BACKENDS)}")
    if args.precision not in PRECISIONS:
        raise UsageError(f"--precision {args.precision!r} is invalid: accepted is one of {', '.join(PRECISIONS)}")
    if args.precision != "float64" and args.backend != "c":
        raise UsageError(f"--precision {args.precision} is invalid with --backend {args.backend}: accepted is "
                         "--backend c (the simulator computes in double)")
    from ..gantry.builtin import is_gantry

    if is_gantry(args.scenario):
        if args.backend != BACKENDS[0]:
            raise UsageError(f"--backend {args.backend} is invalid for a gantry scenario: accepted is {BACKENDS[0]}")
        return _run_gantry(args)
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

    runner = None
    if args.backend == "c":
        from ..codegen.build import compiler
        from ..deploy.sil import run_c

        compiler()  # a missing compiler is one line before any run
        try:
            from ..deploy.export import module_of

            for n in names:
                module_of(s, n, args.precision)
        except ValueError as exc:
            raise UsageError(str(exc)) from None

        def runner(sc, name, d):
            return run_c(sc, name, d, args.precision)

    results, records, failed = _run_controllers(s, names, duration, args.quiet, s.name, runner)
    if args.backend == "c":
        for rec in records:
            rec["backend"] = "c" if args.precision == "float64" else "c-float32"
    table = table_text(records)
    stream = sys.stderr if args.json == "-" else sys.stdout
    if args.precision == "float32":
        from ..deploy.precision import precision_change

        lines = []
        for r, rec in zip(results, records):
            ch = precision_change(s, r.controller, duration, float32=r)
            rec["float32_change"] = ch
            lines.append(f"{r.controller}: float32 - float64: L2[e] {ch['dL2_um']:+.4g} um "
                         f"({ch['L2_um']:.4g} -> {ch['L2_float32_um']:.4g}), e_M {ch['deM_um']:+.4g} um "
                         f"({ch['eM_um']:.4g} -> {ch['eM_float32_um']:.4g}), u: max |du| {ch['du_max']:.3g} "
                         f"{ch['u_unit']} (closed loop), {ch['du_replay_max']:.3g} {ch['u_unit']} (same inputs)")
        table = table + "\n" + "\n".join(lines)
    print_text(table, stream)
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


def _run_gantry(args) -> int:
    """``linmotor run`` of a gantry scenario (``[[axes]]``): the contour and per-axis table; ``--out``: the
    XY and contour figures, one ``.npz`` per run and axis, metrics.json/.csv, report.html."""
    from ..errors import ScenarioError
    from ..files import OutputSet, file_stem, print_text, write_csv, write_json
    from ..gantry import scenario as GS
    from ..gantry.metrics import record, table_text
    from ..gantry.sim import GantryDiverged
    from .common import overrides

    s = GS.load(args.scenario, overrides(args.set))
    names = args.controller or [c.name for c in s.controllers]
    for n in names:
        s.controller(n)  # an unknown name: one line naming the accepted ones
    check_stems(names, s.name)
    out = check_out_dir(args.out)
    check_json_dest(args.json)
    duration = args.duration or s.duration
    if args.duration is not None:
        try:
            s.check(duration, source=f"{args.scenario} with --duration {args.duration:g}")
        except ScenarioError as exc:
            raise UsageError(str(exc)) from None
    results, records, failed = [], [], None
    for n in names:
        try:
            r = s.run(n, duration)
        except GantryDiverged as exc:
            failed = failed or f"{s.name}: {n}: {exc}"
            records.append({"scenario": s.name, "controller": n, "status": str(exc), "warnings": []})
            continue
        results.append(r)
        rec = record(r, s.name)
        rec["status"] = "ok"
        records.append(rec)
    print_text(table_text(records), sys.stderr if args.json == "-" else sys.stdout)
    if args.json:
        write_json(records, args.json)
    if out is not None:
        from ..gantry.report import section
        from ..report import html
        from ..report.base import PaperReport

        with OutputSet(out) as staged:
            rep = PaperReport(paper="gantry", title=s.name)
            if results:
                rep.sections.append(section(s.name, s.description, results, [record(r, s.name) for r in results],
                                            staged.path, s.name))
            for r in results:
                for a, res in r.axes.items():
                    res.save(staged.path / f"{file_stem(s.name, r.controller, a)}.npz")
            write_json(records, staged.path / "metrics.json")
            write_csv(records, staged.path / "metrics.csv")
            html.write_report([rep], staged.path / "report.html", records=records)
            staged.publish()
        info(f"wrote {out}/: {file_stem(s.name)}_xy.png/.svg, {file_stem(s.name)}_contour.png/.svg, "
             f"{file_stem(s.name)}_<controller>_<axis>.npz, metrics.json, metrics.csv, report.html", args.quiet)
    if failed:
        error(failed)
        return 1
    return 0
