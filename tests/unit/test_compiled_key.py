"""The compiled code's cache key (jit.COMPILED_MODULES) is every module a kernel depends on: the
modules that declare a kernel and, transitively, every module of the package they import. A module
missing from the key would let numba run machine code cached against its old constants."""

from __future__ import annotations

import ast
import shutil

import source_tree
from helpers import ROOT
from linmotor import jit

SRC = ROOT / "src"
MARKS = ("njit", "cfunc")


def _declares_kernel(tree) -> bool:
    """A function decorated with njit or cfunc at module level (``@njit``, ``@njit(...)``, ``@numba.cfunc(...)``)."""
    for n in tree.body:
        if isinstance(n, ast.FunctionDef):
            for d in n.decorator_list:
                d = d.func if isinstance(d, ast.Call) else d
                if getattr(d, "id", getattr(d, "attr", None)) in MARKS:
                    return True
    return False


def _imports(name, tree, is_package, mods) -> set:
    """The package's modules ``name`` imports (``from . import x``, ``from ..a.b import c``, ``import
    linmotor.x``; at any depth of the module, functions included)."""
    out = set()
    for n in ast.walk(tree):
        targets = []
        if isinstance(n, ast.ImportFrom):
            base = name.split(".") if is_package else name.split(".")[:-1]
            if n.level:
                base = base[:len(base) - (n.level - 1)]
                mod = ".".join(base + ([n.module] if n.module else []))
            else:
                mod = n.module or ""
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in mods else mod for a in n.names]
        elif isinstance(n, ast.Import):
            targets = [a.name for a in n.names]
        for t in targets:
            while t not in mods and "." in t:
                t = t.rsplit(".", 1)[0]
            if t in mods and t != name:
                out.add(t)
    return out


def compiled_closure(src) -> set:
    """The modules that declare a kernel and every module of the package they import, transitively."""
    mods = source_tree.modules(src)
    trees = {m: source_tree.parse(f) for m, f in mods.items()}  # a file of the same text is parsed once
    todo = [m for m, t in trees.items() if _declares_kernel(t)]
    seen = set(todo)
    while todo:
        m = todo.pop()
        for t in _imports(m, trees[m], mods[m].name == "__init__.py", mods):
            if t not in seen:
                seen.add(t)
                todo.append(t)
    return seen


def uncovered(src, key) -> list:
    """The modules the compiled code depends on that ``key`` misses."""
    return sorted(compiled_closure(src) - set(key))


def test_the_key_is_every_module_the_kernels_depend_on():
    closure = compiled_closure(SRC)
    assert "linmotor.plant.kernel" in closure and "linmotor.sim.status" in closure
    missing = uncovered(SRC, jit.COMPILED_MODULES)
    assert not missing, f"add to linmotor.jit.COMPILED_MODULES: {missing}"
    extra = sorted(set(jit.COMPILED_MODULES) - closure)
    assert not extra, f"no kernel depends on {extra}: remove them from linmotor.jit.COMPILED_MODULES"
    assert all(jit.module_file(m).is_file() for m in jit.COMPILED_MODULES)


def _copy(tmp_path):
    dst = tmp_path / "src"
    shutil.copytree(SRC / "linmotor", dst / "linmotor", ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def test_a_kernel_importing_a_module_missing_from_the_key_is_caught(tmp_path):
    """The stale-cache hazard: a kernel module whose import is not in the key."""
    src = _copy(tmp_path)
    (src / "linmotor" / "plant" / "extra.py").write_text(
        "from ..jit import njit\nfrom ..metrics import summary\n\n\n@njit(cache=True)\ndef twice(x):\n"
        "    return 2.0 * x\n")
    # the kernel module and what it imports, transitively (metrics imports shared)
    assert uncovered(src, jit.COMPILED_MODULES) == ["linmotor.metrics", "linmotor.plant.extra", "linmotor.shared"]
    # and through a module the key has: the kernel module reads a constant of a new helper module
    src = _copy(tmp_path / "again")
    (src / "linmotor" / "plant" / "limits.py").write_text("LIMIT = 3.0\n")
    kernel = src / "linmotor" / "plant" / "kernel.py"
    kernel.write_text(kernel.read_text().replace("from . import law_call\n", "from . import law_call\nfrom .limits "
                                                                               "import LIMIT\n"))
    assert uncovered(src, jit.COMPILED_MODULES) == ["linmotor.plant.limits"]


def test_the_digest_follows_the_key_modules_only(tmp_path, monkeypatch):
    src = _copy(tmp_path)
    monkeypatch.setattr(jit, "_PACKAGE", src / "linmotor")
    d0 = jit._digest()
    (src / "linmotor" / "cli.py").write_text("# not compiled code\n")
    assert jit._digest() == d0
    codes = src / "linmotor" / "sim" / "status.py"
    codes.write_text(codes.read_text().replace("OK, NONFINITE_STATE, TRAVEL, NONFINITE_INPUT = 0, 1, 2, 3",
                                               "OK, NONFINITE_STATE, TRAVEL, NONFINITE_INPUT = 0, 2, 1, 3"))
    d1 = jit._digest()
    assert d1 != d0  # a status code compiled into the loop
    layout = src / "linmotor" / "plant" / "forces.py"
    layout.write_text(layout.read_text().replace('"fc", "fs", "vs", "b", "v_eps"', '"fs", "fc", "vs", "b", "v_eps"'))
    assert jit._digest() not in (d0, d1)  # a reordered layout changes the folded indices
