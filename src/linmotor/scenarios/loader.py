"""Scenarios: a stage, a reference, controllers, a duration, described in one TOML file.

The built-in scenarios ship as TOML files in this package (``linmotor list`` names them).
:func:`load` reads a file path or a built-in name, applies ``key.path=value`` overrides,
validates (unknown keys, wrong types and out-of-range values are errors naming the file,
the key path, the value and what is accepted) and builds a :class:`Scenario`.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass
from pathlib import Path

import tomli_w
from pydantic import ValidationError

from ..sim import Result, SimOptions, check, simulate
from ..plant.stage import Stage
from . import schema as S
from .builtin import _builtin_dir, builtin_names
from .build import (ScenarioError, build_controllers, build_options, build_reference, build_stage, import_plugins,
                    load_plugins)

__all__ = ["Scenario", "ScenarioError", "builtin_names", "load", "load_config", "to_toml"]


@dataclass(frozen=True)
class Scenario:
    """A runnable scenario (built from a validated configuration)."""

    name: str
    description: str
    paper: str | None
    stage: Stage
    reference: object
    controllers: tuple
    duration: float
    options: SimOptions
    windows: tuple
    config: S.ScenarioCfg

    def controller(self, name: str):
        for c in self.controllers:
            if c.name == name:
                return c
        raise ScenarioError(
            f"controller = {name!r} is invalid for scenario {self.name!r}: accepted is one of "
            + ", ".join(c.name for c in self.controllers)
        )

    def check(self, duration: float | None = None, source: str | None = None) -> None:
        """Raise the ScenarioError (file, key path, value, what is accepted) that running any of
        the controllers for ``duration`` would raise before its first sample; runs nothing."""
        from .build import at

        src = source or self.name
        d = self.duration if duration is None else duration
        from ..sim.engine import check_timing

        with at(src, "duration and sim"):
            check_timing(self.stage, d, self.options)
        for i, w in enumerate(self.windows):
            if w.t1 > d:
                raise ScenarioError(f"{src}: windows[{i}] ({w.name}): t1 = {w.t1!r} s is invalid for a run of "
                                    f"{d!r} s: accepted is a window that ends within the run")
        with at(src, "encoder"):
            self.stage.encoder.check(self.options.Ts)
        for i, c in enumerate(self.controllers):
            with at(src, f"controllers[{i}] ({c.name})"):
                check(self.stage, c, self.reference, d, self.options)

    def run(self, controller: str, duration: float | None = None) -> Result:
        """Simulate one of the scenario's controllers (raises SimulationDiverged on divergence)."""
        c = self.controller(controller)
        res = simulate(self.stage, c, self.reference, duration or self.duration, self.options)
        res.meta["scenario"] = self.name
        res.meta["title"] = f"{self.name}: {c.name}"
        for w in self.windows:
            res.windows.setdefault(w.name, []).append((w.t0, w.t1))
        return res




def _read(spec: str) -> tuple[dict, str]:
    """TOML data and a source label for a file path, ``-`` (standard input) or a built-in name."""
    p = Path(spec)
    if spec == "-":
        import sys

        if sys.stdin is None:
            raise ScenarioError("-: standard input is closed; accepted is a scenario on standard input")
        text, source = sys.stdin.read(64 * 1024**2 + 1), "<stdin>"
        if len(text) > 64 * 1024**2:
            raise ScenarioError("<stdin>: is more than 64 MB; accepted is a TOML scenario file of at most 64 MB")
    elif spec == "" or p.suffix == ".toml" or p.exists() or p.is_symlink() or "/" in spec or "\\" in spec:
        from ..files import read_text

        try:
            text, source = read_text(spec, "a TOML scenario file", 64 * 1024**2), str(p)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
    else:
        f = _builtin_dir() / f"{spec}.toml"
        if not f.is_file():
            raise ScenarioError(
                f"scenario = {spec!r} is invalid: accepted is a TOML file path or a built-in scenario ("
                + ", ".join(builtin_names()) + ")"
            )
        text, source = f.read_text(encoding="utf-8"), f"{spec} (built-in)"
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: is nested too deeply to be a scenario (arrays or tables inside "
                            "each other thousands of levels deep)") from None


def _parse_value(text: str):
    """A --set value as TOML (1e-3, true, "abc", [1, 2]); bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _set(data: dict, resolved: dict, path: str, value, source: str):
    keys = path.split(".")
    node, rnode = data, resolved
    for i, k in enumerate(keys):
        where = ".".join(keys[: i + 1])
        idx = None
        if k.endswith("]") and "[" in k:
            k, _, rest = k.partition("[")
            try:
                idx = int(rest[:-1])
            except ValueError:
                idx = rest[:-1].strip("'\"")  # a list entry by name: controllers[PID]
            if k == "":
                raise ScenarioError(f"--set {path}: {where} is not a key path (a key is missing before '[')")
        if idx is None and i == len(keys) - 1 and i > 0 and keys[i - 1] == "params" and isinstance(node, dict):
            node[k] = value  # a controller parameter: any name (the controller checks it)
            return
        if not isinstance(rnode, dict) or k not in rnode:
            known = ", ".join(sorted(rnode)) if isinstance(rnode, dict) else "none"
            raise ScenarioError(f"--set {path}: {where} does not exist in {source} (keys there: {known})")
        last = i == len(keys) - 1
        if isinstance(idx, str):
            names = [e.get("name") for e in rnode[k]] if isinstance(rnode[k], list) else []
            names = [n for n in names if isinstance(n, str)]
            if idx not in names:
                raise ScenarioError(
                    f"--set {path}: {where} does not exist in {source} (accepted is an integer index"
                    + (" or one of the names " + ", ".join(names) if names else "") + ")")
            idx = names.index(idx)
        if idx is not None:
            if not isinstance(rnode[k], list) or not 0 <= idx < len(rnode[k]):
                n = len(rnode[k]) if isinstance(rnode[k], list) else 0
                raise ScenarioError(f"--set {path}: {where} does not exist in {source} ({k} has {n} entries: "
                                    f"accepted is an index from 0 to {n - 1}" + (" or a name" if k == "controllers"
                                                                               else "") + ")")
            if k not in node:
                node[k] = copy.deepcopy(rnode[k])
            if last:
                node[k][idx] = value
                return
            node, rnode = node[k][idx], rnode[k][idx]
            continue
        if last:
            node[k] = value
            return
        if k not in node or not isinstance(node[k], (dict, list)):
            node[k] = copy.deepcopy(rnode[k])
        node, rnode = node[k], rnode[k]


def _loc(loc) -> str:
    """A pydantic error location as a key path: plant.forces[0].fc."""
    out = ""
    tags = S.union_tags()
    for x in loc:
        if isinstance(x, str) and x in tags:
            continue
        out += f"[{x}]" if isinstance(x, int) else (f".{x}" if out else str(x))
    return out or "(top level)"


def _validate(data: dict, source: str) -> S.ScenarioCfg:
    try:
        return S.ScenarioCfg.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = _loc(err["loc"])
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key (check the spelling; see `linmotor show` for the accepted keys)"
        got = err.get("input")
        what = "" if err["type"] == "missing" else f"; got {got!r}"
        if err["type"] == "missing":
            msg = "required key is missing"
        rest = exc.errors()[1:]
        more = ""
        if rest:
            shown = ", ".join(_loc(e["loc"]) for e in rest[:3])
            more = f" (and {len(rest)} more: {shown}{', ...' if len(rest) > 3 else ''})"
        raise ScenarioError(f"{source}: {loc}: {msg}{what}{more}") from None


def load_config(spec: str, overrides: dict | None = None) -> tuple[S.ScenarioCfg, str]:
    """Validated configuration of a file or built-in name with ``{key.path: value}`` overrides.

    Override values may be Python values or strings (parsed as TOML values).
    """
    data, source = _read(spec)
    # the plugins first: the components they register are part of the schema
    here = str(Path(spec).resolve().parent) if spec != "-" and Path(spec).is_file() else None
    import_plugins(data.get("plugins"), source, here)
    if overrides:
        for path, value in overrides.items():  # each override sees the ones before it
            resolved = _validate(data, source).model_dump(mode="python")
            _set(data, resolved, path, _parse_value(value) if isinstance(value, str) else value, source)
        source = f"{source} with --set"
    return _validate(data, source), source


def load(spec: str, overrides: dict | None = None) -> Scenario:
    """Load, validate and build a scenario (file path or built-in name)."""
    cfg, source = load_config(spec, overrides)
    here = str(Path(spec).resolve().parent) if spec != "-" and Path(spec).is_file() else None
    load_plugins(cfg, source, here)
    with_pos = f"{source}"
    stage = build_stage(cfg, with_pos)
    from .build import at

    with at(source, "duration"):
        from .. import validate

        validate.positive("duration", cfg.duration)
    windows = []
    for i, w in enumerate(cfg.windows):
        if not (0 <= w.t0 < w.t1 <= cfg.duration):
            raise ScenarioError(
                f"{source}: windows[{i}]: ({w.t0!r}, {w.t1!r}) is invalid: accepted is 0 <= t0 < t1 <= duration"
            )
        windows.append(w)
    sc = Scenario(
        name=cfg.name, description=cfg.description, paper=cfg.paper, stage=stage,
        reference=build_reference(cfg.reference, source), controllers=build_controllers(cfg, source),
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
