"""The subcommands of the ``linmotor`` command, one module each.

Each module named in :data:`MODULES` has ``register(subparsers)``, which adds its subcommands
with ``set_defaults(func=cmd_...)``: the command of its own name, or those its ``COMMANDS`` tuple
names (``identify`` adds ``identify`` and ``experiment``). A command function takes the parsed
arguments and returns the exit code. The command line registers only the module of the command
it runs (argparse spends most of a parser's construction on help texts nobody reads), all of
them for ``--help`` or a missing or unknown command. What they share (the bad-input
error, argument types, option checks) is in :mod:`linmotor.commands.common`. A module imports
what its command needs (numpy, the simulator, ...) inside the command function, so that building
the parser, and ``linmotor --help``, stays fast.
"""

from __future__ import annotations

import importlib

#: the modules of the subcommands, in the order ``linmotor --help`` lists them
MODULES = ("list", "show", "validate", "run", "reproduce", "analyze", "identify", "design", "sweep", "tune",
           "export")


def _module(name: str):
    return importlib.import_module(f"{__name__}.{name}")


def commands_of(name: str) -> tuple:
    """The subcommands module ``name`` of :data:`MODULES` registers."""
    return tuple(getattr(_module(name), "COMMANDS", (name,)))


def names() -> tuple:
    """Every subcommand, in the order ``linmotor --help`` lists them."""
    return tuple(c for m in MODULES for c in commands_of(m))


def register_all(sub, command: str | None = None) -> None:
    """Add the subcommands of :data:`MODULES` to the ``linmotor`` parser's subparsers: those of the
    module that registers ``command``, or every one (``command`` None or not a subcommand)."""
    mods = [m for m in MODULES if command in commands_of(m)] or MODULES
    for name in mods:
        _module(name).register(sub)
