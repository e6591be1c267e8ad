"""``linmotor export c FILE|NAME --controller NAME --out DIR``: a scenario's controllers as C99
modules (``NAME.h``, ``NAME.c``), optionally with the cost of their step (``--bench``)."""

from __future__ import annotations

import sys

from .common import UsageError, check_json_dest, check_out_dir, info, load_scenario, quiet_option

#: what ``export`` writes
FORMATS = ("c",)
PRECISIONS = ("float64", "float32")


def register(sub) -> None:
    sp = sub.add_parser("export", help="a scenario's controllers as C99 modules for a target (NAME.h, NAME.c)")
    sp.add_argument("format", metavar="FORMAT", help="what to write: c (a C99 module per controller)")
    sp.add_argument("scenario", metavar="FILE|NAME")
    sp.add_argument("--controller", "-c", action="append", metavar="NAME",
                    help="export only this controller of the scenario (repeatable; default: all)")
    sp.add_argument("--out", metavar="DIR", help="the directory the modules are written to")
    sp.add_argument("--precision", default="float64", metavar="P",
                    help="the arithmetic of the module: float64 (default) or float32")
    sp.add_argument("--bench", action="store_true",
                    help="print the step's time per call, instruction count (callgrind) and object size")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a value (repeatable)")
    sp.add_argument("--json", metavar="FILE", help="write the --bench figures as JSON (- for stdout)")
    quiet_option(sp)
    sp.set_defaults(func=cmd_export)


def _bench_line(r: dict) -> str:
    o = r["object"]
    ins = r["instructions_per_step"]
    arm = r["arm"]
    arm_text = arm if isinstance(arm, str) else "; ".join(
        f"{t}: text {s['text']} B, rodata {s['rodata']} B, data {s['data']} B" for t, s in arm.items())
    return (f"{r['controller']} ({r['precision']}): {r['ns_per_step']:.1f} ns per step (median of {r['calls']} calls), "
            + (f"{ins:.0f} instructions per step (callgrind), " if ins is not None else
               "instructions: valgrind not found, ")
            + f"object: text {o.get('text', 0)} B, rodata {o.get('rodata', 0)} B, data {o.get('data', 0)} B; "
            f"structs: params {r['params_bytes']} B, state {r['state_bytes']} B; arm: {arm_text}")


def cmd_export(args) -> int:
    from ..files import print_text, write_json

    if args.format not in FORMATS:
        raise UsageError(f"FORMAT {args.format!r} is invalid: accepted is one of {', '.join(FORMATS)}")
    if args.precision not in PRECISIONS:
        raise UsageError(f"--precision {args.precision!r} is invalid: accepted is one of {', '.join(PRECISIONS)}")
    if args.out is None and not args.bench:
        raise UsageError("--out is missing: accepted is a directory to write the modules to (or --bench alone)")
    if args.controller and len(set(args.controller)) != len(args.controller):
        raise UsageError("--controller: a controller is named twice")
    if args.json and not args.bench:
        raise UsageError("--json is invalid without --bench: accepted is --bench --json FILE")
    out = check_out_dir(args.out)
    check_json_dest(args.json)
    s = load_scenario(args.scenario, args.set, args.quiet, controllers=args.controller)
    names = args.controller or [c.name for c in s.controllers]

    from ..deploy.export import export_c, module_of

    try:
        for n in names:
            module_of(s, n, args.precision)  # a controller without a C body is bad input, before any file
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if out is not None:
        from ..deploy.export import compiled_here

        if not compiled_here():
            info("linmotor: note: no C compiler (gcc) here: the modules are written unchecked (apt-get install gcc "
                 "to check them)", args.quiet)
        paths = export_c(s, names, out, args.precision)
        info(f"wrote {', '.join(str(p) for p in paths)}", args.quiet)
    if args.bench:
        from ..deploy.bench import bench

        records = [bench(s, n, args.precision) for n in names]
        print_text("\n".join(_bench_line(r) for r in records), sys.stderr if args.json == "-" else sys.stdout)
        if args.json:
            write_json(records, args.json)
    return 0
