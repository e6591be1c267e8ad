"""``substeps = 'auto'``: the fewest RK4 substeps whose integration error is within tolerance.

Before the run, a pilot run of the same closed loop over the first period (or segment) of the
reference, :data:`PILOT_SUBSTEPS` substeps per sample, records the plant's state ``s_k`` at every
sample and the input ``u_k`` held over the interval. Every recorded interval is integrated again
from ``s_k`` under ``u_k`` with each candidate count ``N`` of
:data:`linmotor.sim.options.AUTO_SUBSTEPS` (1, 2, 4, ..., 64) and with its double (step doubling),
giving ``d(N) = max_k |x_N(t_{k+1}) - x_2N(t_{k+1})|``. The estimate of ``N``'s position error
per sample interval is the sum of the differences up the chain,

    est(N) = d(N) + d(2N) + ... + d(64) + d(64),

plus ``max_{M > N} d(M) M / N``. The sum bounds ``|x_N - x_exact|`` on the recorded intervals by
the triangle inequality (the last difference counted twice for the error of 128 steps, itself at
most ``d(64)`` for any convergence order >= 1); the last term covers the intervals of the run
that the pilot does not see: where a force switches inside a step the error is of first order in
the step and depends on where in the step the switch falls, so a finer pair's difference, scaled
to ``N``'s step, stands for a switch that falls less kindly in ``N``'s grid. A single
difference ``d(N)`` would not do: where the Karnopp friction force switches sign inside an
interval (at every reversal of the motion) one and two steps can agree closely while both are
nanometres from the converged value. The run uses the first ``N`` with ``est(N) <= tolerance``; if
none reaches it, the largest, and the run's warnings say so. Candidates whose step ``Ts / N`` is
too long for a flexible mode or current loop of the plant are skipped.

The error bounded is the integration error per sample interval, the quantity the step count
controls. In closed loop with a quantizing encoder the position of two runs of different step
counts also differs where a count flips at a slightly different time: that difference is the
loop's sensitivity to a sub-count disturbance, not an integration error (docs/timing.md gives
both, measured, for every built-in scenario).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .options import AUTO_SUBSTEPS, SimOptions

#: the substeps of the pilot run that records the states and inputs the estimate replays
PILOT_SUBSTEPS = 8

__all__ = ["PILOT_SUBSTEPS", "SubstepChoice", "candidates", "choose", "interval_error", "window"]


@dataclass(frozen=True)
class SubstepChoice:
    """What ``substeps = 'auto'`` chose and why (``RunInfo.substeps_auto``)."""

    substeps: int
    tolerance_m: float
    estimate_m: float         # est(substeps), the position error per sample interval [m]
    window_s: float           # the pilot run's length: the first period or segment [s]
    estimates: tuple          # ((N, est(N)), ...) for every candidate tried, in order
    met: bool                 # est(substeps) <= tolerance

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["estimates"] = {str(n): e for n, e in self.estimates}
        return d


def window(reference, duration: float) -> float:
    """The time [s] the estimate covers: the reference's first period or repeated segment, else
    the whole run (never longer than the run)."""
    t = reference.repeat_period
    return float(duration) if t is None or not t > 0 else min(float(t), float(duration))


def candidates(plant, opt: SimOptions) -> list[int]:
    """The substep counts ``'auto'`` may choose: those whose step suits the plant's dynamics."""
    out = []
    for n in AUTO_SUBSTEPS:
        try:
            plant.check_sampling(opt.Ts, opt.Ts / n)
        except ValueError:
            continue
        out.append(n)
    return out


def interval_error(states, u, plant, cp, opt: SimOptions, ext_grid, n_a: int, n_b: int, ends=None) -> float:
    """max_k |x_{n_a} - x_{n_b}| at the end of each recorded interval, each started from ``states[k]``
    under ``u[k]`` (``ext_grid(N)``: the external-force grid of the intervals at ``N`` substeps).

    ``ends``: a dict that keeps each step count's end positions, so that a chain of differences
    integrates every count once (each interval's integration depends on its own inputs only)."""
    from ..plant.kernel import interval_end_positions, largest_position_difference

    ends = {} if ends is None else ends
    states = np.ascontiguousarray(states, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    for n in (int(n_a), int(n_b)):
        if n not in ends:
            ends[n] = interval_end_positions(states, u, ext_grid(n), n, float(opt.Ts), cp.ti, cp.pf,
                                             int(cp.position_state or 0))
    return float(largest_position_difference(ends[int(n_a)], ends[int(n_b)]))


def choose(states, u, plant, cp, opt: SimOptions, ext_grid, window_s: float) -> SubstepChoice:
    """The substeps for a run from a pilot run's states and inputs (see the module's text)."""
    cands = candidates(plant, opt)
    if not cands:  # the finest candidate's own message
        plant.check_sampling(opt.Ts, opt.Ts / AUTO_SUBSTEPS[-1])
    top = cands[-1]
    # the step-doubling differences d(N) = max_k |x_N - x_2N| up the chain, finest first
    ends: dict = {}  # N -> the end positions of N substeps, shared by d(N / 2) and d(N)
    d = {n: interval_error(states, u, plant, cp, opt, ext_grid, n, 2 * n, ends) for n in cands}
    tail = d[top]  # the finest pair's difference stands for the error of the finest count itself
    est = {}
    acc = tail
    for n in reversed(cands):
        acc += d[n]
        # a force that switches inside a step (Karnopp friction at a reversal) costs an error of
        # first order in the step, whose size depends on where in the step the switch falls: a
        # finer pair's difference, scaled to n's step, stands for a switch falling less kindly
        worst = max((d[m] * m / n for m in cands if m > n), default=0.0)
        est[n] = acc + worst
    tried = tuple((n, est[n]) for n in cands)
    for n in cands:
        if est[n] <= opt.tolerance:
            return SubstepChoice(n, float(opt.tolerance), est[n], float(window_s), tried, True)
    return SubstepChoice(top, float(opt.tolerance), est[top], float(window_s), tried, False)
