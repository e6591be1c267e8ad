"""The command line is a thin layer over the library: its subcommands are the modules of
linmotor.commands, listed once; building its parser imports nothing heavy (that nothing else
imports it: test_import_graph.py)."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

from linmotor import cli, commands


def test_every_command_module_is_listed_once():
    found = {m.name for m in pkgutil.iter_modules(commands.__path__)
             if hasattr(importlib.import_module(f"linmotor.commands.{m.name}"), "register")}
    assert found == set(commands.MODULES) and len(commands.MODULES) == len(found)


def test_each_module_registers_the_commands_it_declares():
    import argparse

    for name in commands.MODULES:
        sub = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(f"linmotor.commands.{name}").register(sub)
        assert tuple(sub.choices) == commands.commands_of(name), name


def test_a_command_builds_its_own_parser_only_and_help_builds_them_all():
    run = cli.build_parser(["run", "demo", "--help"])
    sub = next(a for a in run._actions if a.dest == "command")
    assert list(sub.choices) == ["run"] and run.commands == commands.names()
    for argv in ([], ["--help"], ["-h", "run"], ["frobnicate"]):
        p = cli.build_parser(argv)
        sub = next(a for a in p._actions if a.dest == "command")
        assert tuple(sub.choices) == commands.names(), argv


def test_the_commands_come_from_the_modules_in_help_order(capsys):
    parser = cli.build_parser()
    assert parser.commands == ("list", "show", "validate", "run", "reproduce", "analyze", "identify", "experiment",
                               "design", "sweep", "tune", "export")
    assert cli.main([]) == 2
    err = capsys.readouterr().err
    assert f"a command is missing: accepted are {', '.join(parser.commands)} (see `linmotor --help`)" in err


def test_building_the_parser_imports_nothing_heavy():
    code = ("import sys; from linmotor import cli; cli.build_parser()\n"
            "print(sorted(m for m in ('numpy', 'pandas', 'pydantic', 'numba', 'scipy', 'tqdm', 'linmotor.scenarios', "
            "'linmotor.sim', 'linmotor.sweeps') if m in sys.modules))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"
