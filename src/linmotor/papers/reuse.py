"""Runs one reproduction makes twice: a study whose case is one of the papers' own runs takes its result."""

from __future__ import annotations

from ..control import registry

__all__ = ["same_run"]


def same_run(known: dict, key, controller, duration: float):
    """The result of a run made already (``known[key] = (controller, duration, result)``) of a controller
    of the same type, parameters and duration as ``controller``; None if there is none."""
    c0, d0, r0 = known.get(key, (None, None, None))
    if c0 is None or type(c0) is not type(controller) or d0 != duration:
        return None
    return r0 if registry.parameters(c0) == registry.parameters(controller) else None
