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

The three arrays are declared once, at module level, with :class:`linmotor.layout.Layout`
(``PARAMS``, ``STATE``, ``SIGNALS``; ``P = PARAMS.at``): the step reads ``p[P.kp]``,
``s[S.integral]``, writes ``sig[G.u_ff]`` and takes views of variable-length blocks with
``block(p, P.theta)``; ``compile`` builds the arrays with ``PARAMS.pack(...)`` (a missing or an
undeclared name is a ValueError naming it) and hands the layouts to the
:class:`CompiledController`, whose :meth:`~CompiledController.parameters` then prints the
parameters by name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..layout import Layout
from ..reference.base import Reference
from .linear import LinearPart, NoLinearPart


@dataclass(frozen=True)
class ControlContext:
    """What a controller may know when it is compiled for a run."""

    Ts: float                 # sample period [s]
    n_samples: int            # number of control steps of the run
    reference: Reference      # the desired trajectory (as the controller sees it)
    y0: float                 # first measured position [m]


@dataclass
class CompiledController:
    """Step function and fresh arrays of one run of a controller, with the arrays' layouts.

    ``signal_names`` are the recorded columns of ``sig`` in order (the engine records them by
    name); without them they are the signal layout's names (a layout without blocks). Given a
    layout, an array must be one it packed (its length and block headers are checked here).
    ``signal_units`` gives the unit of signals by name (``"m/s"``; ``"{u}"`` stands for the run's
    input unit, V or N: ``"{u}/(m/s^2)"``); a signal left out has no declared unit. ``warnings``:
    what the controller, compiled for this run, finds may make its result mislead (one sentence
    each, starting with a one-word topic and a colon: ``"period: ..."``); the run's result carries
    them (``Result.info.warnings``, the records' ``warnings``).
    """

    step: Callable
    params: np.ndarray
    state: np.ndarray
    signal_names: tuple = ()
    params_layout: Layout | None = field(default=None, kw_only=True)
    state_layout: Layout | None = field(default=None, kw_only=True)
    signals_layout: Layout | None = field(default=None, kw_only=True)
    signal_units: dict = field(default_factory=dict, kw_only=True)
    warnings: tuple = field(default=(), kw_only=True)

    def __post_init__(self):
        self.params = np.ascontiguousarray(self.params, dtype=np.float64)
        self.state = np.ascontiguousarray(self.state, dtype=np.float64)
        if not self.signal_names and self.signals_layout is not None:
            self.signal_names = self.signals_layout.names()
        self.signal_names = tuple(self.signal_names)
        _check_packed(self.params_layout, self.params, "params")
        _check_packed(self.state_layout, self.state, "state")
        lay = self.signals_layout
        if lay is not None:
            head = self.signal_names[:len(lay.scalars)]
            if head != lay.scalars or len(self.signal_names) < lay.fixed or (
                    not lay.blocks and len(self.signal_names) != lay.fixed):
                raise ValueError(f"signal_names = {self.signal_names!r} is invalid for {lay!r}: accepted are "
                                 f"its names, {', '.join(lay.scalars)}, then those of its block")
        unknown = sorted(set(self.signal_units) - set(self.signal_names))
        if unknown:
            raise ValueError(f"signal_units names {', '.join(unknown)}, which {'is' if len(unknown) == 1 else 'are'} "
                             f"not a signal: accepted are units of the signals {', '.join(self.signal_names)}")
        self.warnings = tuple(str(w) for w in self.warnings)
        if self.params.size == 0:
            self.params = np.zeros(1)
        if self.state.size == 0:
            self.state = np.zeros(1)

    def parameters(self) -> dict:
        """The parameter array by name (``{name: value}``, blocks as arrays): ``params_layout.unpack``."""
        if self.params_layout is None:
            raise ValueError("params_layout = None is invalid for parameters(): accepted is a controller "
                             "compiled with its parameter Layout (CompiledController(..., params_layout=PARAMS))")
        return self.params_layout.unpack(self.params)


def _check_packed(layout: Layout | None, arr: np.ndarray, what: str) -> None:
    """ValueError unless ``arr`` is an array ``layout.pack`` could have made (no layout: any)."""
    if layout is not None:
        layout.check(arr, what)


class Controller:
    """Base class of every controller: subclass it and implement :meth:`compile` (and, for the loop
    analysis, :meth:`linear_model`)."""

    #: short name used in tables, figures and on the command line
    name: str = "controller"

    def compile(self, ctx: ControlContext) -> CompiledController:  # pragma: no cover - abstract
        raise NotImplementedError

    def linear_model(self, Ts: float, velocity: float) -> LinearPart:
        """The controller's linear part at sample period ``Ts`` [s], nonlinear terms by their slope
        at the operating ``velocity`` [m/s] (:mod:`linmotor.control.linear`); :class:`NoLinearPart`
        if it has none."""
        raise NoLinearPart(
            f"controller = {self.name!r} ({type(self).__name__}) is invalid for the loop analysis: it has no "
            "linear part this analysis models; accepted is a controller whose class gives linear_model(Ts, "
            "velocity), such as PID-FF, DOB/PI-DOB, ARC and DCARC")
