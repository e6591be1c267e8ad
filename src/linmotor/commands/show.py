"""``linmotor show FILE|NAME``: a scenario resolved (every default filled in) as TOML."""

from __future__ import annotations

import sys

from .common import StdoutClosed, overrides, quiet_option


def register(sub) -> None:
    sp = sub.add_parser("show", help="a scenario resolved (every default filled in) as TOML")
    sp.add_argument("scenario", metavar="FILE|NAME")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a value (repeatable)")
    quiet_option(sp)
    sp.set_defaults(func=cmd_show)


def cmd_show(args) -> int:
    from .. import scenarios
    from ..files import stdout_closed
    from ..gantry.builtin import is_gantry

    if stdout_closed():  # the TOML is the whole output
        raise StdoutClosed("show: standard output is closed, so the scenario's TOML would be lost; accepted is an "
                           "open standard output (linmotor show NAME > FILE)")
    if is_gantry(args.scenario):
        from ..gantry import scenario as gantry

        cfg, _ = gantry.load_config(args.scenario, overrides(args.set))
        sys.stdout.write(gantry.to_toml(cfg))
        return 0

    cfg, _ = scenarios.load_config(args.scenario, overrides(args.set))  # imports its plugins too
    sys.stdout.write(scenarios.to_toml(cfg))
    return 0
