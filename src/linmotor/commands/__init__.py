"""Subcommands of ``linmotor`` that live in their own modules (each exposes ``register(subparsers)``)."""
