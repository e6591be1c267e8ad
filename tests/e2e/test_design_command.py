"""``linmotor design``: the printed rule and parameters, the JSON by name, the scenario it writes
(loadable, runs), the identified plant as the nominal one, and one-line errors."""

from __future__ import annotations

import json
import re

import pytest

from helpers import ROOT, cli, one_line_error

MY_STAGE = str(ROOT / "docs" / "examples" / "my-stage.toml")


def test_pid_on_the_papers_stage_prints_the_papers_gains():
    r = cli("design", "dcarc-case1-set1", "--controller", "PID")
    assert r.returncode == 0, r.stderr
    for line in ("Kp = 16000 V/m", "Ki = 300000 V/(m s)", "Kd = 50 V/(m/s)", "mass_ff = 0.1 V/(m/s^2)"):
        assert line in r.stdout, r.stdout
    assert "k1 = 0.6 w = 300 1/s, ks = M w = 50 V/(m/s), gamma5 = 0.04 M w^2 = 1000 V/m" in r.stdout
    assert "-240 ± 304.7j" in r.stdout and "-19.94" in r.stdout
    m = re.search(r"crossover ([\d.]+) Hz \(([+-][\d.]+) % of ([\d.]+)\), phase margin ([\d.]+) deg", r.stdout)
    assert m and abs(float(m.group(2))) < 10 and float(m.group(4)) > 30, r.stdout


def test_the_json_holds_the_designed_parameters_by_name(tmp_path):
    from linmotor import design as D, load_scenario

    out = tmp_path / "d.json"
    r = cli("design", MY_STAGE, "-c", "DCARC1", "--bandwidth", "40", "--json", out)
    assert r.returncode == 0, r.stderr
    rec = json.loads(out.read_text())
    want = D.dcarc1(load_scenario(MY_STAGE, controllers=()), 40.0).params
    for k, v in want.items():
        assert rec[k] == v, k
    assert rec["controller"] == "DCARC1" and rec["bandwidth_hz"] == 40.0 and rec["scenario"] == "my-stage"
    assert rec["nominal"]["M"] == pytest.approx(2.4 / 35.0) and rec["nominal"]["delay"] == 1
    loop = rec["loop"]
    assert loop["closed_loop_stable"] and abs(loop["crossover_hz"] / 40.0 - 1) < 0.1 and loop["phase_margin_deg"] >= 30
    assert rec["warnings"] == []
    r = cli("design", "dcarc-case1-set1", "-c", "PID", "--json", "-")
    assert r.returncode == 0 and "Kp = 16000" in r.stderr
    rec = json.loads(r.stdout)
    assert (rec["kp"], rec["ki"], rec["kd"]) == pytest.approx((16000.0, 300000.0, 50.0))


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["PID", "PI-DOB", "PADOB", "DCARC2"])
def test_scenario_out_writes_an_entry_that_loads_and_runs(tmp_path, controller):
    import linmotor as lm

    new = tmp_path / "new.toml"
    r = cli("design", MY_STAGE, "-c", controller, "--bandwidth", "40", "--scenario-out", new, "-q")
    assert r.returncode == 0, r.stderr
    sc = lm.load_scenario(str(new))
    names = [c.name for c in sc.controllers]
    assert names == (["PID"] if controller == "PID" else ["PID", controller])   # the entry of that name replaced
    text = new.read_text()
    assert "designed by `linmotor design`" in text and "crossover of 40 Hz" in text
    want = lm.design.design(controller, lm.load_scenario(MY_STAGE, controllers=()), 40.0).build()
    assert sc.controller(controller) == want
    r = cli("run", new, "-c", controller, "--duration", "0.2")
    assert r.returncode == 0, r.stderr
    assert re.search(rf"^my-stage +{re.escape(controller)} ", r.stdout, flags=re.M), r.stdout


def test_name_adds_a_second_entry(tmp_path):
    import linmotor as lm

    new = tmp_path / "new.toml"
    r = cli("design", MY_STAGE, "-c", "PID", "--bandwidth", "60", "--scenario-out", new, "--name", "PID-60")
    assert r.returncode == 0, r.stderr
    sc = lm.load_scenario(str(new))
    assert [c.name for c in sc.controllers] == ["PID", "PID-60"]
    assert sc.controller("PID").kp == 4000.0    # the file's own entry untouched


def test_an_identified_plant_is_the_nominal_one(tmp_path):
    est = {"units": "N", "kf": 35.0, "mass": 2.52, "viscous": 6.3, "coulomb": 4.2, "bias": 0.8,
           "cogging": None, "Ts": 1e-4}
    f = tmp_path / "motion.json"
    f.write_text(json.dumps(est))
    out = tmp_path / "d.json"
    r = cli("design", MY_STAGE, "-c", "PID", "--bandwidth", "40", "--from-estimate", f, "--json", out)
    assert r.returncode == 0, r.stderr
    rec = json.loads(out.read_text())
    assert rec["mass_ff"] == pytest.approx(2.52 / 35.0) and rec["viscous_ff"] == pytest.approx(6.3 / 35.0)
    assert rec["nominal"]["source"] == f"--from-estimate {f}"
    assert f"nominal plant (--from-estimate {f})" in r.stdout


@pytest.mark.parametrize("args, words", [
    (["-c", "LQR"], ["--controller", "'LQR' is invalid", "PID, DCARC1"]),
    (["-c", "PID", "--bandwidth", "0"], ["--bandwidth", "'0' is invalid", "a frequency > 0"]),
    (["-c", "PID", "--harmonics", "2"], ["--harmonics is invalid for PID", "DCARC1"]),
    (["-c", "PID", "--name", "X"], ["--name is invalid without --scenario-out"]),
    (["-c", "DOB", "--bandwidth", "4000"], ["bandwidth = 4000 Hz is invalid for DOB", "Nyquist"]),
    (["-c", "PID", "--from-estimate", "nonexistent.json"], ["--from-estimate", "nonexistent.json"]),
    (["-c", "PID", "--scenario-out", "-"], ["--scenario-out '-' is invalid", "a file path"]),
    (["-c", "PID", "--from-estimate", ""], ["--from-estimate '': is an empty path"]),
    (["-c", "PID", "--from-estimate", "."], ["--from-estimate .: is a directory, accepted is the JSON file"]),
])
def test_bad_input_is_one_line(tmp_path, args, words):
    r = cli("design", MY_STAGE, *args, cwd=tmp_path)
    assert r.returncode == 2 and one_line_error(r.stderr), r.stderr
    for w in words:
        assert w in r.stderr, r.stderr


@pytest.mark.parametrize("text, words", [
    ("{not json", ["line 1", "the JSON of linmotor identify motion --json"]),
    ('{"units": "N", "kf": 35.0, "viscous": 1.0, "coulomb": 0.0}', ["mass = None is invalid"]),
    ('{"units": "furlongs", "mass": 1.0}', ["units = 'furlongs' is invalid"]),
])
def test_a_bad_estimate_file_is_one_line(tmp_path, text, words):
    f = tmp_path / "motion.json"
    f.write_text(text)
    r = cli("design", MY_STAGE, "-c", "PID", "--from-estimate", f)
    assert r.returncode == 2 and one_line_error(r.stderr), r.stderr
    assert str(f) in r.stderr
    for w in words:
        assert w in r.stderr, r.stderr


@pytest.mark.slow
def test_the_chain_on_a_stage_of_its_own(tmp_path):
    """Simulated experiment -> identify into the user's scenario (--base) -> design on the updated
    scenario -> analyze -> run, on the 2.4 kg, kf = 35 N/A, 10 kHz stage: the plant identified within
    1 % and carried into the scenario with the user's reference and delay kept, the designed loop
    within 10 % of the requested crossover with a phase margin of 30 degrees or more, the run exits 0."""
    import linmotor as lm

    log, est, new, designed, ana = (tmp_path / n for n in ("exc.csv", "est.json", "new.toml", "designed.toml",
                                                           "ana.json"))
    r = cli("experiment", "excitation", MY_STAGE, "--speeds", "0.0537,0.1063,0.2091", "--stroke", "0.05",
            "--out", log, "-q")
    assert r.returncode == 0, r.stderr
    r = cli("identify", "motion", log, "--kf", "35", "--pitch", "0.024", "--harmonics", "3", "--json", est,
            "--base", MY_STAGE, "--scenario-out", new, "-q")
    assert r.returncode == 0, r.stderr
    e = json.loads(est.read_text())
    truth = {"mass": 2.4, "viscous": 6.0, "coulomb": 4.0, "bias": 0.8}
    for k, v in truth.items():
        assert abs(e[k] / v - 1) < 0.01, (k, e[k])
    sc = lm.load_scenario(str(new))
    plant = sc.stage.plant
    friction = next(f for f in plant.forces if type(f).__name__ == "Friction")
    for got, (k, v) in zip((plant.motor.mass, plant.motor.viscous, friction.fc, plant.external.bias), truth.items()):
        assert got == pytest.approx(e[k], rel=1e-9) and abs(got / v - 1) < 0.01, k   # the identified values
    base = lm.load_scenario(MY_STAGE)
    assert sc.reference == base.reference and sc.stage.actuator == base.stage.actuator
    r = cli("design", new, "-c", "DCARC1", "--bandwidth", "50", "--scenario-out", designed, "--json", "-", "-q")
    assert r.returncode == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["nominal"]["M"] == pytest.approx(e["mass"] / 35.0, rel=1e-9)   # the identified plant is nominal
    assert rec["nominal"]["delay"] == 1                                       # the user's delay kept
    r = cli("analyze", designed, "-c", "DCARC1", "--json", ana)
    assert r.returncode == 0, r.stderr
    loop = json.loads(ana.read_text())[0]
    assert loop["closed_loop_stable"] and abs(loop["crossover_hz"] / 50.0 - 1) < 0.1, loop
    assert loop["phase_margin_deg"] >= 30, loop
    r = cli("run", designed, "-c", "DCARC1", "--duration", "0.5")
    assert r.returncode == 0, r.stderr


def test_harmonics_in_a_scenario_sizes_the_vectors_or_names_all_four(tmp_path):
    f = tmp_path / "q2.toml"
    f.write_text('extends = "dcarc-case1-set1"\n[[controllers]]\nname = "DCARC1"\nparams = { harmonics = 2 }\n')
    r = cli("validate", f)
    assert r.returncode == 0, r.stderr
    import linmotor as lm

    c = lm.load_scenario(str(f)).controller("DCARC1")
    assert len(c.theta0) == len(c.theta_min) == len(c.theta_max) == len(c.gamma) == 8
    f.write_text('extends = "dcarc-case1-set1"\n[[controllers]]\nname = "DCARC1"\n'
                 'params = { harmonics = 2, gamma = [1, 10, 10, 100, 100, 100, 100, 100, 100, 1000] }\n')
    r = cli("validate", f)
    assert r.returncode == 2 and one_line_error(r.stderr), r.stderr
    for w in ("controllers[0] (DCARC1)", "harmonics = 2 is invalid with the gamma given",
              "theta0, theta_min, theta_max and gamma", "got theta0 8, theta_min 8, theta_max 8, gamma 10"):
        assert w in r.stderr, r.stderr


def test_a_bandwidth_the_loop_cannot_carry_is_warned(tmp_path):
    """At 500 Hz on the paper's 5 kHz stage the sampling leaves less than 30 degrees of phase margin:
    the design is still printed and written, with a warning on stderr and in the JSON."""
    out = tmp_path / "d.json"
    r = cli("design", "dcarc-case1-set1", "-c", "PID", "--bandwidth", "500", "--json", out)
    assert r.returncode == 0, r.stderr
    assert "linmotor: warning: the designed loop's phase margin is" in r.stderr and "lower --bandwidth" in r.stderr
    rec = json.loads(out.read_text())
    assert rec["loop"]["phase_margin_deg"] < 30 and any("phase margin" in w for w in rec["warnings"])
