"""Argument types of the command's options: one checked conversion for every numeric option."""

from __future__ import annotations

import argparse
import math


def number(accepted: str, ok=lambda v: True):
    """An argparse ``type``: a finite float for which ``ok(v)``; else the one-line error naming
    the value and ``accepted`` (e.g. ``number("a number > 0", lambda v: v > 0)``)."""

    def convert(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and ok(v)):
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is {accepted}")
        return v

    return convert


def integer(minimum: int = 1):
    """An argparse ``type``: an integer >= ``minimum``."""

    def convert(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            n = None
        if n is None or n < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: accepted is an integer >= {minimum}")
        return n

    return convert


positive = number("a number > 0", lambda v: v > 0)
nonnegative = number("a number >= 0", lambda v: v >= 0)
finite = number("a finite number")
