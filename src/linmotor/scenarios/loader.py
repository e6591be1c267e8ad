"""Scenarios: a stage, a reference, controllers, a duration, described in one TOML file.

The built-in scenarios ship as TOML files in this package (``linmotor list`` names them).
:func:`load` reads a file path or a built-in name, merges it over the scenario its ``extends``
names (if any), applies ``key.path=value`` overrides, validates (unknown keys, wrong types and out-of-range values are errors naming the file,
the key path, the value and what is accepted) and builds a :class:`Scenario`.
"""

from __future__ import annotations

import copy
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

import tomli_w
from pydantic import ValidationError

from ..sim import Result, SimOptions, check, simulate
from ..plant.stage import Stage
from . import schema as S
from .builtin import builtin_dir, builtin_names
from .build import (ScenarioError, build_controllers, build_options, build_reference, build_stage,
                    import_plugins)

__all__ = ["Scenario", "ScenarioError", "builtin_names", "load", "load_config", "plugin_dirs", "resolved_text",
           "to_toml"]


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
        from ..sim.checks import check_reference, check_timing

        with at(src, "duration and sim"):
            n = check_timing(self.stage, d, self.options)
        with at(src, "reference"):
            check_reference(self.stage, self.reference, n, self.options)
        for i, w in enumerate(self.windows):
            if w.t1 > d:
                raise ScenarioError(f"{src}: windows[{i}] ({w.name}): t1 = {w.t1!r} s is invalid for a run of "
                                    f"{d!r} s: accepted is a window that ends within the run")
        with at(src, "encoder"):
            self.stage.encoder.check(self.options.Ts)
        for i, c in enumerate(self.controllers):
            with at(src, f"controllers[{i}] ({c.name})"):
                check(self.stage, c, self.reference, d, self.options, check_grid=False)  # checked above

    def run(self, controller: str, duration: float | None = None, *, title: str | None = None) -> Result:
        """Simulate one of the scenario's controllers (raises SimulationDiverged on divergence).

        The result carries the scenario's name, its windows (after the reference's own) and
        ``title`` (by default ``"<scenario>: <controller>"``).
        """
        c = self.controller(controller)
        return simulate(self.stage, c, self.reference, duration or self.duration, self.options,
                        scenario=self.name, title=f"{self.name}: {c.name}" if title is None else title,
                        windows=[(w.name, w.t0, w.t1) for w in self.windows])




def _parse(text: str, source: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: is nested too deeply to be a scenario (arrays or tables inside "
                            "each other thousands of levels deep)") from None


def _read_text(spec: str) -> tuple[str, str, str, str]:
    """(text, source label, directory a relative ``extends`` is read from, identity) of a file
    path, ``-`` (standard input) or a built-in name. The identity tells two spellings of one
    file apart from two files (a cycle of ``extends`` is found by it)."""
    p = Path(spec)
    if spec == "-":
        import sys

        if sys.stdin is None:
            raise ScenarioError("-: standard input is closed; accepted is a scenario on standard input")
        text, source = sys.stdin.read(64 * 1024**2 + 1), "<stdin>"
        if len(text) > 64 * 1024**2:
            raise ScenarioError("<stdin>: is more than 64 MB; accepted is a TOML scenario file of at most 64 MB")
        return text, source, "", "<stdin>"
    if spec == "" or p.suffix == ".toml" or p.exists() or p.is_symlink() or "/" in spec or "\\" in spec:
        from ..files import read_text

        try:
            text = read_text(spec, "a TOML scenario file", 64 * 1024**2)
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


#: the longest chain of ``extends`` a scenario may have (a extends b extends c ...: 8 links)
MAX_EXTENDS = 8


def _is_path(ref: str) -> bool:
    """An ``extends`` value names a file (relative to the extending file) or a built-in scenario."""
    return ref.endswith(".toml") or "/" in ref or "\\" in ref


def _retyped(base, over) -> bool:
    """Whether a table of the extending file names another ``type`` than the base's table."""
    return "type" in base and "type" in over and base["type"] != over["type"]


def _merge(base: dict, over: dict, origin: dict | None = None, source: str | None = None,
           prefix: tuple = ()) -> dict:
    """``over`` deep-merged over ``base``: tables merge key by key; a list or a scalar replaces, and so
    does a table whose ``type`` differs from the base's (``[reference] type = "ramp"`` over a sinusoid:
    none of the sinusoid's keys stay). ``origin`` ({key path: file}) is updated: ``source`` set what
    ``over`` holds, the base's keys it replaced are forgotten."""
    out = dict(base)
    for k, v in over.items():
        path = prefix + (k,)
        old = out.get(k)
        if isinstance(v, dict) and isinstance(old, dict) and not _retyped(old, v):
            if origin is not None:
                origin[path] = source
            out[k] = _merge(old, v, origin, source, path)
            continue
        if origin is not None:
            for key in [key for key in origin if key[: len(path)] == path]:
                del origin[key]
            _origins({k: v}, source, origin, prefix)
        out[k] = v
    return out


def _origins(data: dict, source: str, out: dict, prefix: tuple = ()) -> None:
    """Record ``source`` as the file that set each key path (tables and values) of ``data``."""
    for k, v in data.items():
        out[prefix + (k,)] = source
        if isinstance(v, dict):
            _origins(v, source, out, prefix + (k,))


@dataclass(frozen=True)
class Plugin:
    """A ``plugins`` entry: the module, the file that declared it and the directory it is looked for
    in first (that file's)."""

    module: str
    declared_in: str
    directory: str


def _plugins(files: list) -> tuple[list, list, list[Plugin]] | None:
    """The ``plugins`` lists of an ``extends`` chain (``files``: (data, source, directory), the base
    first) concatenated, each module once; the file that declared each; and the entries to import
    (none when an entry is not a string). None when a list is not a list (the validation reports
    either)."""
    names, declared, entries = [], [], []
    for data, source, here in files:
        lst = data.get("plugins", [])
        if not isinstance(lst, list):
            return None
        for m in lst:
            if m in names:
                continue
            names.append(m)
            declared.append(source)
            entries.append(Plugin(m, source, here))
    if not all(isinstance(m, str) for m in names):
        entries = []  # a malformed list: nothing is imported
    return names, declared, entries


def _extended(text: str, source: str, here: str, ident: str) -> tuple[dict, str, dict, list]:
    """The TOML data of a scenario's ``text`` (as :func:`_read_text` gives it) with its ``extends``
    chain merged in (no ``extends`` key left), its source label, {key path: source label of the
    file that set it} and its ``plugins`` entries (:class:`Plugin`, the base's first).

    A base need not be a valid scenario on its own (it may hold only a plant, say): only the
    merged result is validated, like a file without ``extends``. The ``plugins`` lists of the chain
    are concatenated (each module once), each entry looked for beside the file that declares it.
    """
    data = _parse(text, source)
    layers = []                       # (data without extends, source, directory), the file named first
    seen = [(ident, source)]
    while "extends" in data:
        data = dict(data)
        ref = data.pop("extends")
        layers.append((data, source, here))
        if not isinstance(ref, str) or not ref.strip():
            raise ScenarioError(f"{source}: extends = {ref!r} is invalid: accepted is the name of a built-in "
                                "scenario or a TOML file path relative to this file (a string)")
        if len(layers) > MAX_EXTENDS:
            chain = " -> ".join(s for _, s in seen)
            raise ScenarioError(f"{source}: extends = {ref!r} is invalid: the chain {chain} -> ... is longer than "
                                f"{MAX_EXTENDS} files; accepted is a chain of at most {MAX_EXTENDS} extends")
        if _is_path(ref):
            base_spec = os.path.join(here, ref)  # as the extending file was named: labels stay relative
        else:
            if not (builtin_dir() / f"{ref}.toml").is_file():
                raise ScenarioError(f"{source}: extends = {ref!r} is invalid: accepted is a built-in scenario ("
                                    + ", ".join(builtin_names()) + ") or a TOML file path relative to this file "
                                    "(ending in .toml or containing '/')")
            base_spec = ref
        try:
            text, base_source, base_here, base_ident = _read_text(base_spec)
        except ScenarioError as exc:
            raise ScenarioError(f"{source}: extends = {ref!r} is invalid: {exc}") from None
        if any(i == base_ident for i, _ in seen):
            chain = " -> ".join([s for _, s in seen] + [base_source])
            raise ScenarioError(f"{source}: extends = {ref!r} is invalid: it makes a cycle ({chain}); accepted is "
                                "a chain that ends in a scenario without extends")
        seen.append((base_ident, base_source))
        source, here = base_source, base_here
        data = _parse(text, source)
    merged, origin = data, {}
    _origins(data, source, origin)
    files = [(data, source, here)] + layers[::-1]  # the base first
    for layer, src, _ in files[1:]:
        merged = _merge(merged, layer, origin, src)
    plugins = _plugins([(d, src, str(Path(h or ".").resolve())) for d, src, h in files])
    entries = []
    if plugins is not None:
        names, declared, entries = plugins
        if len(files) > 1 and any("plugins" in d for d, _, _ in files):
            merged["plugins"] = names
            for i, src in enumerate(declared):  # each entry's file, for the messages
                origin[("plugins", i)] = src
    return merged, (layers[0][1] if layers else source), origin, entries


def _from_base(origin: dict, loc, source: str) -> str:
    """`` (set in BASE, which SOURCE extends)`` when the key path of a pydantic error was set by a base."""
    path = []
    for x in _file_keys(loc):
        if not isinstance(x, str) and tuple(path + [x]) not in origin:
            break  # a list entry: the file that set the list
        path.append(x)
    while path:
        src = origin.get(tuple(path))
        if src is not None:
            return "" if src == source else f" (set in {src}, which {source} extends)"
        path.pop()
    return ""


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


def _file_keys(loc) -> list:
    """A pydantic error location without the unions' tags (reference.sinusoid.omega: the tag
    ``sinusoid`` is no key of the file)."""
    tags = S.union_tags()
    return [x for x in loc if not (isinstance(x, str) and x in tags)]


def _loc(loc) -> str:
    """A pydantic error location as a key path: plant.forces[0].fc."""
    out = ""
    for x in _file_keys(loc):
        out += f"[{x}]" if isinstance(x, int) else (f".{x}" if out else str(x))
    return out or "(top level)"


def _validate(data: dict, source: str, origin: dict | None = None, file: str | None = None) -> S.ScenarioCfg:
    """``origin`` ({key path: file}) and ``file`` (the file named first) say which file of an
    ``extends`` chain set a bad key."""
    try:
        return S.ScenarioCfg.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = _loc(err["loc"]) + (_from_base(origin, err["loc"], file) if origin else "")
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key (check the spelling; see `linmotor show` for the accepted keys)"
        got = err.get("input")
        what = "" if err["type"] == "missing" else f"; got {got!r}"
        if err["type"] == "missing":
            msg = "required key is missing"
        if err["type"] == "string_pattern_mismatch" and err["loc"][:1] == ("plugins",):
            msg = ("is not a module name; accepted is a module name such as my_law or lab.controllers "
                   "(the file my_law.py beside the scenario, not a path)")
        rest = exc.errors()[1:]
        more = ""
        if rest:
            shown = ", ".join(_loc(e["loc"]) for e in rest[:3])
            more = f" (and {len(rest)} more: {shown}{', ...' if len(rest) > 3 else ''})"
        raise ScenarioError(f"{source}: {loc}: {msg}{what}{more}") from None


def _check_params(cfg: S.ScenarioCfg, source: str, origin: dict | None, file: str | None) -> None:
    """A controller is named by its entry's ``name``: ``params.name`` would rename it behind the check
    that the names are distinct."""
    for i, c in enumerate(cfg.controllers):
        if "name" in c.params:
            note = _from_base(origin, ("controllers", i, "params", "name"), file) if origin else ""
            raise ScenarioError(f"{source}: controllers[{i}].params.name{note}: {c.params['name']!r} is invalid: "
                                f"the entry's name ({c.name!r}) names the controller; accepted is the preset's "
                                "parameters without name (set the entry's name instead)")


def load_config(spec: str, overrides: dict | None = None,
                plugin_dir: str | None = None) -> tuple[S.ScenarioCfg, str]:
    """Validated configuration of a file or built-in name with ``{key.path: value}`` overrides.

    Override values may be Python values or strings (parsed as TOML values). A top-level
    ``extends = "BASE"`` (a built-in name, or a file path relative to this file) is resolved first:
    the file's tables are deep-merged over BASE's (and BASE's over its own base, up to
    ``MAX_EXTENDS`` files); the overrides then apply to the merged scenario, and only the merged
    result is validated (the schema never sees ``extends``).

    The ``plugins`` are imported first (the components they register are part of the schema): each
    entry beside the file that declares it, or in ``plugin_dir`` (directories joined by
    ``os.pathsep``) when given, then on the Python path.
    """
    data, source, origin, entries = _extended(*_read_text(spec))
    file = source
    import_plugins(entries, source, plugin_dir)
    if overrides:
        for path, value in overrides.items():  # each override sees the ones before it
            resolved = _validate(data, source, origin, file).model_dump(mode="python")
            _set(data, resolved, path, _parse_value(value) if isinstance(value, str) else value, source)
        source = f"{source} with --set"
        if data.get("plugins") != [e.module for e in entries]:  # --set plugins=[...]: beside the named file
            here = plugin_dir or (str(Path(spec).resolve().parent) if Path(spec).is_file() else os.getcwd())
            import_plugins(data.get("plugins"), source, here)
    cfg = _validate(data, source, origin, file)
    _check_params(cfg, source, origin, file)
    return cfg, source


def resolved_text(spec: str) -> str:
    """The TOML text of a scenario, self-contained: the file's own text when it has no ``extends``,
    otherwise its merged data (readable anywhere, e.g. by a sweep's workers on other machines; they
    find its ``plugins`` in the directories :func:`plugin_dirs` names)."""
    read = _read_text(spec)
    if "extends" not in _parse(read[0], read[1]):
        return read[0]
    return tomli_w.dumps(_extended(*read)[0])


def plugin_dirs(spec: str) -> str | None:
    """The directories the ``plugins`` of a scenario and its bases are looked for in (joined by
    ``os.pathsep``, the named file's first): the ``plugin_dir`` of a copy of :func:`resolved_text`
    loaded elsewhere. None for a built-in scenario without plugins."""
    read = _read_text(spec)
    entries = _extended(*read)[3]
    dirs = [str(Path(read[2] or ".").resolve())] if Path(spec).is_file() else []
    for e in reversed(entries):
        if e.directory not in dirs:
            dirs.append(e.directory)
    return os.pathsep.join(dirs) if dirs else None


def load(spec: str, overrides: dict | None = None, plugin_dir: str | None = None) -> Scenario:
    """Load, validate and build a scenario (file path or built-in name).

    ``plugin_dir``: where the scenario's ``plugins`` are looked for first (default: beside the file
    that declares each); a sweep's workers load the base from a copy elsewhere and pass the
    original's (:func:`plugin_dirs`).
    """
    cfg, source = load_config(spec, overrides, plugin_dir)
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
