"""The scenarios shipped with the package: their names and descriptions (light: TOML only)."""

from __future__ import annotations

import tomllib
from importlib import resources


def builtin_dir():
    """The directory (a resource of the package) that holds the built-in scenario files."""
    return resources.files("linmotor.scenarios")


def builtin_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    return sorted(p.name[:-5] for p in builtin_dir().iterdir() if p.name.endswith(".toml"))


def description(name: str) -> str:
    """The ``description`` of a built-in scenario, read without validating it (``linmotor list``)."""
    text = (builtin_dir() / f"{name}.toml").read_text(encoding="utf-8")
    desc = tomllib.loads(text).get("description", "")
    return desc if isinstance(desc, str) else ""
