"""A controller's linear part as python-control blocks, for the loop analysis.

A controller that has a linear time-invariant part gives it with
``Controller.linear_model(Ts, velocity)``: a :class:`LinearPart` of discrete-time blocks (sample
period ``Ts``) whose signals are named, inputs among ``y`` (measured position), ``v`` (measured
velocity), ``r0``, ``r1``, ``r2`` (the reference row y_d, y_d', y_d''), ``uprev`` (the input applied
over the previous interval), and the output ``u``; nonlinear terms enter by their slope at the
operating ``velocity`` [m/s]. :mod:`linmotor.analysis.model` closes the loop around them exactly as
the simulator runs it. A controller without one raises :class:`NoLinearPart`.

The builders below make the blocks (python-control is imported on first use: it is slow to import).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["LinearPart", "NoLinearPart", "gain", "integrator", "sf_slope", "zinv", "ztf"]


class NoLinearPart(ValueError):
    """The controller has no linear time-invariant part the loop analysis can model."""


@dataclass
class LinearPart:
    """The blocks of a controller's linear part (output ``u``) and what describes them (gains used,
    what is left out), for the analysis's ``info``."""

    blocks: list
    info: dict = field(default_factory=dict)


def _ct():
    import control as ct

    return ct


def gain(inputs, gains, output, Ts):
    """Static block ``output = sum gains_i inputs_i``."""
    ct = _ct()
    D = np.atleast_2d(np.asarray(gains, float))
    return ct.ss(np.zeros((0, 0)), np.zeros((0, D.shape[1])), np.zeros((1, 0)), D, Ts,
                 inputs=list(inputs), outputs=[output])


def ztf(num, den, inp, out, Ts):
    """SISO block from polynomials in z (descending powers), as state space."""
    ct = _ct()
    return ct.ss(ct.tf(np.asarray(num, float), np.asarray(den, float), Ts), inputs=[inp], outputs=[out])


def zinv(num_zinv, den_zinv):
    """Polynomials in z^-1 (``b0 + b1 z^-1 + ...``) as polynomials in z of the same degree."""
    b = np.asarray(num_zinv, float)
    a = np.asarray(den_zinv, float)
    n = max(b.size, a.size)
    return np.concatenate((b, np.zeros(n - b.size))), np.concatenate((a, np.zeros(n - a.size)))


def integrator(inp, out, Ts):
    """Rectangular sum including the current sample: ``s_k = s_{k-1} + Ts e_k``."""
    return ztf([Ts, 0.0], [1.0, -1.0], inp, out, Ts)


def sf_slope(gain_: float, v: float, shape: str = "arctan") -> float:
    """dS_f/dv at ``v`` of the friction shape ``(2/pi) arctan(gain v)`` or ``tanh(gain v)``."""
    gv = gain_ * v
    if shape == "arctan":
        return 2.0 / math.pi * gain_ / (1.0 + gv * gv)
    th = math.tanh(gv)
    return gain_ * (1.0 - th * th)
