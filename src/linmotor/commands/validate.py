"""``linmotor validate FILE``: check a scenario file (``-`` reads standard input) as ``run`` would."""

from __future__ import annotations

from .common import check_stems, load_scenario, quiet_option


def register(sub) -> None:
    sp = sub.add_parser("validate", help="check a scenario file (- reads standard input)")
    sp.add_argument("file", metavar="FILE")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a value (repeatable)")
    quiet_option(sp)
    sp.set_defaults(func=cmd_validate)


def cmd_validate(args) -> int:
    from ..gantry.builtin import is_gantry

    if is_gantry(args.file):
        from ..gantry import scenario as GS
        from .common import overrides

        g = GS.load(args.file, overrides(args.set))
        check_stems([c.name for c in g.controllers], g.name)
        print(f"{args.file}: OK: gantry scenario {g.name!r} ({g.arrangement}), {len(g.controllers)} controller(s) "
              f"({', '.join(c.name for c in g.controllers)}), duration {g.duration:g} s, Ts {g.options.Ts:g} s, "
              f"{g.options.substeps} substeps")
        return 0
    s = load_scenario(args.file, args.set, args.quiet)
    check_stems([c.name for c in s.controllers], s.name)
    label = "<stdin>" if args.file == "-" else args.file
    print(f"{label}: OK: scenario {s.name!r}, {len(s.controllers)} controller(s) "
          f"({', '.join(c.name for c in s.controllers)}), duration {s.duration:g} s, "
          f"Ts {s.options.Ts:g} s, " + (f"substeps auto (tolerance {s.options.tolerance:g} m)" if s.options.auto
                                         else f"{s.options.substeps} substeps"))
    return 0
