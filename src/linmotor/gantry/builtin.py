"""The gantry scenarios shipped with the package: their names and descriptions (light: TOML only)."""

from __future__ import annotations

import tomllib
from importlib import resources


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
