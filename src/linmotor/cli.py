"""The ``linmotor`` command: the parser's root, signal handling, and the mapping of exceptions to
exit codes. The subcommands (list, show, validate, run, reproduce, analyze, identify, experiment,
sweep, tune) are modules of :mod:`linmotor.commands`.

Exit codes: 0 on success, 1 when a run fails (e.g. diverges), 2 for bad input (a missing or
invalid file, an unknown name, a bad option). Errors are one line on stderr, without a
traceback. Progress bars go to stderr (only when it is a terminal; ``--quiet`` silences
them), so that ``--json -`` leaves clean JSON on stdout. See docs/cli.md.
"""

from __future__ import annotations

import argparse
import os
import sys

from . import commands
from .commands.common import UsageError, error
from .errors import RunFailed, ScenarioError


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (and exit code 2); a negative number in e-notation
    (``--start -5e-3``) is a value, not an option."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        import re

        self._negative_number_matcher = re.compile(r"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$")

    def error(self, message):
        raise UsageError(f"{message} (see `{self.prog} --help`)")


def build_parser(argv: list | None = None) -> argparse.ArgumentParser:
    """The ``linmotor`` parser: the root options, then the subcommands of linmotor.commands (only
    the one ``argv`` names, when it names one: see :mod:`linmotor.commands`); ``parser.commands``
    lists every subcommand's name in help order."""
    p = _Parser(prog="linmotor", description="Linear-motor stages under digital controllers: "
                "scenarios, runs and the reproduction of the DCARC and PADOB papers.")
    p.add_argument("--version", action=_Version, nargs=0, help="print the version and exit")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    args = [str(a) for a in argv or ()]
    first = next((a for a in args if not a.startswith("-")), None)
    if first is not None and {"-h", "--help"} & set(args[:args.index(first)]):
        first = None  # the root's help lists every subcommand
    commands.register_all(sub, first)
    p.commands = commands.names()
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

    for sig, handler in ((signal.SIGTERM, _on_signal), (signal.SIGHUP, _on_signal),
                         (signal.SIGINT, signal.default_int_handler)):
        try:
            signal.signal(sig, handler)
        except (ValueError, OSError):  # not the main thread
            pass
    try:
        for name in ("stdout", "stderr"):  # a closed stream (>&-) becomes /dev/null rather than None
            if getattr(sys, name) is None:
                stream = open(os.devnull, "w")  # noqa: SIM115 - lives as long as the process
                stream.linmotor_closed = True  # an output asked of it is refused (linmotor.files.stdout_closed)
                setattr(sys, name, stream)
        _streams()
        argv = sys.argv[1:] if argv is None else list(argv)
        parser = build_parser(argv)
        args = parser.parse_args(argv)
        if not getattr(args, "command", None):
            raise UsageError("a command is missing: accepted are " + ", ".join(parser.commands)
                             + " (see `linmotor --help`)")
        code = int(args.func(args) or 0)
        sys.stdout.flush()
        return code
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if isinstance(exc.code, int) else 0
    except (UsageError, ScenarioError) as exc:
        error(exc)
        return 2
    except RunFailed as exc:
        error(exc)
        return 1
    except KeyboardInterrupt:
        error("interrupted; nothing half-written was left")
        return 130
    except Terminated as exc:
        error(f"terminated by signal {exc.args[0]}; nothing half-written was left")
        return 128 + int(exc.args[0])
    except BrokenPipeError:
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the interpreter's flush
        except OSError:
            pass
        return 0
    except RecursionError:
        error("the input is nested too deeply (arrays or tables inside each other thousands of levels deep)")
        return 2
    except OSError as exc:  # the environment failed: a full disk, a file that cannot be written
        import errno

        if exc.errno == errno.ENAMETOOLONG:  # a path given on the command line or in a file: bad input
            name = str(exc.filename or "")
            error(f"{name[:60]}{'...' if len(name) > 60 else ''}: the path is too long for the file system "
                  f"({len(os.fsencode(name))} bytes): accepted are names of at most 255 bytes")
            return 2
        where = f" {exc.filename}" if getattr(exc, "filename", None) else " standard output"
        error(f"cannot write{where}: {exc.strerror or exc}")
        _quiet_exit()
        return 1
    except MemoryError:
        error("out of memory: shorten the run (duration) or raise the sample period (sim.Ts)")
        return 1
    except Exception as exc:  # noqa: BLE001 - last resort: one line, never a traceback
        cause = _interrupt_in(exc)  # Ctrl-C inside e.g. a class's __set_name__ comes wrapped in a RuntimeError
        if isinstance(cause, KeyboardInterrupt):
            error("interrupted; nothing half-written was left")
            return 130
        if isinstance(cause, Terminated):
            error(f"terminated by signal {cause.args[0]}; nothing half-written was left")
            return 128 + int(cause.args[0])
        error(f"unexpected error {type(exc).__name__}: {exc} (please report this, with the command line)")
        return 1


def _interrupt_in(exc: BaseException):
    """The KeyboardInterrupt or Terminated among the causes of ``exc``, or None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, (KeyboardInterrupt, Terminated)):
            return exc
        exc = exc.__cause__ or exc.__context__
    return None


def _quiet_exit() -> None:
    """Make the interpreter's final flush of a failing stdout silent (e.g. a full disk)."""
    try:
        sys.stdout.flush()
    except OSError:
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        except OSError:
            pass


def _entry() -> None:  # pragma: no cover - the console script calls main() via sys.exit
    sys.exit(main())


if __name__ == "__main__":
    sys.exit(main())
