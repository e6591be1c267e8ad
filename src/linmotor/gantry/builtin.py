"""The gantry scenarios shipped with the package: their names and descriptions (light: TOML only)."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path


def builtin_dir():
    """The directory (a resource of the package) that holds the built-in gantry scenario files."""
    return resources.files("linmotor.gantry")


def builtin_names() -> list[str]:
    """Names of the gantry scenarios shipped with the package."""
    return sorted(p.name[:-5] for p in builtin_dir().iterdir() if p.name.endswith(".toml"))


def description(name: str) -> str:
    """The ``description`` of a built-in gantry scenario, read without validating it."""
    d = tomllib.loads((builtin_dir() / f"{name}.toml").read_text(encoding="utf-8")).get("description", "")
    return d if isinstance(d, str) else ""


def is_gantry(spec: str) -> bool:
    """Whether ``spec`` names a gantry scenario: a gantry built-in, or a TOML file with ``[[axes]]``."""
    p = Path(spec)
    try:
        exists, is_file = p.exists(), p.is_file()
    except OSError:  # a name the file system cannot hold: not a gantry, the loader says what it is
        return False
    if spec in builtin_names() and not exists:
        return True
    if spec != "-" and is_file and p.suffix == ".toml":
        from ..scenarios.source import MAX_BYTES

        try:
            if p.stat().st_size > MAX_BYTES:
                return False  # the loader says why
            with open(p, "rb") as f:
                return "axes" in tomllib.load(f)
        except (OSError, UnicodeDecodeError, RecursionError, tomllib.TOMLDecodeError):
            return False
    return False
