"""Subcommands of the linmotor command, one module each (``register(subparsers)``)."""
