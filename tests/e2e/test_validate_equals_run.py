"""`linmotor validate` finds what `run` would reject, before anything runs, and `show` writes a
complete scenario that validates and runs to the same numbers."""

from __future__ import annotations

import json
import tomllib

import pytest

from helpers import cli, one_line_error
from stages import README_STAGE


@pytest.mark.parametrize("spec, sets, needle", [
    ("stage", ["sim.Ts=4e-4"], "encoder: velocity_cutoff = 1500.0 Hz is invalid at Ts = 0.0004 s"),
    # the parameter period must be a whole number of samples (the reference's is rounded to one)
    ("padob-case1", ["controllers[PADOB].params.period=2.00003"], "period = 2.00003 s is invalid at Ts = 0.0002 s"),
    ("padob-case1", ["sim.Ts=3e-4", "controllers[PADOB].params.period=2.0"], "period = 2.0 s is invalid at Ts"),
    ("padob-case1", ["controllers[DOB].params.q_bandwidth=3000.0"], "q_bandwidth = 3000.0 Hz is invalid"),
    ("padob-case1", ["controllers[PADOB].params.learning_cutoff=2600.0"], "learning_cutoff = 2600.0 Hz is invalid"),
    # the phase lead plus the learning filter's half-width (40) must be shorter than the period (10000)
    ("padob-case1", ["controllers[PADOB].params.lead=9960"], "lead = 9960 is invalid: accepted is an integer from 0"),
    ("padob-case1", ["controllers[PADOB].params.lead=-3"], "lead = -3 is invalid"),
    ("demo", ["sim.Ts=10.0"], "Ts = 10.0 s is invalid for duration = 2.0 s"),
])
def test_validate_rejects_what_run_rejects_before_running(tmp_path, spec, sets, needle):
    if spec == "stage":
        spec = tmp_path / "stage.toml"
        spec.write_text(README_STAGE)
    opts = [a for s in sets for a in ("--set", s)]
    for cmd in (["validate", spec, *opts], ["run", spec, *opts, "--out", tmp_path / "out"]):
        rc, out, err = cli(*cmd)
        assert rc == 2 and one_line_error(err) and needle in err, (cmd, rc, err)
        assert "controllers[" in err or "encoder" in err or "sim" in err  # the key path is named
    assert not (tmp_path / "out").exists()  # nothing ran, nothing was written


def test_run_with_duration_is_checked_like_validate():
    rc, out, err = cli("run", "padob-case1", "--controller", "PADOB", "--duration", "1e7")
    assert rc == 2 and one_line_error(err) and "GB of memory" in err


@pytest.mark.parametrize("name", ["demo", "dcarc-case1-set1", "padob-case1"])
def test_show_is_a_complete_starting_point(tmp_path, name):
    rc, text, err = cli("show", name)
    assert rc == 0, err
    cfg = tomllib.loads(text)
    for c in cfg["controllers"]:
        assert len(c["params"]) >= 5, c  # every gain written out, not just the name
    if name == "demo":
        assert cfg["controllers"][0]["params"]["kp"] == 16000.0
    rc, out, err = cli("validate", "-", stdin=text)
    assert rc == 0 and "OK" in out, err
    f = tmp_path / "shown.toml"
    f.write_text(text)
    a = json.loads(cli("run", name, "--duration", "0.3", "--json", "-")[1])
    b = json.loads(cli("run", f, "--duration", "0.3", "--json", "-")[1])
    for ra, rb in zip(a, b, strict=True):
        assert ra["controller"] == rb["controller"]
        assert ra["e_max_um"] == rb["e_max_um"] and ra["u_rms"] == rb["u_rms"]


def test_run_of_one_controller_names_its_entry_by_its_index_in_the_file():
    """``run -c DOB`` builds only the DOB entry, the second of padob-case1: its error names controllers[1]."""
    sets = ("--set", "controllers[1].params.Mn=1e300")
    v = cli("validate", "padob-case1", *sets)
    r = cli("run", "padob-case1", "-c", "DOB", *sets)
    assert v.returncode == r.returncode == 2 and one_line_error(r.stderr)
    assert "controllers[1] (DOB)" in r.stderr and r.stderr == v.stderr
