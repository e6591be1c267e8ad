"""Scenarios: a stage, a reference, controllers, a duration, described in one TOML file.

The built-in scenarios ship as TOML files in this package (``linmotor list`` names them).
:func:`load` (in :mod:`linmotor.scenarios.loader`) reads a file path or a built-in name, merges
it over the scenario its ``extends`` names (if any), applies ``key.path=value`` overrides,
validates (unknown keys, wrong types and out-of-range values are errors naming the file, the key
path, the value and what is accepted) and builds a :class:`Scenario`. The names are loaded on
first use, so that importing this package (e.g. for :mod:`linmotor.scenarios.builtin`) stays light.

Modules, one step each: ``source`` (a file, standard input or a built-in name read and parsed),
``extends`` (a chain of bases merged; a scenario made self-contained), ``plugins`` (the chain's
``plugins`` entries), ``overrides`` (``--set``), ``schema`` and ``validation`` (the tables and the
one-line errors), ``build`` (objects from a validated configuration), ``scenario`` (the runnable
:class:`Scenario`), ``loader`` (:func:`load_config`, :func:`load`, :func:`to_toml`).
"""

from __future__ import annotations

__all__ = ["Scenario", "ScenarioError", "builtin_names", "load", "load_config", "to_toml"]


def __getattr__(name: str):
    if name == "builtin_names":
        from .builtin import builtin_names

        return builtin_names
    if name == "ScenarioError":
        from ..errors import ScenarioError

        return ScenarioError
    if name == "Scenario":
        from .scenario import Scenario

        return Scenario
    if name in ("load", "load_config", "to_toml"):
        from . import loader

        return getattr(loader, name)
    raise AttributeError(f"module 'linmotor.scenarios' has no attribute {name!r}")
