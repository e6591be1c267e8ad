"""Loading a scenario: a file path or a built-in name to a validated configuration and a
:class:`~linmotor.scenarios.scenario.Scenario` (and a configuration back to TOML text).

:func:`load_config` reads the file (:mod:`.source`), merges it over the scenario its ``extends``
names (:mod:`.extends`), imports its ``plugins`` (:mod:`.plugins`), applies ``key.path=value``
overrides (:mod:`.overrides`) and validates (:mod:`.validation`: unknown keys, wrong types and
out-of-range values are errors naming the file, the key path, the value and what is accepted);
:func:`load` builds the :class:`Scenario` (:mod:`.build`) and checks it as a run would.
"""

from __future__ import annotations

import os
from pathlib import Path

import tomli_w

from .. import validate as V
from ..errors import ScenarioError
from . import schema as S
from .build import at, build_controllers, build_options, build_reference, build_stage, import_plugins
from .extends import FILE_KEYS, anchor_files, read_extended
from .overrides import parse_value, set_key
from .scenario import Scenario
from .validation import check_params, validate

__all__ = ["Scenario", "ScenarioError", "load", "load_config", "to_toml"]


def load_config(spec: str, overrides: dict | None = None,
                plugin_dir: str | None = None) -> tuple[S.ScenarioCfg, str]:
    """Validated configuration of a file or built-in name with ``{key.path: value}`` overrides.

    Override values may be Python values or strings (parsed as TOML values). A top-level
    ``extends = "BASE"`` (a built-in name, or a file path relative to this file) is resolved first:
    the file's tables are deep-merged over BASE's (and BASE's over its own base, up to
    ``extends.MAX_EXTENDS`` files); the overrides then apply to the merged scenario, and only the merged
    result is validated (the schema never sees ``extends``).

    The ``plugins`` are imported first (the components they register are part of the schema): each
    entry beside the file that declares it, or in ``plugin_dir`` (directories joined by
    ``os.pathsep``) when given, then on the Python path.
    """
    data, source, origin, entries = read_extended(spec)
    file = source
    import_plugins(entries, source, plugin_dir)
    if overrides:
        resolved = None
        for path, value in overrides.items():  # each override sees the ones before it
            try:
                resolved = _resolved(data, source, origin, file)
            except ScenarioError:
                if resolved is None:
                    raise
                # incomplete until a later override (plant.flexible.damping before .frequency): the last
                # valid state says which key paths exist, and the end result is validated below
            set_key(data, resolved, path, parse_value(value) if isinstance(value, str) else value, source)
            if tuple(path.split(".")) in FILE_KEYS:  # a file named on the command line: from the working directory
                data = anchor_files(data, os.getcwd())
        source = f"{source} with --set"
        if data.get("plugins") != [e.module for e in entries]:  # --set plugins=[...]: beside the named file
            here = plugin_dir or (str(Path(spec).resolve().parent) if Path(spec).is_file() else os.getcwd())
            import_plugins(data.get("plugins"), source, here)
    cfg = validate(data, source, origin, file)
    check_params(cfg, source, origin, file)
    return cfg, source


def _resolved(data: dict, source: str, origin: dict, file: str) -> dict:
    """``data`` validated, every default filled in, as plain values (what an override is checked
    against); inside :func:`linmotor.shared.using` (a sweep's worker: every case starts from the
    same base) computed once per data, which its ``repr`` identifies (TOML's values and Python's
    scalars, whose repr is exact)."""
    from .. import shared

    def make():
        return validate(data, source, origin, file).model_dump(mode="python")

    if not shared.active():
        return make()
    return shared.get("resolved", (source, repr(data)), make)  # set_key only reads it


def load(spec: str, overrides: dict | None = None, plugin_dir: str | None = None,
         controllers=None) -> Scenario:
    """Load, validate and build a scenario (file path or built-in name).

    ``plugin_dir``: where the scenario's ``plugins`` are looked for first (default: beside the file
    that declares each); a sweep's workers load the base from a copy elsewhere and pass the
    original's (:func:`linmotor.scenarios.extends.resolved`). ``controllers`` (names): build and
    check only those of the scenario's controllers (``linmotor run -c NAME``); the scenario then
    holds just them, in file order.
    """
    cfg, source = load_config(spec, overrides, plugin_dir)
    stage = build_stage(cfg, source)
    with at(source, "duration"):
        V.positive("duration", cfg.duration)
    windows = []
    for i, w in enumerate(cfg.windows):
        if not (0 <= w.t0 < w.t1 <= cfg.duration):
            raise ScenarioError(
                f"{source}: windows[{i}]: ({w.t0!r}, {w.t1!r}) is invalid: accepted is 0 <= t0 < t1 <= duration"
            )
        windows.append(w)
    sc = Scenario(
        name=cfg.name, description=cfg.description, paper=cfg.paper, stage=stage,
        reference=build_reference(cfg.reference, source),
        controllers=build_controllers(cfg, source, controllers),
        duration=cfg.duration, options=build_options(cfg, source), windows=tuple(windows), config=cfg,
    )
    sc.check(source=source)  # whatever a run would reject before its first sample
    return sc


def to_toml(cfg: S.ScenarioCfg) -> str:
    """The resolved configuration (defaults filled in) as TOML text (``load`` reads it back)."""
    from ..control import registry

    d = cfg.model_dump(mode="python", exclude_none=True)
    if not d.get("plugins"):
        d.pop("plugins", None)
    for c in d.get("controllers", []):  # every parameter, the preset's values resolved
        params = dict(c.get("params") or {})
        params.setdefault("name", c["name"])
        try:
            full = registry.parameters(registry.make(c.get("preset") or c["name"], **params))
        except ValueError:
            full = {k: v for k, v in params.items() if k != "name"}  # load() reports the error
        c["preset"] = c.get("preset") or c["name"]
        c["params"] = full
        if not c["params"]:
            c.pop("params")
    if not d.get("windows"):
        d.pop("windows", None)
    head = (f"# Scenario {cfg.name!r}, resolved (every default filled in; keys whose default is none, such as\n"
            "# encoder.velocity_cutoff, plant.flexible or plant.amplifier, are left out: set them in the file or\n"
            "# with --set, see docs/scenarios.md).\n"
            "# Edit it and check it with `linmotor validate FILE`; run it with `linmotor run FILE`.\n"
            "# The layout of every key: docs/scenarios.md\n")
    return head + tomli_w.dumps(d)
