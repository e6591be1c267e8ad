"""The two-axis gantry: paths and their contour error, the stacked arrangement against one-axis runs
(bit for bit), the steady contour error of two identical PID axes on a circle against the formula, the
cross-coupled contour loop, the scenario files and their errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from linmotor import scenarios
from linmotor.errors import ScenarioError
from linmotor.gantry import scenario as GS
from linmotor.gantry.metrics import record, table_text
from linmotor.gantry.path import Blended, Circle, Ellipse, Figure8, Polyline
from linmotor.sim import simulate

PLANT = '''
[axes.plant]
units = "V"
motor = { mass = 0.1, viscous = 0.2, kf = 69.0, payload = 0.0 }
forces = [
  { type = "cogging_harmonics", pitch = 0.05, amplitudes = [0.02, 0.04, 0.03, 0.006, 0.004], phases = [0.3, 1.0, 2.0, 0.7, 1.9] },
  { type = "friction", fc = 0.1 },
]
external = { bias = 0.02 }
x0 = 0.15

[axes.encoder]
resolution = 0.5e-6

[[axes.controllers]]
name = "PID"

[[axes.controllers]]
name = "DCARC1"
'''


def _write(tmp_path: Path, path: str, arrangement: str = "stacked", extra: str = "") -> str:
    text = f'''name = "g"
duration = 0.3
arrangement = "{arrangement}"
[sim]
Ts = 2e-4
substeps = 10
[path]
{path}
[[axes]]
name = "X"
stator_mass = 6.9
{PLANT}
[[axes]]
name = "Y"
{PLANT}
[[controllers]]
name = "PID"
[[controllers]]
name = "DCARC1"
{extra}
'''
    f = tmp_path / "g.toml"
    f.write_text(text)
    return str(f)


def test_circle_rows_are_the_derivatives_of_each_other_and_on_the_circle():
    c = Circle(0.05, 1.0, center=(0.1, 0.15), accel=5.0, direction="cw", start_angle=0.3)
    t = np.arange(0.0, 0.6, 1e-5)
    steady = np.abs(t - c.steady_from) > 1e-3
    for r in c.rows(t):
        for j in range(3):
            d = np.gradient(r[:, j], t) - r[:, j + 1]
            assert np.abs(d[steady][5:-5]).max() < 1e-5 * max(1.0, np.abs(r[:, j + 1]).max())
    rx, ry = c.rows(t)
    eps, near = c.contour(rx[:, 0], ry[:, 0])
    assert np.abs(eps).max() < 1e-15
    assert rx[0, 1] == 0.0 and ry[0, 1] == 0.0  # from rest
    # 1 mm outside a clockwise circle is to the left of the direction of travel
    eps, near = c.contour(np.array([0.1 + 0.051]), np.array([0.15]))
    assert eps[0] == pytest.approx(1e-3) and near[0] == pytest.approx([0.15, 0.15])


def test_polyline_stops_at_each_corner_and_its_contour_error_is_the_distance_to_the_nearest_segment():
    sq = Polyline(((0, 0), (0.1, 0), (0.1, 0.1), (0, 0.1), (0, 0)), speed=0.2, accel=2.0)
    assert sq.total == pytest.approx(4 * (0.1 / 0.2 + 0.2 / 2.0))
    t_corner = 0.1 / 0.2 + 0.2 / 2.0
    rx, ry = sq.rows(np.array([t_corner, sq.total + 1.0]))
    assert rx[0, 0] == pytest.approx(0.1) and rx[0, 1] == pytest.approx(0.0, abs=1e-12)
    assert (rx[1, 0], ry[1, 0]) == (0.0, 0.0)
    eps, near = sq.contour(np.array([0.05, 0.05, 0.11]), np.array([0.01, -0.01, 0.05]))
    assert eps == pytest.approx([0.01, -0.01, -0.01])
    assert near[2] == pytest.approx([0.1, 0.05])
    assert len(sq.corner_points()) == 4
    with pytest.raises(ValueError, match="points\\[1\\]"):
        Polyline(((0, 0), (0, 0)), speed=0.2, accel=2.0)


@pytest.mark.parametrize("moving", ["X", "Y"])
def test_a_stacked_axis_whose_other_axis_holds_still_is_the_one_axis_run_with_the_added_mass(tmp_path, moving):
    end = "[0.19, 0.15]" if moving == "X" else "[0.15, 0.19]"
    spec = _write(tmp_path, f'type = "line"\npoints = [[0.15, 0.15], {end}]\nspeed = 0.2\naccel = 2.0')
    g = GS.load(spec)
    carried = GS.carried_mass(g.config.axes[0])
    assert carried == pytest.approx(0.1 * 69.0 + 6.9)
    assert g.stages["Y"].plant.motor.total_mass == 6.9 + carried
    for ctl in ("PID", "DCARC1"):
        res = g.run(ctl)
        for i, axis in enumerate(("X", "Y")):
            added = carried if axis == "Y" else 0.0
            one = scenarios.load("dcarc-case1-set1", {"plant.motor.payload": added, "plant.x0": 0.15,
                                                       "sim.substeps": g.options.substeps})
            want = simulate(one.stage, one.controller(ctl), g.references[i], 0.3, one.options)
            got = res.axes[axis]
            assert np.array_equal(got.state, want.state), (ctl, axis)
            assert np.array_equal(got.u, want.u) and np.array_equal(got.y, want.y), (ctl, axis)
            assert all(np.array_equal(got.signals[k], want.signals[k]) for k in want.signals)
        still = res.axes["Y" if moving == "X" else "X"]
        assert np.ptp(still.ref[:, 0]) == 0.0  # the other axis is told to hold still


def _identical_axes(tmp_path, kp, ki, kd, m, b, r, v):
    axis = f'''
[axes.plant]
units = "N"
motor = {{ mass = {m}, viscous = {b}, kf = 1.0 }}
x0 = {r}
[axes.encoder]
resolution = 0.0
[axes.actuator]
u_max = 1e9
[[axes.controllers]]
name = "PD"
preset = "PID"
params = {{ kp = {kp}, ki = {ki}, kd = {kd}, mass_ff = 0.0, viscous_ff = 0.0, coulomb_ff = 0.0 }}
'''
    text = f'''name = "two-identical"
duration = 1.0
arrangement = "split"
[sim]
Ts = 2e-4
substeps = 10
[path]
type = "circle"
radius = {r}
speed = {v}
center = [0.0, 0.0]
[[axes]]
name = "X"
{axis}
[[axes]]
name = "Y"
{axis.replace(f"x0 = {r}", "x0 = 0.0")}
[[controllers]]
name = "PD"
'''
    f = tmp_path / "two.toml"
    f.write_text(text)
    return str(f)


def test_two_identical_pid_axes_on_a_circle_have_the_steady_contour_error_of_their_closed_loop_response(tmp_path):
    """Both axes follow r e^{j w k Ts} through the same sampled loop H(z): the tool runs a circle of
    radius |H(e^{j w Ts})| r, so eps_c = r (1 - |H|) (counter-clockwise, left = inside, positive)."""
    from scipy.signal import cont2discrete

    kp, ki, kd, m, b, r, v = 2e5, 1e7, 1500.0, 5.0, 10.0, 0.01, 0.2
    g = GS.load(_identical_axes(tmp_path, kp, ki, kd, m, b, r, v))
    res = g.run("PD")
    Ts, w = 2e-4, v / r
    num, den, _ = cont2discrete(([1.0], [m, b, 0.0]), Ts, method="zoh")
    z = np.exp(1j * w * Ts)
    pd = np.polyval(np.ravel(num), z) / np.polyval(den, z)
    ci = ki * Ts * z / (z - 1.0)
    h = pd * (kp + ci + kd * 1j * w) / (1.0 + pd * (kp + ci + kd * (1.0 - 1.0 / z) / Ts))
    want = r * (1.0 - abs(h))
    eps, _ = res.contour()
    last = res.t >= res.t[-1] - 2 * math.pi / w
    assert abs(want) > 1e-7  # a contour error the test can see (not zero by symmetry)
    assert np.abs(eps[last] - want).max() < 1e-4 * abs(want), (want, eps[last].min(), eps[last].max())


def test_the_contour_loop_lowers_the_contour_error_and_records_its_estimate(tmp_path):
    spec = _write(tmp_path, 'type = "circle"\nradius = 0.02\nspeed = 0.4\ncenter = [0.13, 0.15]\naccel = 4.0',
                  extra='[[controllers]]\nname = "CCC"\naxes = "PID"\n'
                        'contour = { kp = 300000.0, kd = 1000.0, mass_x = 0.1, mass_y = 0.3 }')
    g = GS.load(spec)
    plain, ccc = g.run("PID"), g.run("CCC")
    rp, rc = record(plain), record(ccc)
    assert rc["contour_rms_um"] < rp["contour_rms_um"]
    eps, _ = ccc.contour()
    # the loop's estimate (measured position, frame at the desired point) follows the exact contour error
    est = ccc.contour_record["eps_hat"]
    assert np.abs(est - eps).max() < 2e-6
    assert plain.contour_record == {}
    text = table_text([rp, rc])
    assert "contour_rms_um" in text.splitlines()[0] and "CCC" in text


def test_builtin_gantry_scenarios_load_and_name_their_controllers():
    assert {"gantry-circle", "gantry-corner"} <= set(GS.builtin_names())
    for name in ("gantry-circle", "gantry-corner"):
        g = GS.load(name)
        assert [c.name for c in g.controllers] == ["PID", "DCARC1", "DCARC1-raw", "CCC-DCARC1"]
        assert g.arrangement == "stacked"
        assert g.stages["Y"].plant.motor.total_mass == pytest.approx(0.3 * 69.0)
        assert GS.is_gantry(name) and not GS.is_gantry("dcarc-case1-set1")
    assert set(GS.builtin_names()).isdisjoint(scenarios.builtin_names())


@pytest.mark.parametrize("sets, match", [
    ({"axes[0].plant.motor.mass": -1.0}, r"axes\[0\] \(X\): plant.motor: mass = -1.0 is invalid"),
    ({"axes[Y].stator_mass": -2.0}, r"axes\[1\]\.stator_mass: Input should be greater than or equal to 0"),
    ({"path.radius": "big"}, r"path\.radius: Input should be a valid number"),
    ({"controllers[CCC-DCARC1].axes": "LQR"}, r"controllers\[3\] \(CCC-DCARC1\)\.axes: 'LQR' is invalid: axes\[0\] "
                                              r"\(X\) has no controller of that name; accepted is one of PID, DCARC1"),
    ({"controllers[CCC-DCARC1].contour.kp": -1.0}, r"contour: kp = -1.0 is invalid: accepted is a finite number >= 0"),
    ({"arrangement": "hanging"}, r"arrangement: Input should be 'stacked', 'split' or 'dual-drive'; got 'hanging'"),
])
def test_a_bad_gantry_value_is_one_line_naming_its_key(sets, match):
    with pytest.raises(ScenarioError, match=match) as exc:
        GS.load("gantry-circle", sets)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("path", [Ellipse(0.05, 0.03, 0.5, center=(0.1, 0.15), accel=5.0),
                                  Figure8(0.05, 0.5, center=(0.1, 0.15), accel=5.0, direction="cw")])
def test_a_sampled_curve_has_analytic_rows_and_the_distance_of_a_point_off_its_normal(path):
    t = np.arange(0.0, 1.2, 1e-5)
    steady = np.abs(t - path.steady_from) > 1e-3
    rx, ry = path.rows(t)
    for r in (rx, ry):
        for j in range(3):
            d = np.gradient(r[:, j], t) - r[:, j + 1]
            assert np.abs(d[steady][5:-5]).max() < 1e-5 * max(1.0, np.abs(r[:, j + 1]).max())
    tan, nrm, _ = path.frame(t[::97])
    on = np.column_stack((rx[::97, 0], ry[::97, 0]))
    assert np.abs(path.contour(on[:, 0], on[:, 1])[0]).max() < 1e-9
    off = on + 1e-4 * nrm  # 0.1 mm to the left (away from the figure-eight's crossing)
    far = np.hypot(on[:, 0] - 0.1, on[:, 1] - 0.15) > 2e-3
    eps = path.contour(off[:, 0], off[:, 1])[0]
    assert np.abs(eps[far] - 1e-4).max() < 1e-9


def test_the_same_pid_on_unequal_axes_draws_the_circle_out_of_round(tmp_path):
    """Stacked, Y carries X (three times X's moving mass) under the same PID: the axes' lags differ and
    the tool leaves the circle by an amount that changes along it (the elliptic distortion), far more
    than two equal axes (split) do."""
    swing = {}
    for arr in ("stacked", "split"):
        d = tmp_path / arr
        d.mkdir()
        g = GS.load(_write(d, 'type = "ellipse"\na = 0.02\nb = 0.02\nspeed = 0.4\ncenter = [0.13, 0.15]\n'
                              'accel = 4.0', arrangement=arr))
        assert isinstance(g.path, Ellipse)
        r = g.run("PID")
        eps, _ = r.contour()
        swing[arr] = np.ptp(eps[r.t > g.path.steady_from + 0.02])
    assert swing["stacked"] > 5 * swing["split"], swing


def test_a_blended_square_runs_its_arcs_at_speed_squared_over_radius_and_its_contour_error_is_exact():
    sq = Blended(((0.15, 0.15), (0.25, 0.15), (0.25, 0.25), (0.15, 0.25), (0.15, 0.16)), speed=0.2, accel=2.0,
                 radius=0.005)
    assert sq.length == pytest.approx(0.1 - 0.005 + 2 * (0.1 - 0.01) + 0.09 - 0.005 + 3 * (0.5 * math.pi * 0.005))
    t = np.arange(0.0, sq.total, 1e-5)
    rx, ry = sq.rows(t)
    for r in (rx, ry):
        assert np.abs(np.gradient(r[:, 0], t) - r[:, 1])[1:-1].max() < 1e-4
        smooth = np.abs(np.diff(r[:, 2], prepend=r[0, 2])) < 1e-3  # away from the acceleration's steps
        smooth &= np.roll(smooth, 1) & np.roll(smooth, -1)
        assert np.abs(np.gradient(r[:, 1], t) - r[:, 2])[smooth][1:-1].max() < 1e-4
    assert np.hypot(rx[:, 2], ry[:, 2]).max() == pytest.approx(0.2 ** 2 / 0.005)
    tan, nrm, kappa = sq.frame(t[::37])
    on = np.column_stack((rx[::37, 0], ry[::37, 0]))
    assert np.abs(sq.contour(on[:, 0], on[:, 1])[0]).max() < 1e-15
    for off in (1e-4, -1e-4):
        q = on + off * nrm
        assert np.abs(sq.contour(q[:, 0], q[:, 1])[0] - off).max() < 1e-12
    assert len(sq.corner_points()) == 3
    with pytest.raises(ValueError, match="radius = 0.2 is invalid"):
        Blended(((0, 0), (0.1, 0), (0.1, 0.1)), speed=0.2, accel=2.0, radius=0.2)


def test_gantry_corner_with_blended_corners_loads_from_its_keys():
    g = GS.load("gantry-corner", {"path.corners": "blended", "path.radius": 0.005,
                                  "path.points": [[0.15, 0.15], [0.25, 0.15], [0.25, 0.25], [0.15, 0.25], [0.15, 0.16]]})
    assert isinstance(g.path, Blended) and g.path.radius == 0.005
    with pytest.raises(ScenarioError, match="path \\(line\\): corners = 'blended' with radius = None"):
        GS.load("gantry-corner", {"path.corners": "blended"})


def _hframe(tmp_path, same_drives: bool, path: str, friction: str = '{ type = "friction", fc = 0.2 }') -> str:
    text = (GS.builtin_dir() / "gantry-hframe.toml").read_text()
    if same_drives:
        text = text.replace("phases = [2.0, 0.4, 1.3, 0.9, 2.6]", "phases = [1.1, 2.4, 0.5, 1.5, 0.2]")
    text = text.replace('{ type = "friction", fc = 0.2 }', friction)
    head, rest = text.split("[path]", 1)
    rest = rest.split("# ---- X:", 1)[1]
    f = tmp_path / "h.toml"
    f.write_text(head + "[path]\n" + path + "\n\n# ---- X:" + rest)
    return str(f)


def test_a_symmetric_h_frame_moves_its_two_y_drives_as_one_axis_of_half_the_frame_s_mass(tmp_path):
    """X held at the beam's middle, the same drives and controllers: y1 = y2 at every sample, no yaw, and
    each drive is the one-axis run carrying half of the frame (the movers, the beam, the carriage)."""
    line = 'type = "line"\npoints = [[0.15, 0.15], [0.15, 0.19]]\nspeed = 0.2\naccel = 2.0'
    smooth = '{ type = "friction", fc = 0.2, model = "smooth" }'
    g = GS.load(_hframe(tmp_path, True, line, smooth), {"duration": 0.3})
    assert g.axis_names == ("X", "Y1", "Y2")
    res = g.run("PID")
    y1, y2 = res.axes["Y1"], res.axes["Y2"]
    assert np.array_equal(y1.state, y2.state) and np.array_equal(y1.u, y2.u)
    half = 0.5 * (2 * 6.9 + 6.9 + 6.9)  # the movers, the beam (6.9 kg) and the X carriage, shared by two drives
    one = scenarios.load("dcarc-case1-set1", {"plant.motor.payload": half - 6.9, "plant.x0": 0.15,
                                              "sim.substeps": g.options.substeps,
                                              "plant.forces[1].fc": 0.2, "plant.forces[1].model": "smooth",
                                              "plant.forces[0].phases": [1.1, 2.4, 0.5, 1.5, 0.2]})
    ctl = g.axis_controllers["Y1"]["PID"]
    want = simulate(one.stage, ctl, g.references[1], 0.3, one.options)
    np.testing.assert_allclose(y1.state, want.state, rtol=0, atol=1e-12)
    assert np.abs(y1.x - 0.15).max() > 0.03  # it moved


def test_the_sync_loop_holds_the_two_y_drives_together_on_the_h_frame(tmp_path):
    g = GS.load("gantry-hframe", {"duration": 0.8})
    free, held = record(g.run("DCARC1")), record(g.run("DCARC1-sync"))
    assert held["sync_rms_um"] < 0.6 * free["sync_rms_um"], (free["sync_rms_um"], held["sync_rms_um"])
    both = record(g.run("CCC-DCARC1-sync"))
    assert both["contour_rms_um"] < held["contour_rms_um"]
    assert {"y1_e_rms_um", "y2_e_rms_um", "sync_max_um"} <= set(both) and "y_e_rms_um" not in both
    with pytest.raises(ScenarioError, match="arrangement = 'dual-drive': accepted is X, Y1, Y2"):
        GS.load("gantry-hframe", {"axes[2].name": "Y"})
    with pytest.raises(ScenarioError, match=r"controllers\[1\] \(DCARC1\)\.sync: is invalid for arrangement"):
        GS.load("gantry-circle", {"controllers[1].sync": {"kp": 1.0}})


def _s_curve_table(path: Path) -> Path:
    tau = np.linspace(0.0, 1.0, 101)
    s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5  # from rest to rest
    x, y = 0.15 + 0.04 * s, 0.15 + 0.02 * np.sin(np.pi * s)
    path.write_text("t,x,y\n" + "\n".join(f"{a:.17g},{b:.17g},{c:.17g}" for a, b, c in zip(tau, x, y)) + "\n")
    return path


def test_a_table_path_is_its_quintic_spline_and_its_contour_error_the_distance_to_the_sampled_curve(tmp_path):
    from linmotor.gantry.path import TablePath

    tp = TablePath(str(_s_curve_table(tmp_path / "s.csv")))
    t = np.arange(0.0, 1.2, 1e-5)
    rx, ry = tp.rows(t)
    inside = t < 1.0 - 1e-3
    for r in (rx, ry):
        for j in range(3):
            d = np.gradient(r[:, j], t) - r[:, j + 1]
            assert np.abs(d[inside][2:-2]).max() < 1e-4 * max(1.0, np.abs(r[:, j + 1]).max())
    assert rx[-1, 0] == pytest.approx(0.19) and rx[-1, 1] == 0.0 and ry[-1, 0] == pytest.approx(0.15, abs=1e-12)
    tan, nrm, _ = tp.frame(t[::101])
    on = np.column_stack((rx[::101, 0], ry[::101, 0]))
    assert np.abs(tp.contour(on[:, 0], on[:, 1])[0]).max() < 1e-8
    moving = np.hypot(rx[::101, 1], ry[::101, 1]) > 1e-3
    off = on + 1e-4 * nrm
    assert np.abs(tp.contour(off[:, 0], off[:, 1])[0][moving] - 1e-4).max() < 1e-8
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,1\n")
    with pytest.raises(ValueError, match="header \\['t', 'x'\\] is invalid: accepted is t, x, y"):
        TablePath(str(bad))


def test_a_gantry_file_names_its_table_relative_to_itself(tmp_path):
    _s_curve_table(tmp_path / "s.csv")
    spec = _write(tmp_path, 'type = "table"\nfile = "s.csv"')
    g = GS.load(spec, {"duration": 0.2})
    assert record(g.run("PID"))["contour_max_um"] > 0.0
