"""``linmotor reproduce dcarc|padob|gantry|all``: every case of a paper (all: both papers; gantry: the
DCARC testbed's X-Y gantry, by name only); tables, figures, report.html.

Every paper's module is checked before anything runs; the output directory (default
``results/``) is written as one set: the figures of each paper, metrics.json/.csv and
report.html. Exit codes: 0 ok, 1 a run diverged, 2 bad input (e.g. a ``--duration`` too short
for a paper's tables).
"""

from __future__ import annotations

import sys

from .common import UsageError, check_json_dest, check_out_dir, duration, error, quiet_option, show_progress

PAPERS = {"dcarc": "linmotor.papers.dcarc", "padob": "linmotor.papers.padob"}
"""Paper name -> module with ``reproduce(out_dir, duration=None, progress=None) -> PaperReport`` (``all``)."""
STUDIES = {"gantry": "linmotor.papers.gantry"}
"""Reproductions beyond the papers' own experiments, run by name only: the X-Y gantry of the DCARC
paper's testbed (two axes, contour error), whose axes and controllers the paper does not report."""


def register(sub) -> None:
    sp = sub.add_parser("reproduce", help="every case of a paper: tables, figures, report.html")
    sp.add_argument("paper", choices=[*PAPERS, *STUDIES, "all"])
    sp.add_argument("--out", metavar="DIR", help="output directory (default: results/)")
    sp.add_argument("--json", metavar="FILE", help="also write the metrics records as JSON (- for stdout)")
    sp.add_argument("--duration", type=duration, metavar="S", help="shorten every run to S seconds (for tests)")
    quiet_option(sp)
    sp.set_defaults(func=cmd_reproduce)


def _paper_module(name: str):
    """The reproduction module of paper ``name``; UsageError when it is missing or has no reproduce()."""
    import importlib
    import importlib.util

    mod = PAPERS[name] if name in PAPERS else STUDIES[name]
    try:
        found = mod in sys.modules or importlib.util.find_spec(mod) is not None
    except (ModuleNotFoundError, ValueError):
        found = False
    if not found:
        raise UsageError(f"paper {name!r}: its reproduction module {mod} is not installed in this "
                         f"linmotor (src/linmotor/papers/{name}.py is missing); nothing was run")
    m = importlib.import_module(mod)
    if not callable(getattr(m, "reproduce", None)):
        raise UsageError(f"paper {name!r}: module {mod} has no reproduce(out_dir, duration, progress)")
    return m


def cmd_reproduce(args) -> int:
    from tqdm import tqdm

    from ..files import OutputSet, print_text, write_csv, write_json
    from ..report import html
    from ..report.records import table_text
    from ..sim.engine import SimulationDiverged

    names = list(PAPERS) if args.paper == "all" else [args.paper]
    mods = {n: _paper_module(n) for n in names}  # every module checked before anything runs
    out = check_out_dir(args.out or "results")
    check_json_dest(args.json)
    reports, records = [], []
    with OutputSet(out) as staged:
        for n, m in mods.items():
            bar = tqdm(desc=f"reproduce {n}", unit="run", file=sys.stderr, disable=not show_progress(args.quiet),
                       bar_format="{desc}: {n_fmt} runs done [{elapsed}]{postfix}")
            started = [0]

            def progress(msg, bar=bar, started=started):
                if started[0]:
                    bar.update(1)  # the previous run has finished
                started[0] += 1
                bar.set_postfix_str(str(msg))

            try:
                rep = m.reproduce(staged.path / n, duration=args.duration, progress=progress)
            except SimulationDiverged as exc:
                bar.close()
                error(f"reproduce {n}: {exc}")
                return 1
            except ValueError as exc:  # e.g. a --duration too short for the paper's tables
                bar.close()
                error(f"reproduce {n}: {exc}")
                return 2
            if started[0]:
                bar.update(1)
            bar.set_postfix_str("")
            bar.close()
            reports.append(rep)
            for r in rep.records:
                r = dict(r)
                r.setdefault("paper", n)
                records.append(r)

        write_json(records, staged.path / "metrics.json")
        write_csv(records, staged.path / "metrics.csv")
        html.write_report(reports, staged.path / "report.html", records=records)
        staged.publish()
    if args.json:
        write_json(records, args.json)
    stream = sys.stderr if args.json == "-" else sys.stdout
    axes = [r for r in records if r.get("paper") in STUDIES]
    text = table_text([r for r in records if r.get("paper") not in STUDIES]) if len(axes) < len(records) else ""
    if axes:
        from ..gantry.metrics import table_text as gantry_table

        text = "\n\n".join(x for x in (text, gantry_table(axes)) if x)
    print_text(text, stream)
    print_text(f"report: {(out / 'report.html').resolve()}", stream)
    return 0
