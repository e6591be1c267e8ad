"""``--set key.path=value`` overrides: a value's text read as TOML, and one override written into a
scenario's data (a key path that does not exist is a ScenarioError naming it and what exists)."""

from __future__ import annotations

import copy
import tomllib

from ..errors import ScenarioError


def parse_value(text: str):
    """A --set value as TOML (1e-3, true, "abc", [1, 2]); bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def set_key(data: dict, resolved: dict, path: str, value, source: str) -> None:
    """Set ``path`` (``a.b``, ``list[0].c``, ``controllers[NAME].params.kp``) to ``value`` in ``data``,
    the scenario as written; ``resolved``, the same scenario validated with every default filled in,
    says which key paths exist (a table or list copied from it into ``data`` when ``data`` lacks it).
    Any name is accepted under a controller's ``params`` (the controller checks it)."""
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
        if (idx is None and i < len(keys) - 1 and isinstance(rnode, dict) and k in rnode and rnode[k] is None
                and all("[" not in x for x in keys[i + 1:])):
            # an optional table the scenario leaves out (plant.flexible, plant.amplifier): made here with this
            # key, the others at their defaults; the schema checks the keys and values
            if not isinstance(node.get(k), dict):
                node[k] = {}
            node = node[k]
            for x in keys[i + 1:-1]:
                node = node.setdefault(x, {})
            node[keys[-1]] = value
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
