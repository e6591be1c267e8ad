"""The compiled plant kernel's branch codes: one table for the kernel and the terms that encode
themselves for it.

A row of the kernel's term table starts with one of these codes (:mod:`linmotor.plant.kernel`):
the force terms' (:mod:`linmotor.plant.forces`; ``law`` is a registered term's own compiled force
function, :class:`linmotor.plant.forces.ForceLaw`) and the dynamics rows'
(:mod:`linmotor.plant.dynamics`). Every cached kernel folds them to constants, so this module is
part of the compiled code's key (:data:`linmotor.jit.COMPILED_MODULES`).
"""

from __future__ import annotations

__all__ = ["KERNEL_CODES", "code"]

KERNEL_CODES = {"harmonic": 0, "table": 1, "smooth_friction": 2, "lugre": 3, "karnopp": 4,
                "flexible": 5, "amplifier": 6, "law": 7}


def code(name: str) -> int:
    """The kernel code of a branch (see :data:`KERNEL_CODES`)."""
    return KERNEL_CODES[name]
