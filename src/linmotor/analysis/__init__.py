"""Loop analysis of the stage as simulated: python-control models, margins, measured FRF.

:func:`loop_model` builds the discrete-time linear model of a controller on a stage exactly
as :func:`linmotor.sim.simulate` runs it (see :mod:`linmotor.analysis.model`);
:func:`margins` gives crossover, phase, gain and modulus margins and the sensitivity peak;
:func:`linmotor.analysis.measure.measure_frf` estimates the loop's frequency response from the
full nonlinear simulation. See docs/analysis.md.
"""

from .margins import margins
from .model import DEFAULT_VELOCITY, LoopModel, NoLinearPart, loop_model

__all__ = ["DEFAULT_VELOCITY", "LoopModel", "NoLinearPart", "loop_model", "margins"]
