"""The import graph of src/linmotor: no circle between modules, none between rooms (the top-level
modules and the subpackages, e.g. ``plant`` and ``components``), so every import runs one way,
from a higher room to a lower one; only the command line imports the command line; no module
uses a private name of another. Read from the source (ast), nothing imported."""

from __future__ import annotations

import ast
from functools import lru_cache

import source_tree
from helpers import ROOT

SRC = ROOT / "src"


def _modules():
    """(dotted name, is a package, parsed source) of every module of src/linmotor."""
    for name, f in source_tree.modules(SRC).items():
        yield name, f.name == "__init__.py", source_tree.parse(f)


def _resolve(name: str, pkg: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = name.split(".") if pkg else name.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(name: str, pkg: bool, tree) -> list[tuple[str, str | None, str]]:
    """(module, name imported from it or None, the local name it is bound to) for every linmotor
    import of a module."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = _resolve(name, pkg, node)
            out += [(mod, a.name, a.asname or a.name) for a in node.names if mod.startswith("linmotor")]
        elif isinstance(node, ast.Import):
            out += [(a.name, None, a.asname or a.name.split(".")[0]) for a in node.names
                    if a.name.startswith("linmotor")]
    return out


@lru_cache(maxsize=1)
def _graph() -> dict[str, set[str]]:
    """module -> the linmotor modules it imports (``from pkg import sub`` names the submodule); read
    once per test process (callers must not change it)."""
    mods = {name: (pkg, tree) for name, pkg, tree in _modules()}
    out = {}
    for name, (pkg, tree) in mods.items():
        deps = set()
        for mod, what, _ in _imports(name, pkg, tree):
            target = f"{mod}.{what}" if what and f"{mod}.{what}" in mods else mod
            while target not in mods and "." in target:
                target = target.rsplit(".", 1)[0]
            if target in mods and target != name:
                deps.add(target)
        out[name] = deps
    return out


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _room(module: str) -> str:
    """``linmotor.plant.kernel`` -> ``linmotor.plant``; ``linmotor.files`` stays itself."""
    return ".".join(module.split(".")[:2])


def test_no_module_imports_one_that_imports_it_back():
    assert _circles(_graph()) == []


def test_rooms_import_one_way_only():
    rooms: dict[str, set[str]] = {}
    for a, deps in _graph().items():
        if a == "linmotor":  # the package's lazy face names every room
            continue
        rooms.setdefault(_room(a), set()).update(_room(b) for b in deps if _room(b) != _room(a) and b != "linmotor")
    assert _circles(rooms) == []


def test_the_check_finds_a_circle():
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_only_the_command_line_imports_the_command_line():
    users = []
    for name, pkg, tree in _modules():
        if name in ("linmotor.cli", "linmotor.__main__") or name.startswith("linmotor.commands"):
            continue
        for mod, what, _ in _imports(name, pkg, tree):
            full = f"{mod}.{what}" if what else mod
            if full.startswith(("linmotor.cli", "linmotor.commands")):
                users.append(f"{name} imports {full}")
    assert users == []


def test_no_module_uses_a_private_name_of_another():
    names = {name for name, _, _ in _modules()}
    found = []
    for name, pkg, tree in _modules():
        aliases = {}  # local name -> linmotor module it is bound to
        for mod, what, local in _imports(name, pkg, tree):
            full = f"{mod}.{what}" if what else mod
            if what and what.startswith("_") and not what.startswith("__") and full not in names:
                found.append(f"{name} imports {full}")
            if what is None and local != mod:  # import linmotor.x: binds linmotor
                full = local
            if full in names:
                aliases[local] = full
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                    and node.attr.startswith("_") and not node.attr.startswith("__")
                    and aliases[node.value.id] != name):
                found.append(f"{name} uses {aliases[node.value.id]}.{node.attr}")
    assert found == []
