"""The controller interface.

A controller is a frozen description (gains, nominal parameters). For a run it is
*compiled* against a :class:`ControlContext` into a :class:`CompiledController`: a step
function plus fresh parameter, state and signal arrays. The engine calls, at every sample
instant ``t_k = k*Ts``::

    u_k = step(k, t_k, y_k, v_k, ref_k, u_prev, p, s, sig)

with ``y_k`` the measured position [m], ``v_k`` the measured velocity [m/s], ``ref_k`` the
row ``[y_d, y_d', y_d'', y_d''']`` of the desired trajectory at ``t_k``, ``u_prev`` the input
actually applied (after saturation) over the previous interval, ``p`` the parameter array
(read only), ``s`` the state array (updated in place) and ``sig`` the array of internal
signals (written by the step, recorded by the engine after every call). ``step`` returns
the commanded input [V] before saturation.

When ``step`` is a numba ``@njit`` function the whole loop runs compiled; a plain Python
function also works (the engine then loops in Python, about 40x slower) which is handy
while prototyping a new law.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..reference.base import Reference


@dataclass(frozen=True)
class ControlContext:
    """What a controller may know when it is compiled for a run."""

    Ts: float                 # sample period [s]
    n_samples: int            # number of control steps of the run
    reference: Reference      # the desired trajectory (as the controller sees it)
    y0: float                 # first measured position [m]


@dataclass
class CompiledController:
    """Step function and fresh arrays of one run of a controller."""

    step: Callable
    params: np.ndarray
    state: np.ndarray
    signal_names: tuple = ()

    def __post_init__(self):
        self.params = np.ascontiguousarray(self.params, dtype=np.float64)
        self.state = np.ascontiguousarray(self.state, dtype=np.float64)
        if self.params.size == 0:
            self.params = np.zeros(1)
        if self.state.size == 0:
            self.state = np.zeros(1)
        self.signal_names = tuple(self.signal_names)


class Controller:
    """Base class of every controller: subclass it and implement :meth:`compile`."""

    #: short name used in tables, figures and on the command line
    name: str = "controller"

    def compile(self, ctx: ControlContext) -> CompiledController:  # pragma: no cover - abstract
        raise NotImplementedError
