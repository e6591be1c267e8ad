"""The reference interface: analytic position, velocity, acceleration and jerk.

A reference is a frozen description; :meth:`Reference.evaluate` returns, for an array of
times, an ``(n, 4)`` array whose columns are position [m], velocity [m/s], acceleration
[m/s^2] and jerk [m/s^3]. Every column comes out analytically (or from a filter's own
exact states), never from numeric differentiation of positions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..layout import Layout

#: the columns of a reference row, as the controllers' steps read it (``ref[RF.pos]``)
ROW = Layout("ReferenceRow", "pos", "vel", "acc", "jerk", header=False)
RF = ROW.at
POS, VEL, ACC, JERK = RF
#: the columns' names in messages
COLUMNS = ("position", "velocity", "acceleration", "jerk")


def rows(reference, t: np.ndarray, label: str) -> np.ndarray:
    """``reference.evaluate(t)`` as an (n, 4) float array, else a ValueError naming ``label`` (the
    reference as a user knows it) and what came back."""
    try:
        r = np.asarray(reference.evaluate(t), dtype=np.float64)
    except ValueError:
        raise
    except Exception as exc:  # noqa: BLE001 - a plugin's evaluate failing is an error of its input
        raise ValueError(f"evaluate(t) of {label} raised {type(exc).__name__}: {exc}") from None
    if r.shape != (t.size, 4):
        raise ValueError(f"evaluate(t) of {label} returned an array of shape {r.shape} for {t.size} "
                         f"time{'' if t.size == 1 else 's'}: accepted is ({t.size}, 4), the columns "
                         f"{', '.join(COLUMNS)}")
    return r


@dataclass(frozen=True)
class Window:
    """A named time window [t0, t1] for windowed metrics."""

    name: str
    t0: float
    t1: float


class Reference:
    """Base class of every reference trajectory."""

    #: task period [s] of a periodic reference (None when not periodic): the per-period metrics
    #: and e_F's last period
    period: float | None = None

    @property
    def repeat_period(self) -> float | None:
        """The time [s] after which the motion repeats, for a controller that learns from one
        repetition to the next (PADOB's P_t): :attr:`period` for a periodic reference, the cycle
        time of repeated moves (which need not be periodic from t = 0 on); None if it never repeats."""
        return self.period

    def repeat_travel(self) -> float | None:
        """The travel [m] of one repetition (the integral of |y_d'| over :attr:`repeat_period`) when
        the reference knows it exactly, else None (the caller integrates it from t = 0)."""
        return None

    def evaluate(self, t) -> np.ndarray:  # pragma: no cover - abstract
        """Return an ``(len(t), 4)`` array: position, velocity, acceleration, jerk."""
        raise NotImplementedError

    def start_from(self, x0: float, v0: float, a0: float = 0.0) -> "Reference":
        """Bind to the plant's initial state (used by filters that start from it)."""
        return self

    def windows(self, duration: float) -> list[Window]:
        """Named windows inside [0, duration] for windowed metrics (e.g. constant speed)."""
        return []

    def final_window(self, duration: float) -> tuple[float, float]:
        """The last full period or segment inside [0, duration] (for e_F)."""
        if self.period is not None and duration >= self.period:
            return (duration - self.period, duration)
        return (0.0, duration)


def as_times(t) -> np.ndarray:
    """Return ``t`` as a 1-D float array of finite times [s] (a scalar becomes length 1).

    Raises
    ------
    ValueError
        If ``t`` is not a scalar or 1-D array of finite real numbers.
    """
    try:
        a = np.atleast_1d(np.asarray(t, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"t = {t!r} is invalid: accepted is a scalar or 1-D array of finite times") from None
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise ValueError(f"t = {t!r} is invalid: accepted is a scalar or 1-D array of finite times")
    return a
