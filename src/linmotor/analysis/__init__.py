"""Loop analysis of the stage as simulated: python-control models, margins, measured FRF.

:func:`loop_model` builds the discrete-time linear model of a controller on a stage exactly
as :func:`linmotor.sim.simulate` runs it (see :mod:`linmotor.analysis.model`);
:func:`margins` gives crossover, phase, gain and modulus margins and the sensitivity peak;
:func:`linmotor.analysis.measure.measure_frf` estimates the loop's frequency response from the
full nonlinear simulation. See docs/analysis.md.

The names are loaded on first use, so that ``linmotor --help`` does not import numba.
"""

from .operating import DEFAULT_VELOCITY

__all__ = ["DEFAULT_VELOCITY", "LoopModel", "NoLinearPart", "loop_model", "margins"]


def __getattr__(name):
    if name == "margins":
        from .stability import margins

        return margins
    if name in ("LoopModel", "NoLinearPart", "loop_model"):
        from . import model

        return getattr(model, name)
    raise AttributeError(f"module 'linmotor.analysis' has no attribute {name!r}")
