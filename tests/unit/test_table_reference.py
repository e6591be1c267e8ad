"""The table reference: a trajectory from a CSV file (t, position[, velocity, acceleration, jerk]),
its derivatives from a quintic spline, periodic or resting after its end, the path relative to the
scenario file that names it, and PADOB taking its period from it."""

from __future__ import annotations

import numpy as np
import pytest

from linmotor import scenarios
from linmotor.control.base import ControlContext
from linmotor.control.padob import PADOB
from linmotor.errors import ScenarioError
from linmotor.reference import PointToPoint, TableReference
from linmotor.scenarios.extends import resolved

from helpers import cli

#: an S-curve out and back (0.8 s cycle), the planner's trajectory the tables are written from
SCURVE = PointToPoint(distance=0.05, v_max=0.2, a_max=5.0, j_max=500.0, dwell=0.1, repeats=1)
CYCLE = 0.8


def write_table(path, t, rows, columns=("position",)):
    idx = {"position": 0, "velocity": 1, "acceleration": 2, "jerk": 3}
    lines = ["t," + ",".join(columns)]
    lines += [f"{float(ti)!r}," + ",".join(repr(float(r[idx[c]])) for c in columns) for ti, r in zip(t, rows)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture
def planner(tmp_path):
    """The S-curve cycle sampled every millisecond (the closing row at t = 0.8 s included)."""
    assert SCURVE.cycle_time == pytest.approx(CYCLE)
    t = np.arange(801) * 1e-3
    return t, SCURVE.evaluate(t), tmp_path


@pytest.mark.parametrize("columns, tol", [
    (("position",), (5e-8, 2e-5, 1e-2)),     # 1.1 nm, 3.4 um/s, 0.037 m/s^2
    (("position", "velocity", "acceleration"), (2e-8, 1e-5, 4e-3)),
])
def test_a_sampled_s_curve_comes_back_between_its_rows(planner, columns, tol):
    t, rows, tmp = planner
    tab = TableReference(str(write_table(tmp / "traj.csv", t, rows, columns)), periodic=True)
    tt = np.arange(8000) * 1e-4  # the run's grid, ten samples per row
    got, want = tab.evaluate(tt), SCURVE.evaluate(tt)
    peak = np.max(np.abs(want), axis=0)
    for d in range(3):  # position, velocity, acceleration (the S-curve's jerk steps: no spline has them)
        assert np.max(np.abs(got[:, d] - want[:, d])) <= tol[d] * peak[d], d
    # the columns are one trajectory: each is the derivative of the one above it
    h = 1e-6
    for d in range(3):
        fd = (tab.evaluate(tt[1:-1] + h)[:, d] - tab.evaluate(tt[1:-1] - h)[:, d]) / (2 * h)
        assert np.max(np.abs(fd - got[1:-1, d + 1])) <= 1e-3 * np.max(np.abs(got[:, d + 1])), d
    at_rows = tab.evaluate(t)[:, :len(columns)]  # through the rows, to rounding
    given = rows[:, :len(columns)]
    assert np.all(np.abs(at_rows - given) <= 1e-10 * np.max(np.abs(given), axis=0))


def test_a_periodic_table_repeats_and_says_its_period(planner):
    t, rows, tmp = planner
    tab = TableReference(str(write_table(tmp / "traj.csv", t, rows)), periodic=True)
    assert tab.period == tab.repeat_period == pytest.approx(CYCLE)
    tt = np.linspace(0.0, CYCLE, 333)
    np.testing.assert_allclose(tab.evaluate(tt + 2 * CYCLE), tab.evaluate(tt), atol=1e-9)
    edge = tab.evaluate([CYCLE - 1e-7, CYCLE + 1e-7])  # continuous across the wrap, derivatives too
    assert np.all(np.abs(edge[0, :3] - edge[1, :3]) <= [1e-9, 1e-6, 1e-3])
    p = PADOB().compile(ControlContext(Ts=1e-4, n_samples=100, reference=tab, y0=0.0)).parameters()
    assert p["N"] == 8000 and p["x_sp"] == pytest.approx(0.1, rel=1e-4)


def test_a_table_that_ends_at_rest_rests_and_one_that_ends_moving_is_refused_past_its_end(planner):
    t, rows, tmp = planner
    rest = TableReference(str(write_table(tmp / "traj.csv", t, rows)))
    assert rest.period is None and rest.repeat_period is None
    np.testing.assert_allclose(rest.evaluate([1.0, 5.0]), 0.0, atol=1e-12)
    half = t <= 0.55  # stops in the middle of the move back
    moving = TableReference(str(write_table(tmp / "half.csv", t[half], rows[half])))
    assert moving.evaluate([0.55]).shape == (1, 4)
    with pytest.raises(ValueError, match=r"half.csv ends at t = 0.55 s while still moving: accepted is a run of at "
                                         r"most 0.55 s, a table that ends at rest, or periodic = true"):
        moving.evaluate([0.2, 0.56])


@pytest.mark.parametrize("text, says", [
    ("t,pos\n0,0\n", "column 'pos' is not a column of a reference table: accepted are the columns t, position, "
                     "velocity, acceleration, jerk"),
    ("0,0\n1,1\n", "the first row is numbers, not column names"),
    ("t,velocity\n" + "".join(f"{i},0\n" for i in range(8)), "column 'position' is missing"),
    ("t,position\n" + "".join(f"{i},0\n" for i in range(3)), "has 3 data rows: accepted is a table of at least 6"),
    ("t,position\n" + "".join(f"{i + 1},0\n" for i in range(8)), "row 2, column 't': 1.0 is invalid: accepted is a "
                                                                 "table that starts at t = 0"),
    ("t,position\n0,0\n1,0\n1,0\n2,0\n3,0\n4,0\n", "row 4, column 't': 1.0 s is invalid after 1.0 s: accepted are "
                                                   "strictly increasing times"),
    ("t,position\n0,0\n1,x\n2,0\n3,0\n4,0\n5,0\n", "row 3, column 'position': 'x' is not a finite number"),
])
def test_a_bad_table_is_one_line_naming_the_file_row_and_column(tmp_path, text, says):
    f = tmp_path / "bad.csv"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError) as exc:
        TableReference(str(f))
    msg = str(exc.value)
    assert msg.startswith(str(f)) and says in msg and "\n" not in msg


def test_a_velocity_column_in_other_units_is_refused(planner):
    t, rows, tmp = planner
    mm = rows.copy()
    mm[:, 1] *= 1e3  # mm/s
    f = write_table(tmp / "mm.csv", t, mm, ("position", "velocity"))
    with pytest.raises(ValueError, match=r"column 'velocity' is not the derivative of 'position': at t = .* the "
                                         r"spline of position gives"):
        TableReference(str(f))


def test_a_periodic_table_must_close_its_period(planner):
    t, rows, tmp = planner
    f = write_table(tmp / "open.csv", t[:600], rows[:600])
    with pytest.raises(ValueError, match=r"position = .* m at the last row \(t = 0.599 s\) is invalid for periodic "
                                         r"= true: accepted is the first row's 0.0"):
        TableReference(str(f), periodic=True)


SCENARIO = """name = "tab"
duration = 1.6
[plant]
motor = {{ mass = 2.4, kf = 1.0 }}
forces = [{{ type = "cogging_harmonics", pitch = 0.02, amplitudes = [4.0], phases = [0.3] }},
          {{ type = "friction", fc = 3.0 }}]
[sim]
Ts = 1e-4
[reference]
type = "table"
file = "{file}"
periodic = true
[[controllers]]
name = "PID"
params = {{ kp = 7e6, kd = 28000, ki = 7e7, mass_ff = 2.4 }}
[[controllers]]
name = "PADOB"
params = {{ Mn = 2.4, Bn = 0.0 }}
"""


def test_the_file_is_relative_to_the_scenario_that_names_it(planner, monkeypatch):
    t, rows, tmp = planner
    (tmp / "stage").mkdir()
    write_table(tmp / "stage" / "traj.csv", t, rows)
    (tmp / "stage" / "s.toml").write_text(SCENARIO.format(file="traj.csv"), encoding="utf-8")
    (tmp / "mine").mkdir()
    (tmp / "mine" / "faster.toml").write_text('extends = "../stage/s.toml"\nname = "faster"\n', encoding="utf-8")
    monkeypatch.chdir(tmp / "mine")
    for spec in ("../stage/s.toml", "faster.toml"):
        sc = scenarios.load(spec)
        assert sc.reference.file == str(tmp / "stage" / "traj.csv") and sc.reference.period == pytest.approx(CYCLE)
    # a sweep's workers read the base from a copy elsewhere: the path in the shipped text is absolute
    assert f'file = "{tmp / "stage" / "traj.csv"}"' in resolved("../stage/s.toml").text
    # --set names a file from the working directory
    write_table(tmp / "mine" / "other.csv", t, rows)
    sc = scenarios.load("../stage/s.toml", {"reference.file": "other.csv"})
    assert sc.reference.file == str(tmp / "mine" / "other.csv")
    with pytest.raises(ScenarioError) as exc:
        scenarios.load("../stage/s.toml", {"reference.file": "nope.csv"})
    assert str(exc.value) == (f"../stage/s.toml with --set: reference (table): {tmp / 'mine' / 'nope.csv'}: "
                              "no such file")


def test_padob_runs_on_a_periodic_table_and_learns(planner, monkeypatch):
    t, rows, tmp = planner
    write_table(tmp / "traj.csv", t, rows)
    (tmp / "s.toml").write_text(SCENARIO.format(file="traj.csv"), encoding="utf-8")
    rc, out, err = cli("run", tmp / "s.toml", "-c", "PADOB", "--duration", "3.2", "--quiet",
                       "--json", tmp / "m.json")
    assert rc == 0, err
    import json

    rec = json.loads((tmp / "m.json").read_text())[0]
    per = rec["e_max_per_period_um"]
    assert len(per) == 4 and per[3] < 0.5 * per[0], per  # learning over the table's period
    assert rec["warnings"] == []
