"""The subcommands of the ``linmotor`` command, one module each.

Each module named in :data:`MODULES` has ``register(subparsers)``, which adds its subcommands
(``identify`` adds ``identify`` and ``experiment``) with ``set_defaults(func=cmd_...)``; a command
function takes the parsed arguments and returns the exit code. What they share (the bad-input
error, argument types, option checks) is in :mod:`linmotor.commands.common`. A module imports
what its command needs (numpy, the simulator, ...) inside the command function, so that building
the parser, and ``linmotor --help``, stays fast.
"""

from __future__ import annotations

import importlib

#: the modules of the subcommands, in the order ``linmotor --help`` lists them
MODULES = ("list", "show", "validate", "run", "reproduce", "analyze", "identify", "sweep", "tune")


def register_all(sub) -> None:
    """Add every subcommand of :data:`MODULES` to the ``linmotor`` parser's subparsers."""
    for name in MODULES:
        importlib.import_module(f"{__name__}.{name}").register(sub)
