"""The ``linmotor`` command: list, show, validate and run scenarios; reproduce the papers.

Exit codes: 0 on success, 1 when a run fails (e.g. diverges), 2 for bad input (a missing or
invalid file, an unknown name, a bad option). Errors are one line on stderr, without a
traceback. Progress bars go to stderr (only when it is a terminal; ``--quiet`` silences
them), so that ``--json -`` leaves clean JSON on stdout. See docs/cli.md.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import math
import os
import sys
from pathlib import Path

from .commands.args import number
from .files import OutputSet, atomic_write, check_writable_dir, check_writable_file, file_stem

PAPERS = {"dcarc": "linmotor.papers.dcarc", "padob": "linmotor.papers.padob"}
"""Paper name -> module with ``reproduce(out_dir, duration=None, progress=None) -> PaperReport``."""

# the summary table's columns (all fields are in the JSON records)


class UsageError(ValueError):
    """Bad input on the command line (exit code 2)."""


from .errors import RunFailed  # noqa: E402 - a run failed, e.g. diverged (exit code 1)


# ---- small helpers ---------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (and exit code 2)."""

    def error(self, message):
        raise UsageError(f"{message} (see `{self.prog} --help`)")


def _err(msg: str) -> None:
    print(f"linmotor: error: {' '.join(str(msg).split())}", file=sys.stderr)


def _info(msg: str, quiet: bool) -> None:
    if not quiet:
        print(msg, file=sys.stderr)


def _show_progress(quiet: bool) -> bool:
    return not quiet and sys.stderr.isatty()


def _clean(v):
    """JSON-safe values: non-finite floats become null, numpy scalars plain numbers."""
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        try:
            v = v.item()
        except (TypeError, ValueError):
            pass
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def write_json(records: list, dest: str | Path) -> None:
    """A list of records as JSON into ``dest`` (``-``: stdout), written atomically."""
    text = json.dumps(_clean(records), indent=2)
    if str(dest) == "-":
        _print(text, sys.stdout)
        return
    try:
        with atomic_write(Path(dest)) as f:
            f.write(text + "\n")
    except OSError as exc:
        if exc.filename is None:
            exc.filename = str(dest)
        raise


def write_csv(records: list, dest: Path) -> None:
    """Records as CSV (lists as JSON text), written atomically."""
    import csv

    cols: list = []
    for r in records:
        cols += [k for k in r if k not in cols]
    with atomic_write(dest) as f:
        w = csv.DictWriter(f, fieldnames=cols, lineterminator="\n")
        w.writeheader()
        for r in records:
            w.writerow({k: json.dumps(_clean(v)) if isinstance(v, (list, tuple, dict)) else _clean(v)
                        for k, v in r.items()})


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def table_text(records: list) -> str:
    """The summary table as fixed-width text (numbers right-aligned, 4 significant digits)."""
    from .report.records import TABLE_COLUMNS

    if not records:
        return "(no runs)"
    cols = list(TABLE_COLUMNS)
    for r in records:  # windowed maxima (e.g. constant_speed_e_max_um) after the standard columns
        cols += [k for k in r if k.endswith("_e_max_um") and k not in cols]
    if any(r.get("status", "ok") != "ok" for r in records):
        cols.append("status")
    rows = [[_cell(r.get(c, "ok" if c == "status" else None)) for c in cols] for r in records]
    widths = [max(len(c), *(len(row[j]) for row in rows)) for j, c in enumerate(cols)]
    left = [c == "status" or isinstance(records[0].get(c), str) for c in cols]  # text left, numbers right

    def line(cells):
        return "  ".join(f"{x:<{w}}" if lt else f"{x:>{w}}" for x, w, lt in zip(cells, widths, left)).rstrip()

    return "\n".join([line(cols), *(line(row) for row in rows)])


def _check_out_dir(out: str | None) -> Path | None:
    if out is None:
        return None
    if out == "":
        raise UsageError("--out '': is an empty path; accepted is a directory path")
    p = Path(out)
    try:
        check_writable_dir(p, "--out")
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return p


def _check_json_dest(dest: str | None) -> None:
    if dest is None or dest == "-":
        if dest == "-" and sys.stdout is None:
            raise UsageError("--json -: standard output is closed; accepted is a file path")
        return
    if dest == "":
        raise UsageError("--json '': is an empty path; accepted is a file path or - (standard output)")
    try:
        check_writable_file(Path(dest), "--json")
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _check_stems(names: list, scenario: str) -> None:
    """Refuse controller names whose result files would overwrite each other."""
    seen: dict = {}
    for n in names:
        stem = file_stem(scenario, n)
        if stem in seen and seen[stem] != n:
            raise UsageError(f"controller names {seen[stem]!r} and {n!r} of {scenario!r} are invalid together: "
                             f"both are written as {stem}.npz; accepted are names that differ in more than "
                             "case and punctuation")
        seen[stem] = n


_duration = number("a number of seconds > 0", lambda v: v > 0)

def _overrides(sets: list | None) -> dict:
    out = {}
    for s in sets or []:
        key, eq, value = s.partition("=")
        key = key.strip()
        if not eq or not key:
            raise UsageError(f"--set {s!r} is invalid: accepted is key.path=value (e.g. sim.Ts=1e-4)")
        out[key] = value.strip()
    return out


# ---- commands ----------------------------------------------------------------------------

def cmd_list(args) -> int:
    from .control import registry
    from .scenarios import builtin

    names = builtin.builtin_names()
    w = max([len(n) for n in names] + [len(n) for n in registry.presets()] + [8])
    print("Scenarios (linmotor show NAME / linmotor run NAME):")
    for n in names:
        try:
            desc = builtin.description(n)
        except (ValueError, OSError) as exc:  # a broken built-in must not hide the others
            desc = f"(invalid: {exc})"
        print(f"  {n:<{w}}  {' '.join(desc.split())}")
    print("Controllers (preset = NAME in a scenario's [[controllers]]; --controller picks among a scenario's):")
    for n, p in sorted(registry.presets().items()):
        print(f"  {n:<{w}}  {' '.join(p.description.split())}")
    return 0


def cmd_show(args) -> int:
    from . import scenarios

    cfg, _ = scenarios.load_config(args.scenario, _overrides(args.set))  # imports its plugins too
    sys.stdout.write(scenarios.to_toml(cfg))
    return 0


def _load(spec: str, sets, quiet: bool):
    """Load a scenario; say so when a local file shadows the built-in scenario of the same name."""
    from . import scenarios

    if spec != "-" and Path(spec).exists() and spec in scenarios.builtin_names():
        _info(f"linmotor: note: {spec!r} is the file ./{spec}, not the built-in scenario {spec!r} "
              f"(name the built-in one from another directory, or the file as ./{spec})", quiet)
    return scenarios.load(spec, _overrides(sets))


def cmd_validate(args) -> int:
    s = _load(args.file, args.set, args.quiet)
    _check_stems([c.name for c in s.controllers], s.name)
    label = "<stdin>" if args.file == "-" else args.file
    print(f"{label}: OK: scenario {s.name!r}, {len(s.controllers)} controller(s) "
          f"({', '.join(c.name for c in s.controllers)}), duration {s.duration:g} s, "
          f"Ts {s.options.Ts:g} s, {s.options.substeps} substeps")
    return 0


def _run_scenario(s, controllers, duration, quiet, label):
    """Run controllers of a scenario; (results, records, failure message or None)."""
    from tqdm import tqdm

    from .report.records import record
    from .sim.engine import SimulationDiverged

    results, records, failed = [], [], None
    bar = tqdm(controllers, desc=label, unit="run", file=sys.stderr, disable=not _show_progress(quiet),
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
    from .errors import ScenarioError

    s = _load(args.scenario, args.set, args.quiet)
    names = args.controller or [c.name for c in s.controllers]
    for n in names:
        s.controller(n)  # raises ScenarioError naming the accepted controllers
    if len(set(names)) != len(names):
        raise UsageError("--controller: a controller is named twice")
    _check_stems(names, s.name)
    out = _check_out_dir(args.out)
    _check_json_dest(args.json)
    duration = args.duration or s.duration
    if args.duration is not None:
        try:
            s.check(duration, source=f"{args.scenario} with --duration {args.duration:g}")
        except ScenarioError as exc:
            raise UsageError(str(exc)) from None

    results, records, failed = _run_scenario(s, names, duration, args.quiet, s.name)

    table = table_text(records)
    _print(table, sys.stderr if args.json == "-" else sys.stdout)
    if args.json:
        write_json(records, args.json)
    if out is not None:
        from .report import html, summary

        with OutputSet(out) as staged:
            rep = summary.scenario_report(s, results, staged.path, records)
            for r in results:
                r.save(staged.path / f"{file_stem(s.name, r.controller)}.npz")
            write_json(records, staged.path / "metrics.json")
            write_csv(records, staged.path / "metrics.csv")
            html.write_report([rep], staged.path / "report.html", records=records)
            staged.publish()
        _info(f"wrote {out}/: {file_stem(s.name)}_error.png/.svg, {file_stem(s.name)}_<controller>.npz, "
              "metrics.json, metrics.csv, report.html", args.quiet)
    if failed:
        _err(failed)
        return 1
    return 0


def _print(text: str, stream) -> None:
    try:
        stream.write(text + "\n")
        stream.flush()
    except OSError as exc:
        if exc.filename is None and not isinstance(exc, BrokenPipeError):
            exc.filename = "standard output" if stream is sys.stdout else "standard error"
        raise


def _paper_module(name: str):
    mod = PAPERS[name]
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

    from .report import html
    from .sim.engine import SimulationDiverged

    names = list(PAPERS) if args.paper == "all" else [args.paper]
    mods = {n: _paper_module(n) for n in names}  # every module checked before anything runs
    out = _check_out_dir(args.out or "results")
    _check_json_dest(args.json)
    reports, records = [], []
    with OutputSet(out) as staged:
        for n, m in mods.items():
            bar = tqdm(desc=f"reproduce {n}", unit="run", file=sys.stderr, disable=not _show_progress(args.quiet),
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
                _err(f"reproduce {n}: {exc}")
                return 1
            except ValueError as exc:  # e.g. a --duration too short for the paper's tables
                bar.close()
                _err(f"reproduce {n}: {exc}")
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
    _print(table_text(records), stream)
    _print(f"report: {(out / 'report.html').resolve()}", stream)
    return 0


# ---- the parser --------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="linmotor", description="Linear-motor stages under digital controllers: "
                "scenarios, runs and the reproduction of the DCARC and PADOB papers.")
    p.add_argument("--version", action=_Version, nargs=0, help="print the version and exit")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    def common(sp):
        sp.add_argument("-q", "--quiet", action="store_true", help="no progress bars or notes on stderr")

    sp = sub.add_parser("list", help="the built-in scenarios and controllers, one line each")
    common(sp)
    sp.set_defaults(func=cmd_list)

    sp = sub.add_parser("show", help="a scenario resolved (every default filled in) as TOML")
    sp.add_argument("scenario", metavar="FILE|NAME")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a value (repeatable)")
    common(sp)
    sp.set_defaults(func=cmd_show)

    sp = sub.add_parser("validate", help="check a scenario file (- reads standard input)")
    sp.add_argument("file", metavar="FILE")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a value (repeatable)")
    common(sp)
    sp.set_defaults(func=cmd_validate)

    sp = sub.add_parser("run", help="run a scenario (all its controllers unless named) and print its metrics")
    sp.add_argument("scenario", metavar="FILE|NAME")
    sp.add_argument("--controller", "-c", action="append", metavar="NAME",
                    help="run only this controller of the scenario (repeatable)")
    sp.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                    help="override a value, e.g. --set plant.motor.payload=2 (repeatable)")
    sp.add_argument("--duration", type=_duration, metavar="S", help="simulated time [s] (default: the scenario's)")
    sp.add_argument("--out", metavar="DIR", help="write the error figure (PNG, SVG), results (.npz), metrics.json")
    sp.add_argument("--json", metavar="FILE", help="write the metrics records as JSON (- for stdout)")
    common(sp)
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("reproduce", help="every case of a paper: tables, figures, report.html")
    sp.add_argument("paper", choices=[*PAPERS, "all"])
    sp.add_argument("--out", metavar="DIR", help="output directory (default: results/)")
    sp.add_argument("--json", metavar="FILE", help="also write the metrics records as JSON (- for stdout)")
    sp.add_argument("--duration", type=_duration, metavar="S", help="shorten every run to S seconds (for tests)")
    common(sp)
    sp.set_defaults(func=cmd_reproduce)
    importlib.import_module("linmotor.commands.analyze").register(sub)
    importlib.import_module("linmotor.commands.identify").register(sub)
    importlib.import_module("linmotor.commands.sweep").register(sub)
    importlib.import_module("linmotor.commands.tune").register(sub)
    return p


class _Version(argparse.Action):
    """--version, looked up only when asked (importlib.metadata is slow to import)."""

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"linmotor {_version()}")
        parser.exit()


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("linmotor")
    except Exception:  # noqa: BLE001 - not installed as a distribution
        return "unknown"


class Terminated(BaseException):
    """SIGTERM (or SIGHUP) received: unwinds like Ctrl-C, so that partial outputs are removed."""


def _on_signal(signum, frame):  # noqa: ARG001 - signal handler signature
    raise Terminated(signum)


def _streams() -> None:
    """Standard streams that never fail on a character they cannot encode."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):
            pass


def main(argv: list | None = None) -> int:
    """Run the command; returns the exit code (the entry point passes it to sys.exit).

    Every failure is one line on stderr: exit 2 for bad input, 1 when a run or the environment
    fails (a full disk, an unwritable file), 130/143 when interrupted; an unexpected error is
    one line too, with a request to report it.
    """
    import signal

    for name in ("stdout", "stderr"):  # a closed stream (>&-) becomes /dev/null rather than None
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w"))  # noqa: SIM115 - lives as long as the process
    _streams()
    for sig, handler in ((signal.SIGTERM, _on_signal), (signal.SIGHUP, _on_signal),
                         (signal.SIGINT, signal.default_int_handler)):
        try:
            signal.signal(sig, handler)
        except (ValueError, OSError):  # not the main thread
            pass
    parser = build_parser()
    try:
        from .errors import ScenarioError

        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            raise UsageError("a command is missing: accepted are " + ", ".join(_COMMANDS)
                             + " (see `linmotor --help`)")
        code = int(args.func(args) or 0)
        sys.stdout.flush()
        return code
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if isinstance(exc.code, int) else 0
    except (UsageError, ScenarioError) as exc:
        _err(exc)
        return 2
    except RunFailed as exc:
        _err(exc)
        return 1
    except KeyboardInterrupt:
        _err("interrupted; nothing half-written was left")
        return 130
    except Terminated as exc:
        _err(f"terminated by signal {exc.args[0]}; nothing half-written was left")
        return 128 + int(exc.args[0])
    except BrokenPipeError:
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the interpreter's flush
        except OSError:
            pass
        return 0
    except RecursionError:
        _err("the input is nested too deeply (arrays or tables inside each other thousands of levels deep)")
        return 2
    except OSError as exc:  # the environment failed: a full disk, a file that cannot be written
        where = f" {exc.filename}" if getattr(exc, "filename", None) else " standard output"
        _err(f"cannot write{where}: {exc.strerror or exc}")
        _quiet_exit()
        return 1
    except MemoryError:
        _err("out of memory: shorten the run (duration) or raise the sample period (sim.Ts)")
        return 1
    except Exception as exc:  # noqa: BLE001 - last resort: one line, never a traceback
        _err(f"unexpected error {type(exc).__name__}: {exc} (please report this, with the command line)")
        return 1


def _quiet_exit() -> None:
    """Make the interpreter's final flush of a failing stdout silent (e.g. a full disk)."""
    try:
        sys.stdout.flush()
    except OSError:
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        except OSError:
            pass


_COMMANDS = ("list", "show", "validate", "run", "reproduce", "analyze", "identify", "experiment", "sweep", "tune")


def _entry() -> None:  # pragma: no cover - the console script calls main() via sys.exit
    sys.exit(main())


if __name__ == "__main__":
    sys.exit(main())
