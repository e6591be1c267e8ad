"""A reference read from a CSV table: a trajectory from the user's own planner.

The table has a header row naming its columns: ``t`` [s] and ``position`` [m], and optionally
``velocity`` [m/s], ``acceleration`` [m/s^2] and ``jerk`` [m/s^3]. A derivative the table does not
give comes from a quintic interpolating spline (scipy's ``make_interp_spline``, k = 5) of the
highest column below it that the table gives; a given one must agree with that spline's derivative
(within 5 % of its peak: a column in other units or of another trajectory is an error, not a
silent mismatch). Between the rows the reference is the piecewise polynomial that matches position,
velocity, acceleration and jerk at every row (``scipy.interpolate.BPoly.from_derivatives``, degree 7,
continuous in all four), so the controllers' feedforward sees one consistent trajectory; with only
the position given it is the quintic spline itself.

``periodic = true``: the table is one period, its last row closing it (the same position, velocity,
... as the first, one period later); the reference repeats it, its ``period`` is the last row's
time (the per-period metrics, PADOB's period). Otherwise the reference rests at the last position
after the last row (a run beyond the table's end is an error unless the table ends at rest).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from linmotor.components import register, spec
from linmotor.reference.base import Reference, as_times

#: the columns a table may have, with their units, in derivative order after ``t``
COLUMNS = {"position": "m", "velocity": "m/s", "acceleration": "m/s^2", "jerk": "m/s^3"}
#: a given derivative must agree with the spline's derivative of the column below it within this
#: fraction of its peak
AGREEMENT = 0.05
#: the speed, as a fraction of the peak, under which a non-periodic table ends at rest
AT_REST = 1e-3
#: the largest table read [bytes]
MAX_BYTES = 256 * 1024**2
_ORDER = 5  # the spline's degree: continuous jerk, and its derivative


def _what() -> str:
    return f"a CSV table with a header naming t and position ({', '.join(COLUMNS)} in {', '.join(COLUMNS.values())})"


def read_columns(path) -> dict:
    """The numeric columns of a reference table by name (``t`` first); ValueError naming the file,
    the row and the column for every bad case."""
    import pandas as pd

    from ..files import check_input_file

    what = _what()
    p = check_input_file(path, what, MAX_BYTES)
    try:
        df = pd.read_csv(p, skipinitialspace=True, comment="#")
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError, OSError) as exc:
        from ..files import csv_error

        raise ValueError(csv_error(path, exc, what)) from None
    heads = [str(c).strip() for c in df.columns]
    df.columns = heads
    from ..files import csv_duplicate

    dup = csv_duplicate(p)
    if dup is not None:
        raise ValueError(f"{path}: column {dup!r} appears twice in the header: accepted is a CSV whose columns have "
                         "distinct names")
    accepted = ("t", *COLUMNS)
    bad = [h for h in heads if h not in accepted]
    if bad:
        from ..files import is_number

        numeric = all(is_number(h) for h in heads)
        raise ValueError(f"{path}: " + ("the first row is numbers, not column names" if numeric else
                                        f"column {bad[0]!r} is not a column of a reference table")
                         + f": accepted are the columns {', '.join(accepted)} (t and position required)")
    if len(set(heads)) != len(heads):
        raise ValueError(f"{path}: a column appears twice in the header ({', '.join(heads)})")
    for need in ("t", "position"):
        if need not in heads:
            raise ValueError(f"{path}: column {need!r} is missing: the file has {', '.join(heads)}; accepted is "
                             f"{what}")
    out = {}
    for c in [h for h in accepted if h in heads]:
        s = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float)
        bad_row = ~np.isfinite(s)
        if bad_row.any():
            i = int(np.argmax(bad_row))
            raise ValueError(f"{path}: row {i + 2}, column {c!r}: {df[c].iloc[i]!r} is not a finite number: "
                             "accepted are finite numbers in every row")
        out[c] = s
    n = len(out["t"])
    if n < _ORDER + 1:
        raise ValueError(f"{path}: has {n} data row{'' if n == 1 else 's'}: accepted is a table of at least "
                         f"{_ORDER + 1} rows (a quintic spline through them)")
    t = out["t"]
    if t[0] != 0.0:
        raise ValueError(f"{path}: row 2, column 't': {float(t[0])!r} is invalid: accepted is a table that starts at t = 0 "
                         "(the run's start)")
    dt = np.diff(t)
    if not np.all(dt > 0):
        i = int(np.argmax(~(dt > 0)))
        raise ValueError(f"{path}: row {i + 3}, column 't': {float(t[i + 1])!r} s is invalid after {float(t[i])!r} s: accepted are "
                         "strictly increasing times")
    return out


def _knots(path, cols: dict, periodic: bool) -> np.ndarray:
    """(n, 4) position, velocity, acceleration, jerk at the table's rows: the given columns, the
    others from the spline of the highest given column below each (checked against it)."""
    from scipy.interpolate import make_interp_spline

    t = cols["t"]
    names = list(COLUMNS)
    have = [cols.get(n) for n in names]
    out = np.zeros((t.size, 4))
    for d, name in enumerate(names):
        if periodic and have[d] is not None:
            y = have[d]
            tol = 1e-9 * max(1.0, float(np.max(np.abs(y))))
            if abs(y[-1] - y[0]) > tol:
                raise ValueError(f"{path}: {name} = {float(y[-1])!r} {COLUMNS[name]} at the last row (t = {t[-1]:g} s) "
                                 f"is invalid for periodic = true: accepted is the first row's {float(y[0])!r}, the last row "
                                 "closing the period")
    for d, name in enumerate(names):
        if d == 0:
            out[:, 0] = have[0]
            continue
        g = max(k for k in range(d) if have[k] is not None)   # the highest given column below
        y = have[g].copy()
        if periodic:
            y[-1] = y[0]
        spline = make_interp_spline(t, y, k=_ORDER, bc_type="periodic" if periodic else None)
        derived = spline.derivative(d - g)(t)
        if have[d] is None:
            out[:, d] = derived
            continue
        given = have[d]
        peak = float(np.max(np.abs(given)))
        err = np.abs(derived - given)
        i = int(np.argmax(err))
        if err[i] > AGREEMENT * peak + 1e-12:
            below = names[g]
            raise ValueError(f"{path}: column {name!r} is not the derivative of {below!r}: at t = {t[i]:g} s it is "
                             f"{given[i]:.6g} {COLUMNS[name]}, the spline of {below} gives {derived[i]:.6g} (accepted "
                             f"is agreement within {100 * AGREEMENT:g} % of the column's peak {peak:.6g}: columns in "
                             f"their units, {', '.join(f'{k} [{u}]' for k, u in COLUMNS.items())})")
        out[:, d] = given
    return out


@register("reference", "table")
@dataclass(frozen=True)
class TableReference(Reference):
    """A trajectory read from a CSV table (see the module's text for its form).

    Parameters
    ----------
    file : str
        The CSV file; in a scenario a path relative to the scenario file that names it.
    periodic : bool, optional
        The table is one period that repeats (its last row closes the period). Default False.

    Attributes
    ----------
    duration_total : float
        The last row's time [s].
    """

    file: str = field(metadata=spec(check=False, doc="CSV file: t, position[, velocity, acceleration, jerk]"))
    periodic: bool = field(default=False, metadata=spec(check=False))
    duration_total: float = field(init=False, repr=False, compare=False)
    _poly: object = field(init=False, repr=False, compare=False)
    _end: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not isinstance(self.file, str) or not self.file:
            raise ValueError(f"file = {self.file!r} is invalid: accepted is the path of a CSV file")
        if not isinstance(self.periodic, bool):
            raise ValueError(f"periodic = {self.periodic!r} is invalid: accepted is true or false")
        from scipy.interpolate import BPoly

        cols = read_columns(self.file)
        knots = _knots(self.file, cols, self.periodic)
        t = cols["t"]
        object.__setattr__(self, "duration_total", float(t[-1]))
        object.__setattr__(self, "_poly", BPoly.from_derivatives(t, knots, extrapolate=False))
        end = knots[-1].copy()
        peak = float(np.max(np.abs(knots[:, 1])))
        at_rest = abs(end[1]) <= AT_REST * peak
        object.__setattr__(self, "_end", np.array([end[0], 0.0, 0.0, 0.0]) if at_rest else None)

    @property
    def period(self) -> float | None:
        """The table's span with ``periodic = true``, else None."""
        return self.duration_total if self.periodic else None

    def evaluate(self, t) -> np.ndarray:
        """Return an ``(n, 4)`` array: position, velocity, acceleration, jerk at times ``t``."""
        t = as_times(t)
        T = self.duration_total
        if self.periodic:
            tau = np.mod(t, T)
        else:
            late = t > T
            if np.any(late) and self._end is None:
                raise ValueError(f"the table {self.file} ends at t = {T:g} s while still moving: accepted is a run of "
                                 f"at most {T:g} s, a table that ends at rest, or periodic = true (asked for t = "
                                 f"{float(t[late][0]):g} s)")
            tau = np.clip(t, 0.0, T)
        out = np.column_stack([self._poly(tau, nu) for nu in range(4)])
        if not self.periodic:
            out[t > T] = self._end
            out[t < 0.0, 1:] = 0.0  # at rest at the first position before the run starts
        return out

    def windows(self, duration: float) -> list:
        return []
