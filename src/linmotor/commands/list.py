"""``linmotor list``: the built-in scenarios, the controller presets and the built-in sweeps, one line each."""

from __future__ import annotations

from .common import quiet_option


def register(sub) -> None:
    sp = sub.add_parser("list", help="the built-in scenarios and controllers, one line each")
    quiet_option(sp)
    sp.set_defaults(func=cmd_list)


def cmd_list(args) -> int:
    from ..control import registry
    from ..scenarios import builtin

    names = builtin.builtin_names()
    w = max([len(n) for n in names] + [len(n) for n in registry.presets()] + [8])
    print("Scenarios (linmotor show NAME / linmotor run NAME):")
    for n in names:
        try:
            desc = builtin.description(n)
        except (ValueError, OSError) as exc:  # a broken built-in must not hide the others
            desc = f"(invalid: {exc})"
        print(f"  {n:<{w}}  {' '.join(desc.split())}")
    from ..gantry import builtin as gantry

    print("Gantry scenarios, two axes (linmotor run NAME; docs/gantry.md):")
    for n in gantry.builtin_names():
        print(f"  {n:<{w}}  {' '.join(gantry.description(n).split())}")
    print("Controllers (preset = NAME in a scenario's [[controllers]]; --controller picks among a scenario's):")
    for n, p in sorted(registry.presets().items()):
        print(f"  {n:<{w}}  {' '.join(p.description.split())}")
    from ..sweeps import builtin_sweep_names, sweep_description

    sweeps = builtin_sweep_names()
    if sweeps:
        print("Sweeps (linmotor sweep NAME / linmotor tune ... --robust NAME):")
        for n in sweeps:
            print(f"  {n:<{w}}  {' '.join(sweep_description(n).split())}")
    return 0
