"""The built-in components and controllers are found without a list kept by hand, or a test here
fails when the list misses one; and every built-in class is exported by ``import linmotor``."""

from __future__ import annotations

import ast
import subprocess
import sys

import linmotor
import source_tree
from helpers import ROOT
from linmotor import components as C
from linmotor.control import registry

SRC = ROOT / "src"


def _module(path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _calls(name: str, source_module: str) -> set[str]:
    """The package's modules that call ``name`` imported from ``source_module`` (as a decorator or not)."""
    out = set()
    for f in source_tree.modules(SRC).values():
        tree = source_tree.parse(f)
        names = {a.asname or a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
                 and (n.module or "").endswith(source_module) for a in n.names if a.name == name}
        if names and any(isinstance(n, ast.Call) and getattr(n.func, "id", None) in names for n in ast.walk(tree)):
            out.add(_module(f))
    return out


def test_every_module_that_registers_a_component_is_a_built_in_module():
    registering = _calls("register", "components")
    assert registering == set(C.BUILTIN_MODULES), (
        f"components.BUILTIN_MODULES misses {sorted(registering - set(C.BUILTIN_MODULES))} or lists modules that "
        f"register nothing: {sorted(set(C.BUILTIN_MODULES) - registering)}")


def test_the_built_in_controllers_are_the_modules_of_the_control_package():
    found = set(registry.builtin_modules())
    files = {_module(f) for f in (SRC / "linmotor" / "control").glob("*.py") if f.name != "__init__.py"}
    assert found == files
    presetting = _calls("preset", "registry") | _calls("register", "registry")
    assert presetting and presetting <= found, f"presets registered outside linmotor.control: {presetting - found}"
    modules = {p.cls.__module__ for p in registry.presets().values()
               if p.cls is not None and p.cls.__module__.startswith("linmotor.")}
    assert modules == presetting - {"linmotor.control.registry"}


def test_every_built_in_class_is_exported_by_name():
    def builtin(cls):
        return cls is not None and cls.__module__.startswith("linmotor.")

    classes = {p.cls for p in registry.presets().values() if builtin(p.cls)}
    for kind in C.OPEN_KINDS + C.FIXED_KINDS:
        classes |= {e.cls for e in C.entries(kind).values() if e.factory is None and builtin(e.cls)}
    missing = sorted(c.__name__ for c in classes if getattr(linmotor, c.__name__, None) is not c)
    assert not missing, f"linmotor._EXPORTS misses {missing}"


def test_a_force_term_of_another_package_is_checked_against_the_base_the_plant_declares(tmp_path):
    """The registry knows no force class: the plant declares ForceTerm the base of "force", and a class
    registered before the plant is imported still meets it."""
    (tmp_path / "mine.py").write_text(
        "from dataclasses import dataclass\nfrom linmotor.components import register\n"
        "@dataclass(frozen=True)\nclass NotAForce:\n    a: float = 1.0\n"
        "try:\n    register('force', 'mine')(NotAForce)\nexcept ValueError as e:\n    print(e)\n")
    p = subprocess.run([sys.executable, "-c", "import mine"], capture_output=True, text=True, cwd=tmp_path,
                       timeout=120)
    assert p.stdout.strip() == "NotAForce: a force term is a subclass of linmotor.plant.ForceTerm", p.stderr
