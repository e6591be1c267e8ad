"""Warnings of a run: where its numbers may mislead although it ran to the end.

Each warning is one sentence starting with a one-word topic and a colon (``saturation: ...``):
the records' ``warnings`` list (``linmotor run --json``), the run table's ``warnings`` column (the
topics) and the report show them. A controller adds its own when it is compiled for the run
(``CompiledController.warnings``: PADOB's ``period`` against the reference's).
"""

from __future__ import annotations

import math

from ..metrics import saturated_fraction

#: the fraction of samples a run may saturate before its result says so: above it the errors
#: measure the actuator's limit more than the controller
SATURATION_FRACTION = 0.01


def saturation(u_cmd, u_max: float, unit: str) -> str | None:
    """The warning of a run whose commanded input exceeds ``u_max`` in more than
    :data:`SATURATION_FRACTION` of its samples, else None."""
    if math.isinf(u_max):
        return None
    f = saturated_fraction(u_cmd, u_max)
    if f <= SATURATION_FRACTION:
        return None
    return (f"saturation: the commanded input exceeded u_max = {u_max:g} {unit} in {100 * f:.3g} % of the samples "
            f"(more than {100 * SATURATION_FRACTION:g} %): the errors show the actuator's limit, not the "
            "controller's tracking (a slower reference or a larger u_max)")


def accuracy(choice) -> tuple:
    """The warning of a run whose ``substeps = 'auto'`` found no candidate within tolerance (as a
    0- or 1-tuple; ``choice``: a :class:`linmotor.sim.accuracy.SubstepChoice` or None)."""
    if choice is None or choice.met:
        return ()
    return (f"accuracy: no substep count up to {choice.substeps} keeps the estimated position error per sample "
            f"interval within tolerance = {choice.tolerance_m:g} m (estimate {choice.estimate_m:.3g} m at "
            f"{choice.substeps} substeps): the run used {choice.substeps} (a larger tolerance, or a shorter Ts)",)


def topics(warnings) -> str:
    """The topics of warnings, for a table cell: ``saturation, period`` ('' for none)."""
    return ", ".join(dict.fromkeys(str(w).split(":", 1)[0] for w in warnings or ()))
