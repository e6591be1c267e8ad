"""`make demo`: reproduce both papers into results/ (falls back to the built-in example)."""

from __future__ import annotations

import sys


def main() -> int:
    try:
        from .cli import main as cli_main
    except ImportError:  # the command line is not there yet: run the small example
        cli_main = None
    if cli_main is not None:
        return cli_main(["reproduce", "all", "--out", "results"])
    from . import scenarios

    s = scenarios.load("demo")
    for c in s.controllers:
        m = s.run(c.name).metrics()
        print(f"{s.name} {c.name}: e_max = {m['e_max_um']:.3f} um, L2[e] = {m['e_rms_um']:.3f} um, u_rms = {m['u_rms']:.3f} V")
    return 0


if __name__ == "__main__":
    sys.exit(main())
