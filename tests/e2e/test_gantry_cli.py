"""`linmotor run` of a gantry scenario and `linmotor reproduce gantry`: the contour table, --json records,
the --out set, the one-line errors; on gantry-circle at 1 m/s the three controllers' contour RMS."""

from __future__ import annotations

import json

import pytest

from helpers import cli, one_line_error


@pytest.mark.slow
def test_run_gantry_circle_prints_the_contour_table_and_writes_the_records(tmp_path):
    out = tmp_path / "o"
    rc, stdout, err = cli("run", "gantry-circle", "--duration", "0.4", "-c", "PID", "-c", "CCC-DCARC1",
                          "--json", tmp_path / "r.json", "--out", out, "-q")
    assert rc == 0, err
    head = stdout.splitlines()[0].split()
    assert head[:4] == ["scenario", "controller", "contour_max_um", "contour_rms_um"]
    recs = json.loads((tmp_path / "r.json").read_text())
    assert [r["controller"] for r in recs] == ["PID", "CCC-DCARC1"]
    for r in recs:
        assert r["duration_s"] == pytest.approx(0.4) and r["warnings"] == [] and r["status"] == "ok"
        assert 0.0 < r["contour_rms_um"] <= r["contour_max_um"]
        assert r["x_e_max_um"] > 0.0 and r["y_e_max_um"] > 0.0
    for f in ("gantry_circle_xy.png", "gantry_circle_xy.svg", "gantry_circle_contour.png", "gantry_circle_pid_x.npz",
              "gantry_circle_ccc_dcarc1_y.npz", "metrics.json", "metrics.csv", "report.html"):
        assert (out / f).is_file(), f
    assert "magnified ×" in (out / "report.html").read_text(encoding="utf-8")


def test_a_gantry_run_that_ends_inside_the_start_ramp_has_no_steady_contour_measures(tmp_path):
    """gantry-circle ramps up to 1 m/s over its first 0.2 s (5 m/s^2): a 0.15 s run has no steady part."""
    rc, stdout, err = cli("run", "gantry-circle", "-c", "PID", "--duration", "0.15", "--json", tmp_path / "r.json", "-q")
    assert rc == 0, err
    rec = json.loads((tmp_path / "r.json").read_text())[0]
    assert rec["contour_max_steady_um"] is None and rec["contour_rms_steady_um"] is None
    assert 0.0 < rec["contour_rms_um"] <= rec["contour_max_um"] and rec["status"] == "ok"
    assert "contour_max_steady_um" not in stdout.splitlines()[0] and "gantry-circle" in stdout


@pytest.mark.parametrize("args, says", [
    (("--set", "path.speed=-1"), "path.speed: Input should be greater than 0; got -1"),
    (("-c", "LQR"), "controller = 'LQR' is invalid for scenario 'gantry-circle'"),
    (("--set", "axes[X].plant.motor.kf=0"), "axes[0] (X): plant.motor.kf: kf = 0.0 is invalid"),
])
def test_a_bad_gantry_run_is_one_line_and_exit_2(args, says):
    rc, _, err = cli("run", "gantry-circle", *args)
    assert rc == 2 and one_line_error(err) and says in err, err


def test_on_gantry_circle_at_1_m_s_the_contour_loop_beats_per_axis_dcarc1_which_beats_per_axis_pid(tmp_path):
    rc, _, err = cli("run", "gantry-circle", "-c", "PID", "-c", "DCARC1", "-c", "CCC-DCARC1", "--json",
                     tmp_path / "r.json", "-q")
    assert rc == 0, err
    recs = json.loads((tmp_path / "r.json").read_text())
    rms = {r["controller"]: r["contour_rms_um"] for r in recs}
    assert rms["CCC-DCARC1"] < rms["DCARC1"] < rms["PID"], rms
    for r in recs:  # 0.2 s ramp, then three laps of 2 pi 0.05 / 1 s
        assert len(r["contour_max_per_rev_um"]) == 3 == len(r["contour_rms_per_rev_um"])
        assert max(r["contour_max_per_rev_um"]) <= r["contour_max_steady_um"] <= r["contour_max_um"]
        assert "contour_corner_max_um" not in r


@pytest.mark.slow
def test_reproduce_gantry_writes_every_case(tmp_path):
    rc, stdout, err = cli("reproduce", "gantry", "--duration", "0.3", "--out", tmp_path / "g", "--json",
                          tmp_path / "g.json", "-q")
    assert rc == 0, err
    recs = json.loads((tmp_path / "g.json").read_text())
    assert {r["paper"] for r in recs} == {"gantry"} and len(recs) == 20
    assert {r["scenario"] for r in recs} == {"gantry-circle", "gantry-circle (path.speed = 0.5)", "gantry-corner",
                                           "gantry-corner (corners blended, radius 5 mm)", "gantry-hframe"}
    assert "contour_rms_um" in stdout.splitlines()[0]
    for stem in ("gantry_circle_1mps_xy", "gantry_circle_0p5mps_contour", "gantry_corner_xy", "gantry_corner_blended_xy",
                 "gantry_hframe_xy"):
        assert (tmp_path / "g" / "gantry" / f"{stem}.png").is_file(), stem


def test_a_gantry_run_that_leaves_its_travel_is_exit_1_naming_the_axis(tmp_path):
    rc, stdout, err = cli("run", "gantry-circle", "-c", "PID", "--set", "sim.travel=0.01", "--json", tmp_path / "d.json")
    assert rc == 1
    assert "axis Y: simulation of 'PID' diverged" in err and "left the travel range" in err
    (rec,) = json.loads((tmp_path / "d.json").read_text())
    assert rec["status"].startswith("axis Y: simulation of 'PID' diverged")
    assert stdout.splitlines()[0].split()[-1] == "status"


def test_show_resolves_a_gantry_scenario_that_validate_reads_back(tmp_path):
    rc, text, err = cli("show", "gantry-corner", "--set", "path.speed=0.1")
    assert rc == 0, err
    f = tmp_path / "corner.toml"
    f.write_text(text)
    rc, out, err = cli("validate", f)
    assert rc == 0 and "OK: gantry scenario 'gantry-corner' (stacked), 4 controller(s)" in out, err
    from linmotor.gantry import scenario as GS

    assert GS.load(str(f)).path == GS.load("gantry-corner", {"path.speed": 0.1}).path
    rc, out, _ = cli("list")
    assert "gantry-circle" in out and "gantry-corner" in out


def test_a_one_axis_command_refuses_a_gantry_scenario_in_one_line():
    rc, _, err = cli("analyze", "gantry-circle")
    assert rc == 2 and one_line_error(err)
    assert "'gantry-circle' is invalid for analyze: it is a gantry scenario" in err
