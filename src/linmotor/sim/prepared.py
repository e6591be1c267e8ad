"""What the steps of a run hand each other: a prepared run, the loop's inputs, how the loop ended.

:func:`linmotor.sim.engine.prepare` makes a :class:`Prepared`; :func:`linmotor.sim.engine.run`
builds its :class:`LoopInputs` (:func:`linmotor.sim.engine.loop_inputs`), runs the loop and gets an
:class:`Outcome`; :func:`linmotor.sim.engine.assemble` reads all three (and
:mod:`linmotor.sim.diagnosis` too, when the run diverged).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..control.base import Controller
from ..plant.stage import Stage
from ..reference.base import Reference
from .options import SimOptions


@dataclass
class Prepared:
    """A run checked and ready: the compiled controller and plant, the sampled inputs."""

    stage: Stage
    controller: Controller
    reference: Reference          # started from the plant's initial state
    options: SimOptions
    duration: float
    n: int
    cc: object                    # CompiledController
    cp: object                    # CompiledPlant
    t: np.ndarray | None = None
    ref: np.ndarray | None = None
    noise: np.ndarray | None = None
    fext: np.ndarray | None = None
    vb: np.ndarray | None = None
    va: np.ndarray | None = None
    substeps_auto: object = None  # accuracy.SubstepChoice when options.substeps was 'auto'
    #: times [s] of the run's parts, wall and CPU (this thread): ``loop_cpu_s`` (the loop, set by
    #: :func:`linmotor.sim.engine.run`; its wall time is ``RunInfo.sim_wall_s``); with 'auto'
    #: substeps ``choose_s`` / ``choose_cpu_s`` (choosing them, all of it), ``pilot_loop_s`` / ``pilot_loop_cpu_s`` (the
    #: pilot run's compiled loop), ``estimate_s`` / ``estimate_cpu_s`` (the step-doubling estimate)
    #: and ``shared`` (True when the choice was an earlier run's of a batch, :mod:`linmotor.shared`:
    #: then no pilot ran here and those times are 0)
    timing: dict = field(default_factory=dict)


@dataclass(frozen=True)
class LoopInputs:
    """Everything the loop reads and writes, in the named bundles of :mod:`linmotor.sim.loop`."""

    step: object        # the controller's step: a compiled dispatcher or a Python function
    control: tuple      # loop.Control
    plant: tuple        # loop.PlantState (its state array is advanced in place)
    sensor: tuple       # loop.Sensor
    limits: tuple       # loop.Limits
    out: tuple          # loop.Record (filled in place)


@dataclass(frozen=True)
class Outcome:
    """How the loop ended: a status code of :mod:`linmotor.sim.status`, the sample it stopped
    at (``n`` when it ran through), the backend that ran and the loop's wall time [s]."""

    status: int
    k: int
    backend: str
    wall_s: float
