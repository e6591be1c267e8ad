"""What the subcommands share: the bad-input error, one checked conversion for every numeric
option, the checks of the options many commands take (``--set``, ``--out``, ``--json``), loading
a scenario, and the notes and errors on stderr.

Every check raises :class:`UsageError` with one line naming the option, the bad value and what is
accepted; the command (linmotor.cli.main) prints it and exits 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..errors import RunFailed
from ..files import check_apart, check_writable_dir, check_writable_file, file_stem, stdout_closed


class UsageError(ValueError):
    """Bad input on the command line (exit code 2)."""


class StdoutClosed(RunFailed):
    """An output asked of a standard output that is closed: the environment failed (exit code 1)."""


# ---- argument types ----------------------------------------------------------------------

def number(accepted: str, ok=lambda v: True):
    """An argparse ``type``: a finite float for which ``ok(v)``; else the one-line error naming
    the value and ``accepted`` (e.g. ``number("a number > 0", lambda v: v > 0)``)."""

    def convert(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and ok(v)):
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is {accepted}")
        return v

    return convert


def integer(minimum: int = 1):
    """An argparse ``type``: an integer >= ``minimum``."""

    def convert(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            n = None
        if n is None or n < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is an integer >= {minimum}")
        return n

    return convert


positive = number("a number > 0", lambda v: v > 0)
nonnegative = number("a number >= 0", lambda v: v >= 0)
finite = number("a finite number")
duration = number("a number of seconds > 0", lambda v: v > 0)


def quiet_option(sp, help: str = "no progress bars or notes on stderr") -> None:  # noqa: A002 - argparse's name
    """The ``-q/--quiet`` option of a subcommand."""
    sp.add_argument("-q", "--quiet", action="store_true", help=help)


# ---- option checks -----------------------------------------------------------------------

def overrides(sets: list | None) -> dict:
    """``--set KEY.PATH=VALUE`` options as ``{key path: value text}``."""
    out = {}
    for s in sets or []:
        key, eq, value = s.partition("=")
        key = key.strip()
        if not eq or not key:
            raise UsageError(f"--set {s!r} is invalid: accepted is key.path=value (e.g. sim.Ts=1e-4)")
        out[key] = value.strip()
    return out


def check_out_dir(out: str | None) -> Path | None:
    """The ``--out`` directory, checked to be writable (None when not given)."""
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


def check_json_dest(dest: str | None, opt: str = "--json") -> None:
    """``--json FILE|-`` (or another output option ``opt``): a writable file, or standard output
    when it is open."""
    if dest is None or dest == "-":
        if dest == "-" and stdout_closed():
            raise StdoutClosed(f"{opt} -: standard output is closed, so the output would be lost; accepted is "
                               "a file path, or an open standard output")
        return
    if dest == "":
        raise UsageError(f"{opt} '': is an empty path; accepted is a file path or - (standard output)")
    try:
        check_writable_file(Path(dest), opt)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def check_outputs_apart(outputs, inputs=()) -> None:
    """Refuse an output that is an input of the command or another of its outputs
    (:func:`linmotor.files.check_apart`); ``outputs`` and ``inputs`` are (option or what, path) pairs."""
    try:
        check_apart(outputs, inputs)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def scenario_inputs(spec: str, scenario=None) -> list:
    """The files a scenario named ``spec`` was read from, as (what, path) pairs for
    :func:`check_outputs_apart`: the file itself (not a built-in name or standard input), the files
    of its ``extends`` chain and the table of a table reference."""
    from pathlib import Path as _P

    out = []
    try:
        is_file = spec != "-" and _P(spec).is_file()
    except OSError:  # a name too long to be a file
        is_file = False
    if is_file:
        from ..scenarios.extends import chain_files

        out.append(("scenario file", spec))
        out += [("scenario file", base) for base in chain_files(spec)]  # the bases it extends
    ref = getattr(getattr(getattr(scenario, "config", None), "reference", None), "file", None)
    if isinstance(ref, str) and ref:
        out.append(("reference table", ref))
    return out


def check_stems(names: list, scenario: str) -> None:
    """Refuse controller names whose result files would overwrite each other."""
    seen: dict = {}
    for n in names:
        stem = file_stem(scenario, n)
        if stem in seen and seen[stem] != n:
            raise UsageError(f"controller names {seen[stem]!r} and {n!r} of {scenario!r} are invalid together: "
                             f"both are written as {stem}.npz; accepted are names that differ in more than "
                             "case and punctuation")
        seen[stem] = n


# ---- scenarios ---------------------------------------------------------------------------

def refuse_gantry(spec: str, command: str) -> None:
    """UsageError when ``spec`` is a gantry scenario (two or three axes), which ``command`` does not take."""
    from ..gantry.builtin import is_gantry

    if is_gantry(spec):
        raise UsageError(f"scenario = {spec!r} is invalid for {command}: it is a gantry scenario (several axes); "
                         f"accepted is a one-axis scenario (run, show, validate and reproduce gantry take gantry "
                         "scenarios: docs/gantry.md)")


def load_scenario(spec: str, sets, quiet: bool, controllers=None):
    """Load a scenario with ``--set`` overrides (``controllers``: only these of its controllers are
    built and checked); say so when a local file shadows the built-in scenario of the same name."""
    from .. import scenarios

    if spec != "-" and spec in scenarios.builtin_names() and Path(spec).exists():
        info(f"linmotor: note: {spec!r} is the file ./{spec}, not the built-in scenario {spec!r} "
             f"(name the built-in one from another directory, or the file as ./{spec})", quiet)
    return scenarios.load(spec, overrides(sets), controllers=controllers)


# ---- stderr ------------------------------------------------------------------------------

def error(msg) -> None:
    """The one-line error of the command on stderr (whitespace runs made single spaces; a message
    longer than :data:`MAX_ERROR` characters, e.g. one echoing a long table, is cut in the middle)."""
    text = " ".join(str(msg).split())
    if len(text) > MAX_ERROR:
        text = f"{text[:MAX_ERROR - 300]} ... ({len(text) - MAX_ERROR + 100} characters left out) ... {text[-200:]}"
    print(f"linmotor: error: {text}", file=sys.stderr)


#: the longest error line printed [characters]
MAX_ERROR = 1000


def info(msg: str, quiet: bool) -> None:
    """A note on stderr, unless ``--quiet``."""
    if not quiet:
        print(msg, file=sys.stderr)


def show_progress(quiet: bool) -> bool:
    """Whether to draw progress bars: on a terminal, unless ``--quiet``."""
    return not quiet and sys.stderr.isatty()
