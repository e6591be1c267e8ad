"""Hostile input found by tests/hostile/run_cases.py, held to the house's promises: one line naming
the option, file or key with the bad value and what is accepted (exit 2), never a library's own
wording; an output that would overwrite a file the scenario extends refused; Ctrl-C while the
command is still importing one line and exit 130; an output lost to a closed stdout exit 1.
In-process through ``helpers.cli``; as subprocesses where a signal or a closed stream is the point.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib

import pytest

from helpers import ROOT, cli, one_line_error, write

LIBRARY_WORDING = ("Input tag", "Unable to extract tag", "codec can't decode", "C error", "Error tokenizing",
                   "cannot be read as CSV", "Traceback", "please report")


def _house(rc, err, *names):
    assert rc == 2 and one_line_error(err), err
    assert not any(w in err for w in LIBRARY_WORDING), err
    for n in names:
        assert n in err, (n, err)


# ---- experiment excitation: a speed the stroke cannot reach --------------------------------------

def test_a_speed_no_move_of_the_stroke_reaches_is_refused_not_capped():
    from linmotor.identify.experiments import Excitation

    with pytest.raises(ValueError, match=r"reaches at most 0.6325 m/s"):
        Excitation(speeds=(0.1, 1e300), stroke=0.2, accel=2.0)
    assert Excitation(speeds=(0.1, 0.6324), stroke=0.2, accel=2.0).duration > 0
    rc, out, err = cli("experiment", "excitation", "demo", "--speeds", "0.1,1e300", "--out", "/dev/null", "-q")
    _house(rc, err, "--speeds", "1e+300", "accepted are speeds <= 0.6325 m/s")


# ---- CSV readers: the house's words, not pandas' or the decoder's ---------------------------------

@pytest.mark.parametrize("body, words", [
    (b"t,x,u\n0,0,\xe9\n0.001,0,1\n", ("is not UTF-8 text", "0xe9")),
    (b"\xff\xfet\x00,\x00x\x00", ("is not UTF-8 text", "0xff")),
    (b"t,x,u\n0,0,0\n0.001,0,1,7\n", ("line 3 has 4 fields where the header row has 3",)),
    (b"", ("is empty",)),
])
def test_identify_motion_csv_errors_are_one_house_line(tmp_path, body, words):
    f = tmp_path / "log.csv"
    f.write_bytes(body)
    _house(*cli("identify", "motion", f, "-q")[::2], str(f), *words)


def test_the_frf_and_reference_table_readers_share_the_words(tmp_path):
    from linmotor.analysis.frf import read_csv

    frf = tmp_path / "frf.csv"
    frf.write_bytes(b"f_hz,magnitude,phase_deg\n10,1e-3,-180\n20,1e-4,-180,5\n")
    with pytest.raises(ValueError, match="line 3 has 4 fields where the header row has 3") as exc:
        read_csv(frf, 2e-4)
    assert not any(w in str(exc.value) for w in LIBRARY_WORDING)
    table = tmp_path / "traj.csv"
    table.write_bytes("t,position\n0,0\n1,0.1\n".encode("utf-16"))
    s = write(tmp_path / "t.toml", f'extends = "demo"\n[reference]\ntype = "table"\nfile = "{table}"\n')
    _house(*cli("validate", s)[::2], "is not UTF-8 text")


# ---- scenario schema: a tagged table's kind in the house's words ----------------------------------

def test_an_unknown_or_missing_type_is_named_with_what_is_accepted(tmp_path):
    s = write(tmp_path / "a.toml", 'extends = "demo"\n[reference]\ntype = "spiral"\n')
    _house(*cli("validate", s)[::2], "reference: type = 'spiral' is invalid: accepted is one of", "'sinusoid'")
    s = write(tmp_path / "b.toml", 'extends = "demo"\n[plant]\nforces = [{pitch = 1.0}]\n')
    _house(*cli("validate", s)[::2], "plant.forces[0]: the key 'type' is missing")


# ---- outputs onto a file of the scenario's extends chain ------------------------------------------

@pytest.fixture()
def chain(tmp_path):
    base = write(tmp_path / "base.toml", 'extends = "demo"\n[plant.motor]\npayload = 0.5\n')
    child = write(tmp_path / "child.toml", 'extends = "base.toml"\nname = "child"\nduration = 0.05\n')
    return base, child


def test_an_output_onto_a_base_the_scenario_extends_is_refused(chain, tmp_path):
    base, child = chain
    before = base.read_text()
    _house(*cli("run", child, "--json", base, "-q")[::2], "base.toml", "same file")
    m = write(tmp_path / "map.csv", "position,force\n" + "".join(f"{i * 1e-3},{(i % 50) * 0.01}\n" for i in range(400)))
    _house(*cli("identify", "cogging", m, "--base", child, "--scenario-out", base, "-q")[::2], "base.toml")
    assert base.read_text() == before


# ---- the console script: Ctrl-C while importing, a closed stdout for show -------------------------

def test_the_console_script_starts_where_an_early_ctrl_c_is_one_line():
    entry = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]["linmotor"]
    module, func = entry.split(":")
    # what pip's console script does, then a Ctrl-C while the command is still importing
    code = (f"import os, signal, sys\nfrom {module} import {func}\n"
            "os.kill(os.getpid(), signal.SIGINT)\nimport time; time.sleep(5)\nprint('not interrupted')\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT,
                       preexec_fn=lambda: signal_default())
    assert p.returncode == 130 and one_line_error(p.stderr) and "interrupted" in p.stderr, (p.returncode, p.stderr)
    assert "not interrupted" not in p.stdout


def signal_default():
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_show_to_a_closed_stdout_is_an_error_not_a_silent_loss():
    p = subprocess.run([sys.executable, "-m", "linmotor", "show", "demo"], stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=60, close_fds=True,
                       preexec_fn=lambda: os.close(1))
    assert p.returncode == 1 and one_line_error(p.stderr) and "standard output is closed" in p.stderr, p.stderr


# ---- scenario values: a magnet pitch finer than any magnet -------------------------------------------

def test_a_cogging_pitch_below_a_micrometre_is_refused():
    rc, out, err = cli("validate", "demo", "--set", "plant.forces[0].pitch=1e-300")
    assert rc == 2 and one_line_error(err) and "plant.forces[0].pitch" in err and "1e-300" in err, err
    assert cli("validate", "demo", "--set", "plant.forces[0].pitch=1e-3").returncode == 0


# ---- python -m linmotor in a directory holding a json.py ------------------------------------------

def test_python_m_does_not_let_a_json_py_in_the_working_directory_replace_the_library(tmp_path):
    write(tmp_path / "json.py", "x = 1\n")
    write(tmp_path / "b.toml", 'extends = "demo"\nplugins = ["json"]\n')
    p = subprocess.run([sys.executable, "-m", "linmotor", "validate", "b.toml"], capture_output=True, text=True,
                       cwd=tmp_path, timeout=60, env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    assert p.returncode == 2 and one_line_error(p.stderr) and "json.py" in p.stderr, p.stderr
    assert "has the name of a module" in p.stderr


# ---- options whose value the command cannot honour ------------------------------------------------

def test_an_empty_speed_in_the_list_is_a_missing_value():
    rc, out, err = cli("experiment", "excitation", "demo", "--speeds", "0.1,,0.2", "--out", "/dev/null", "-q")
    _house(rc, err, "--speeds", "'0.1,,0.2'")


@pytest.mark.parametrize("bandwidth", ["2500", "99999", "1e308"])
def test_a_design_bandwidth_at_or_above_nyquist_is_refused(bandwidth):
    rc, out, err = cli("design", "demo", "-c", "PID", "--bandwidth", bandwidth, "-q")
    _house(rc, err, "bandwidth", "Nyquist frequency 2500 Hz", "accepted is a bandwidth below 2500 Hz")
    assert "infs or NaNs" not in err


def test_a_min_speed_above_the_logs_peak_names_the_option(tmp_path):
    import numpy as np

    t = np.arange(2000) * 1e-3
    x = 0.05 * np.sin(2 * np.pi * t)
    f = write(tmp_path / "log.csv", "t,x,u\n" + "".join(f"{a:.6g},{b:.9g},{np.cos(a):.6g}\n" for a, b in zip(t, x)))
    rc, out, err = cli("identify", "motion", f, "--min-speed", "1e9", "-q")
    _house(rc, err, "min_speed = 1000000000.0 m/s is invalid", "peak speed")


def test_a_design_bandwidth_below_a_millihertz_is_refused():
    _house(*cli("design", "demo", "-c", "PID", "--bandwidth", "1e-300", "-q")[::2], "bandwidth = 1e-300 Hz is invalid",
           "at least 0.001 Hz")


@pytest.mark.parametrize("args, words", [
    (["blocked-force", "demo", "--step", "1e300"], ("step = 1e+300 is invalid", "single position")),
    (["excitation", "demo", "--stroke", "50"], ("--stroke 50 is invalid", "travel range [-10, 10] m")),
    (["frf", "demo", "--velocity", "1e308"], ("--velocity", "'1e308'", "from -1000 to 1000")),
])
def test_experiment_options_the_stage_cannot_honour_are_refused_before_running(args, words):
    rc, out, err = cli("experiment", *args, "--out", "/dev/null", "-q")
    _house(rc, err, *words)
    assert "RuntimeWarning" not in err


@pytest.mark.parametrize("option, value, words", [
    ("--max-saturated", "2", ("--max-saturated", "a fraction from 0 to 1")),
    ("--max-u", "0", ("--max-u", "a number > 0")),
    ("--min-phase-margin", "200", ("--min-phase-margin", "up to 180")),
])
def test_tune_constraints_no_loop_can_meet_are_refused_before_any_trial(option, value, words):
    rc, out, err = cli("tune", "demo", "-c", "PID", "--params", "kp", "--trials", "1", "--duration", "0.05", "-q",
                       option, value)
    _house(rc, err, *words)


@pytest.mark.parametrize("reader", ["frf", "table", "log"])
def test_a_column_named_twice_is_refused_by_every_csv_reader(tmp_path, reader):
    if reader == "frf":
        f = write(tmp_path / "frf.csv", "f_hz,magnitude,phase_deg,f_hz\n10,1e-3,-180,1\n20,1e-4,-180,2\n")
        rc, out, err = cli("analyze", "demo", "--plant-frf", f, "-q")
    elif reader == "table":
        f = write(tmp_path / "traj.csv", "t,position,t\n0,0,0\n1,0.1,1\n")
        rc, out, err = cli("validate", write(tmp_path / "s.toml", f'extends = "demo"\n[reference]\ntype = "table"\n'
                                                                  f'file = "{f}"\n'))
    else:
        f = write(tmp_path / "log.csv", "t,x,u,x\n0,0,0,1\n0.001,0,1,1\n")
        rc, out, err = cli("identify", "motion", f, "-q")
    _house(rc, err, "column", "appears twice in the header")


def test_a_misspelt_key_is_named_before_the_key_it_leaves_missing(tmp_path):
    f = write(tmp_path / "sw.toml", 'base = "demo"\ndesing = "lhs"\n')
    _house(*cli("sweep", f, "-q")[::2], "desing: unknown key")
    f = write(tmp_path / "s.toml", 'extends = "demo"\n[reference]\ntype = "point_to_point"\ndistanse = 0.1\n')
    _house(*cli("validate", f)[::2], "reference.distanse: unknown key")


def test_a_sweep_too_large_names_the_samples_that_make_it(tmp_path):
    f = write(tmp_path / "sw.toml", 'base = "demo"\ndesign = "random"\nsamples = 100000000000\n[[vary]]\n'
              'path = "plant.motor.payload"\nuniform = [0.0, 1.0]\n')
    _house(*cli("sweep", f, "-q")[::2], "samples = 100000000000 makes 100000000000 cases, too many")
