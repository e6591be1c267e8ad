"""A scenario's text: read from a file path, standard input (``-``) or a built-in name, and parsed
as TOML (each failure a ScenarioError naming the source)."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

from ..errors import ScenarioError
from .builtin import builtin_dir, builtin_names

#: the largest scenario text read [bytes]
MAX_BYTES = 64 * 1024**2


#: the most keys and tables a scenario or sweep file may have: the full example of
#: docs/scenarios.md has about a hundred; beyond, the file is refused before it is parsed, so the
#: work spent on a file stays bounded (the arrays of a measured table are values, not keys)
MAX_KEYS = 10_000

_KEY_LINE = None


def check_keys(text: str, source: str, what: str = "a scenario") -> None:
    """ScenarioError when ``text`` has more than :data:`MAX_KEYS` lines that open a table or set a key."""
    global _KEY_LINE
    import re

    if _KEY_LINE is None:
        _KEY_LINE = re.compile(r"^[ \t]*(?:\[|[A-Za-z0-9_\-\"'.]+[ \t]*=)", re.MULTILINE)
    n = 0
    for n, _ in enumerate(_KEY_LINE.finditer(text), 1):
        if n > MAX_KEYS:
            raise ScenarioError(f"{source}: has more than {MAX_KEYS} keys and tables: accepted is {what} of at most "
                                f"{MAX_KEYS} (check that it is the file you meant)")


def parse(text: str, source: str) -> dict:
    """The TOML data of a scenario's ``text`` (``source`` labels it in the message of an error)."""
    check_keys(text, source)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: is nested too deeply to be a scenario (arrays or tables inside "
                            "each other thousands of levels deep)") from None


def read_spec(spec: str) -> tuple[str, str, str, str]:
    """(text, source label, directory a relative ``extends`` is read from, identity) of a file
    path, ``-`` (standard input) or a built-in name. The identity tells two spellings of one
    file apart from two files (a cycle of ``extends`` is found by it)."""
    p = Path(spec)
    if len(os.fsencode(spec)) > 4096 or any(len(os.fsencode(part)) > 255 for part in p.parts):
        raise ScenarioError(f"scenario = {spec[:40]!r}... ({len(spec)} characters) is invalid: accepted is a built-in "
                            "name or a file path whose names are at most 255 bytes each")
    if spec == "-":
        import sys

        if sys.stdin is None:
            raise ScenarioError("-: standard input is closed; accepted is a scenario on standard input")
        text, source = sys.stdin.read(MAX_BYTES + 1), "<stdin>"
        if len(text) > MAX_BYTES:
            raise ScenarioError("<stdin>: is more than 64 MB; accepted is a TOML scenario file of at most 64 MB")
        return text, source, "", "<stdin>"
    if spec == "" or p.suffix == ".toml" or p.exists() or p.is_symlink() or "/" in spec or "\\" in spec:
        from ..files import read_text

        try:
            text = read_text(spec, "a TOML scenario file", MAX_BYTES)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        return text, str(p), os.path.dirname(spec), f"file:{p.resolve()}"
    f = builtin_dir() / f"{spec}.toml"
    if not f.is_file():
        raise ScenarioError(
            f"scenario = {spec!r} is invalid: accepted is a TOML file path or a built-in scenario ("
            + ", ".join(builtin_names()) + ")"
        )
    here = Path(str(builtin_dir()))
    return f.read_text(encoding="utf-8"), f"{spec} (built-in)", str(here), f"file:{(here / f'{spec}.toml').resolve()}"
