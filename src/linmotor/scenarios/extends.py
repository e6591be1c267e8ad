"""``extends``: a scenario written as changes to another (a built-in name or a file path relative
to the extending file), up to :data:`MAX_EXTENDS` files deep.

:func:`extend` merges a file's chain of bases into one scenario's data and records which file set
each key (for the messages of the validation) and the ``plugins`` entries of the chain;
:func:`resolved` gives that scenario as text readable anywhere (a sweep's workers, possibly on other
machines) with the directories its plugins are found in.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import NamedTuple

from ..errors import ScenarioError
from .builtin import builtin_dir, builtin_names
from .plugins import Plugin, chain_plugins
from .source import parse, read_spec

#: the longest chain of ``extends`` a scenario may have (a extends b extends c ...: 8 links)
MAX_EXTENDS = 8
#: the keys that name a file, a path relative to the scenario file that sets them (made absolute
#: when the file is read, so a base's table is found beside the base, and a sweep's workers find it)
FILE_KEYS = (("reference", "file"),)


def anchor_files(data: dict, here: str) -> dict:
    """``data`` with every relative path of :data:`FILE_KEYS` made absolute from ``here`` (the
    directory of the file that sets it; the working directory for standard input or --set)."""
    out = data
    for path in FILE_KEYS:
        node = out
        for k in path[:-1]:
            node = node.get(k) if isinstance(node, dict) else None
        v = node.get(path[-1]) if isinstance(node, dict) else None
        if isinstance(v, str) and v and not os.path.isabs(v):
            if out is data:
                import copy

                out = copy.deepcopy(data)
            node = out
            for k in path[:-1]:
                node = node[k]
            node[path[-1]] = os.path.normpath(os.path.join(os.path.abspath(here or "."), v))
    return out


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


class Extended(NamedTuple):
    """A scenario's data with its ``extends`` chain merged in (see :func:`extend`)."""

    data: dict                 # no ``extends`` key left
    source: str                # the label of the file named first
    origin: dict               # {key path: source label of the file that set it}
    plugins: list[Plugin]      # the chain's ``plugins`` entries, the base's first


def extend(data: dict, source: str, here: str, ident: str) -> Extended:
    """The TOML ``data`` of a scenario (read by :func:`linmotor.scenarios.source.read_spec`, which
    gives ``source``, ``here`` and ``ident``) with its ``extends`` chain merged in.

    A base need not be a valid scenario on its own (it may hold only a plant, say): only the
    merged result is validated, like a file without ``extends``. The ``plugins`` lists of the chain
    are concatenated (each module once), each entry looked for beside the file that declares it.
    """
    layers = []                       # (data without extends, source, directory), the file named first
    seen = [(ident, source)]
    data = anchor_files(data, here)
    while "extends" in data:
        data = dict(data)
        ref = data.pop("extends")
        layers.append((data, source, here))
        if not isinstance(ref, str) or not ref.strip():
            raise ScenarioError(f"{source}: extends = {ref!r} is invalid: accepted is the name of a built-in "
                                "scenario or a TOML file path relative to this file (a string)")
        if len(os.fsencode(ref)) > 4096 or any(len(os.fsencode(part)) > 255 for part in Path(ref).parts):
            raise ScenarioError(f"{source}: extends = {ref[:40]!r}... ({len(ref)} characters) is invalid: accepted is "
                                "a built-in name or a file path whose names are at most 255 bytes each")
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
            text, base_source, base_here, base_ident = read_spec(base_spec)
        except ScenarioError as exc:
            raise ScenarioError(f"{source}: extends = {ref!r} is invalid: {exc}") from None
        if any(i == base_ident for i, _ in seen):
            chain = " -> ".join([s for _, s in seen] + [base_source])
            raise ScenarioError(f"{source}: extends = {ref!r} is invalid: it makes a cycle ({chain}); accepted is "
                                "a chain that ends in a scenario without extends")
        seen.append((base_ident, base_source))
        source, here = base_source, base_here
        data = anchor_files(parse(text, source), here)
    merged, origin = data, {}
    _origins(data, source, origin)
    files = [(data, source, here)] + layers[::-1]  # the base first
    for layer, src, _ in files[1:]:
        merged = _merge(merged, layer, origin, src)
    plugins = chain_plugins([(d, src, str(Path(h or ".").resolve())) for d, src, h in files])
    entries = []
    if plugins is not None:
        names, declared, entries = plugins
        if len(files) > 1 and any("plugins" in d for d, _, _ in files):
            merged["plugins"] = names
            for i, src in enumerate(declared):  # each entry's file, for the messages
                origin[("plugins", i)] = src
    return Extended(merged, (layers[0][1] if layers else source), origin, entries)


def read_extended(spec: str) -> Extended:
    """A file path, ``-`` or a built-in name read, parsed and its ``extends`` chain merged in."""
    text, source, here, ident = read_spec(spec)
    return extend(_parsed(text, source), source, here, ident)


def _parsed(text: str, source: str) -> dict:
    """``parse(text, source)``; inside :func:`linmotor.shared.using` (a sweep's worker, which
    loads the same base file for every case) parsed once per text and copied for each load."""
    from .. import shared

    if not shared.active():
        return parse(text, source)
    return copy.deepcopy(shared.get("toml", (source, text), lambda: parse(text, source)))


def chain_files(spec: str) -> list[str]:
    """The files ``spec``'s ``extends`` chain reads after ``spec`` itself (its bases, the nearest
    first), as paths; the walk ends at a built-in base, at a file that cannot be read or parsed
    and at a cycle (loading the scenario reports those). ``-`` (standard input) is not read."""
    out: list[str] = []
    if spec == "-":
        return out
    try:
        text, source, here, ident = read_spec(spec)
        data = parse(text, source)
    except ScenarioError:
        return out
    seen = {ident}
    for _ in range(MAX_EXTENDS):
        ref = data.get("extends") if isinstance(data, dict) else None
        if not isinstance(ref, str) or not _is_path(ref):
            break
        base = os.path.join(here, ref)
        try:
            text, source, here, ident = read_spec(base)
            data = parse(text, source)
        except ScenarioError:
            break
        if ident in seen:
            break
        seen.add(ident)
        out.append(base)
    return out


class Resolved(NamedTuple):
    """A scenario as text readable anywhere, and where its plugins are (see :func:`resolved`)."""

    text: str
    plugin_dir: str | None


def resolved(spec: str) -> Resolved:
    """A scenario made self-contained, each file of its chain read once.

    ``text``: the file's own text when it has no ``extends``, otherwise its merged data as TOML
    (readable anywhere, e.g. by a sweep's workers on other machines). ``plugin_dir``: the
    directories the ``plugins`` of the scenario and its bases are looked for in (joined by
    ``os.pathsep``, the named file's first), the ``plugin_dir`` of a copy of ``text`` loaded
    elsewhere; None for a built-in scenario without plugins.
    """
    text, source, here, ident = read_spec(spec)
    data = parse(text, source)
    ext = extend(data, source, here, ident)
    if "extends" in data or anchor_files(data, here) is not data:  # a file path: made absolute
        import tomli_w

        text = tomli_w.dumps(ext.data)
    dirs = [str(Path(here or ".").resolve())] if Path(spec).is_file() else []
    for e in reversed(ext.plugins):
        if e.directory not in dirs:
            dirs.append(e.directory)
    return Resolved(text, os.pathsep.join(dirs) if dirs else None)

