"""What README.md and docs/cli.md promise a new user, one test per promise."""

from __future__ import annotations

import json
import os
import pickle
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from linmotor import cli, scenarios
from linmotor.sim import Result

from helpers import ROOT

README_STAGE = """
name = "my-stage"
duration = 1.0
[sim]
Ts = 1e-4
[plant]
motor = { mass = 3.0, viscous = 8.0, payload = 1.5, kf = 20.0 }
forces = [{ type = "friction", fc = 6.0, fs = 3.0, vs = 0.005 }]
external = { bias = 2.0, amplitude = 0.5, frequency = 3.0 }
[encoder]
resolution = 0.1e-6
velocity_cutoff = 1500.0
[actuator]
u_max = 10.0
[reference]
type = "sinusoid"
amplitude = 0.05
omega = 6.0
[[controllers]]
name = "PID"
params = { kp = 36000.0, kd = 112.0, ki = 675000.0 }
"""


def run(*args, stdin: str | None = None, env: dict | None = None, timeout: float = 120):
    """The command as a user runs it: a subprocess; (exit code, stdout, stderr)."""
    p = subprocess.run([sys.executable, "-m", "linmotor", *map(str, args)], input=stdin, capture_output=True,
                       text=True, timeout=timeout, env={**os.environ, **(env or {})}, cwd=ROOT)
    return p.returncode, p.stdout, p.stderr


def one_line_error(err: str) -> bool:
    return err.count("\n") == 1 and err.startswith("linmotor: error: ") and "Traceback" not in err


# ---- 2. validate finds what run would reject ----------------------------------------------------

@pytest.mark.parametrize("spec, sets, needle", [
    ("stage", ["sim.Ts=4e-4"], "encoder: velocity_cutoff = 1500.0 Hz is invalid at Ts = 0.0004 s"),
    ("padob-case1", ["sim.Ts=3e-4"], "period"),
    ("padob-case1", ["reference.omega=3.0"], "period"),
    ("padob-case1", ["controllers[DOB].params.q_bandwidth=3000.0"], "q_bandwidth = 3000.0 Hz is invalid"),
    ("padob-case1", ["controllers[PADOB].params.learning_cutoff=2600.0"], "learning_cutoff = 2600.0 Hz is invalid"),
    ("demo", ["sim.Ts=10.0"], "Ts = 10.0 s is invalid for duration = 2.0 s"),
])
def test_validate_rejects_what_run_rejects_before_running(tmp_path, spec, sets, needle):
    if spec == "stage":
        spec = tmp_path / "stage.toml"
        spec.write_text(README_STAGE)
    opts = [a for s in sets for a in ("--set", s)]
    for cmd in (["validate", spec, *opts], ["run", spec, *opts, "--out", tmp_path / "out"]):
        rc, out, err = run(*cmd)
        assert rc == 2 and one_line_error(err) and needle in err, (cmd, rc, err)
        assert "controllers[" in err or "encoder" in err or "sim" in err  # the key path is named
    assert not (tmp_path / "out").exists()  # nothing ran, nothing was written


def test_run_with_duration_is_checked_like_validate():
    rc, out, err = run("run", "padob-case1", "--controller", "PADOB", "--duration", "1e7")
    assert rc == 2 and one_line_error(err) and "GB of memory" in err


def test_an_unexpected_error_is_one_line_and_asks_for_a_report(monkeypatch, capsys):
    def boom(args):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr("linmotor.commands.list.cmd_list", boom)
    assert cli.main(["list"]) == 1
    err = capsys.readouterr().err
    assert one_line_error(err) and "please report" in err and "ZeroDivisionError" in err


# ---- 3. outputs get the umask's mode ---------------------------------------------------------

def test_outputs_get_the_mode_of_an_ordinary_file(tmp_path):
    out = tmp_path / "out"
    p = subprocess.run(f"umask 022 && {sys.executable} -m linmotor run demo --duration 0.1 -q --out {out} "
                       f"--json {tmp_path / 'r.json'}", shell=True, capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    files = [f for f in out.iterdir()] + [tmp_path / "r.json"]
    assert {f.suffix for f in files} >= {".html", ".json", ".csv", ".png", ".svg", ".npz"}
    for f in files:
        assert stat.S_IMODE(f.stat().st_mode) == 0o644, f
    assert stat.S_IMODE(out.stat().st_mode) == 0o755


# ---- 4. assumptions ship with the package -------------------------------------------------------

def test_assumptions_are_package_data_and_speak_of_the_project_only(tmp_path):
    from linmotor.report.html import find_assumptions

    here = os.getcwd()
    try:
        os.chdir(tmp_path)  # no docs/ around
        for paper in ("dcarc", "padob"):
            text = find_assumptions(paper)
            assert text and text.lower().startswith(f"## {paper}")
    finally:
        os.chdir(here)
    text = (ROOT / "docs" / "assumptions.md").read_text().lower()
    for bad in ("brief", "design.md", "issue", "the task"):
        assert bad not in text, bad


def test_the_wheel_carries_the_assumptions(tmp_path):
    p = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                        "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    wheel = next(tmp_path.glob("linmotor-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "linmotor/report/assumptions.md" in names
    assert any(n.startswith("linmotor/scenarios/") and n.endswith(".toml") for n in names)


# ---- 5. show prints every parameter -------------------------------------------------------------

@pytest.mark.parametrize("name", ["demo", "dcarc-case1-set1", "padob-case1"])
def test_show_is_a_complete_starting_point(tmp_path, name):
    rc, text, err = run("show", name)
    assert rc == 0, err
    import tomllib

    cfg = tomllib.loads(text)
    for c in cfg["controllers"]:
        assert len(c["params"]) >= 5, c  # every gain written out, not just the name
    if name == "demo":
        assert cfg["controllers"][0]["params"]["kp"] == 16000.0
    rc, out, err = run("validate", "-", stdin=text)
    assert rc == 0 and "OK" in out, err
    f = tmp_path / "shown.toml"
    f.write_text(text)
    a = json.loads(run("run", name, "--duration", "0.3", "--json", "-")[1])
    b = json.loads(run("run", f, "--duration", "0.3", "--json", "-")[1])
    for ra, rb in zip(a, b, strict=True):
        assert ra["controller"] == rb["controller"]
        assert ra["e_max_um"] == rb["e_max_um"] and ra["u_rms"] == rb["u_rms"]


# ---- 6. measured error beside the true one -----------------------------------------------------

def test_records_carry_the_measured_error_and_per_period_rms(tmp_path):
    rc, out, err = run("run", "padob-case1", "-c", "DOB", "--duration", "4.0", "--json", "-", "--out", tmp_path)
    assert rc == 0, err
    rec = json.loads(out)[0]
    for k in ("e_meas_max_um", "e_meas_rms_um", "e_meas_final_um", "e_meas_rms_final_um"):
        assert rec[k] > 0
    assert len(rec["e_rms_per_period_um"]) == 2 and len(rec["e_meas_rms_per_period_um"]) == 2
    r = Result.load(tmp_path / "padob_case1_dob.npz")
    assert rec["e_meas_max_um"] == pytest.approx(np.max(np.abs(r.y - r.ref[:, 0])) * 1e6)
    assert rec["e_meas_max_um"] != rec["e_max_um"]  # quantization: they differ
    assert "e_meas_max_um" in (tmp_path / "metrics.csv").read_text().splitlines()[0]
    assert "e meas max" in (tmp_path / "report.html").read_text()
    assert "e_meas_max_um" in err  # the table (on stderr with --json -)


# ---- 7. names that do not mislead ---------------------------------------------------------------

def test_u_peak_with_u_max_alias_and_units_per_run(tmp_path):
    rc, out, err = run("run", "padob-case1", "-c", "DOB", "--duration", "0.5", "--json", "-", "--out", tmp_path)
    rec = json.loads(out)[0]
    assert rec["u_peak"] == rec["u_max"] > 0 and rec["u_unit"] == "N"
    html = (tmp_path / "report.html").read_text()
    assert "inputs in N" in html and "inputs in V" not in html
    rec = json.loads(run("run", "demo", "--duration", "0.2", "--json", "-")[1])[0]
    assert rec["u_unit"] == "V"


def test_the_documented_dwell_window_lies_in_a_dwell():
    text = (ROOT / "docs" / "scenarios.md").read_text()
    block = text.split("```toml")[-1].split("```")[0]
    block = block[block.index('name = "my-stage"'):]
    import tomllib

    cfg = tomllib.loads(block)
    w = next(w for w in cfg["windows"] if w["name"] == "first_dwell")
    from linmotor.scenarios.build import build_reference
    from linmotor.scenarios.schema import ScenarioCfg

    ref = build_reference(ScenarioCfg.model_validate(cfg).reference, "doc").start_from(0.0, 0.0, 0.0)
    t = np.linspace(w["t0"], w["t1"], 200)
    assert np.max(np.abs(ref.evaluate(t)[:, 1])) < 1e-9  # at rest all through the window


# ---- 8. smaller gaps -----------------------------------------------------------------------------

def test_python_dash_m_linmotor_runs_the_command():
    rc, out, err = run("list")
    assert rc == 0 and "demo" in out


def test_every_scenario_stage_and_controller_pickles(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(README_STAGE)
    for spec in [*scenarios.builtin_names(), str(f)]:
        s = scenarios.load(spec)
        s2 = pickle.loads(pickle.dumps(s))
        assert s2.controllers == s.controllers and s2.stage.encoder == s.stage.encoder
    s = scenarios.load(str(f))
    s2 = pickle.loads(pickle.dumps(s))
    a, b = s.run("PID", 0.05), s2.run("PID", 0.05)  # the time-varying external force survives
    np.testing.assert_array_equal(a.state, b.state)


def test_no_setuptools_license_warning(tmp_path):
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert isinstance(project["license"], str)  # an SPDX expression, not the deprecated table


# ---- 9. a fast command ---------------------------------------------------------------------------

@pytest.mark.parametrize("args", [["--help"], ["list"], ["show", "demo"], ["validate", "demo"]])
def test_quick_commands_import_neither_numba_nor_matplotlib(args):
    code = ("import sys, io, contextlib; from linmotor import cli\n"
            "with contextlib.redirect_stdout(io.StringIO()): cli.main(%r)\n"
            "print(sorted(m for m in ('numba', 'matplotlib', 'pandas', 'scipy.linalg') if m in sys.modules))"
            % (args,))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "[]"


# ---- 13. messages that do not mislead ------------------------------------------------------------

def test_values_are_quoted_as_written_before_unit_scaling(tmp_path):
    f = tmp_path / "v.toml"
    f.write_text('name = "v"\nduration = 1.0\n[plant]\nunits = "V"\nmotor = { mass = 0.1, kf = 69.0 }\n'
                 'forces = [{ type = "friction", fc = -1.0 }]\n[reference]\ntype = "sinusoid"\n'
                 'amplitude = 0.1\nomega = 5.0\n[[controllers]]\nname = "PID"\n')
    rc, out, err = run("validate", f)
    assert rc == 2 and "fc = -1.0 is invalid" in err and "-69" not in err


def test_a_symlink_loop_is_named_so(tmp_path):
    (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
    (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
    rc, out, err = run("validate", tmp_path / "a.toml")
    assert rc == 2 and one_line_error(err) and "symbolic link loop" in err


def test_a_local_file_shadowing_a_builtin_is_named(tmp_path):
    (tmp_path / "demo").write_text(README_STAGE)
    p = subprocess.run([sys.executable, "-m", "linmotor", "validate", "demo"], cwd=tmp_path, capture_output=True,
                       text=True, env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    assert p.returncode == 0 and "my-stage" in p.stdout
    assert "not the built-in scenario 'demo'" in p.stderr


def test_no_subcommand_is_one_line():
    rc, out, err = run()
    assert rc == 2 and one_line_error(err) and out == ""


def test_a_diverged_run_shows_the_blow_up():
    rc, out, err = run("run", "demo", "--set", "controllers[PID].params.kd=0", "--set", "controllers[PID].params.ki=1e9",
                       "--set", "sim.travel=0.5",
                       "--json", "-")
    assert rc == 1 and "diverged" in err and "Traceback" not in err
    rec = json.loads(out)[0]
    assert "diverged" in rec["status"] and rec["e_max_um"] > 0.4e6  # left +-0.5 m


# ---- 10. the DOB/PADOB conventions are parameters ---------------------------------------------

def test_dob_velocity_and_padob_switch_are_parameters():
    from linmotor.control import registry

    s = scenarios.load("padob-case1")
    half = s.run("DOB", 1.0)
    raw = scenarios.load("padob-case1", {"controllers[DOB].params.velocity": "raw"}).run("DOB", 1.0)
    # raw compares v with xd'(t_k) instead of xd'(t_k) - Ts/2 xd'': the error follows the bias,
    # about +Ts/2 xd''/lam (xd'' = 0.1 pi^2 cos(pi t))
    d = (raw.e - half.e)[500:5000]
    expected = 0.5 * 2e-4 * half.ref[500:5000, 2] / 60.0
    assert float(np.corrcoef(d, expected)[0, 1]) > 0.95
    slope = float(np.dot(d, expected) / np.dot(expected, expected))
    assert 0.8 < slope < 1.6, slope
    for bad in ({"velocity": "half"}, {"switch": "time"}, {"switch_periods": 0.5}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            registry.make("PADOB", **bad)
    assert registry.make("PADOB").switch == "samples" and registry.make("PADOB-paper").switch == "travel"


# ---- the flat public API ------------------------------------------------------------------------

def test_import_linmotor_as_lm_gives_the_public_api():
    code = ("import sys, linmotor as lm\n"
            "assert 'numba' not in sys.modules and 'linmotor.sim' not in sys.modules\n"
            "names = lm.__all__\n"
            "for n in names: getattr(lm, n)\n"
            "stage = lm.Stage(lm.Plant(lm.Motor(3.0), (lm.Friction(fc=6.0),)), lm.Encoder(1e-7))\n"
            "r = lm.simulate(stage, lm.PIDFF(kp=36000.0, kd=112.0), lm.Sinusoid(0.05, 6.0), duration=0.1)\n"
            "assert isinstance(r, lm.Result) and r.metrics()['e_max_um'] > 0\n"
            "assert lm.load_scenario('demo').name == 'demo' and 'DCARC1' in lm.presets()\n"
            "print(len(names))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert p.returncode == 0, p.stderr
    assert int(p.stdout) >= 30
