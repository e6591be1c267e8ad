"""The command line is a thin layer over the library: its subcommands are the modules of
linmotor.commands, listed once; nothing else imports it; building its parser imports nothing heavy."""

from __future__ import annotations

import ast
import importlib
import pkgutil
import subprocess
import sys

from linmotor import cli, commands

from helpers import ROOT

SRC = ROOT / "src"


def _modules():
    """(dotted name, is a package, parsed source) of every module of src/linmotor."""
    for f in sorted((SRC / "linmotor").rglob("*.py")):
        parts = list(f.relative_to(SRC).with_suffix("").parts)
        pkg = parts[-1] == "__init__"
        yield ".".join(parts[:-1] if pkg else parts), pkg, ast.parse(f.read_text(encoding="utf-8"))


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


def test_every_command_module_is_listed_once():
    found = {m.name for m in pkgutil.iter_modules(commands.__path__)
             if hasattr(importlib.import_module(f"linmotor.commands.{m.name}"), "register")}
    assert found == set(commands.MODULES) and len(commands.MODULES) == len(found)


def test_the_commands_come_from_the_modules_in_help_order(capsys):
    parser = cli.build_parser()
    assert parser.commands == ("list", "show", "validate", "run", "reproduce", "analyze", "identify", "experiment",
                               "sweep", "tune")
    assert cli.main([]) == 2
    err = capsys.readouterr().err
    assert f"a command is missing: accepted are {', '.join(parser.commands)} (see `linmotor --help`)" in err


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


# the rooms of the command line and of the outputs it writes
AREA = ("linmotor.cli", "linmotor.__main__", "linmotor.commands", "linmotor.files", "linmotor.report",
        "linmotor.sweeps", "linmotor.papers")


def test_no_module_of_the_command_line_or_its_outputs_uses_a_private_name_of_another():
    names = {name for name, _, _ in _modules()}
    found = []
    for name, pkg, tree in _modules():
        if not name.startswith(AREA):
            continue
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


def test_building_the_parser_imports_nothing_heavy():
    code = ("import sys; from linmotor import cli; cli.build_parser()\n"
            "print(sorted(m for m in ('numpy', 'pandas', 'pydantic', 'numba', 'scipy', 'tqdm', 'linmotor.scenarios', "
            "'linmotor.sim', 'linmotor.sweeps') if m in sys.modules))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"
