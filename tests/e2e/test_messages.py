"""Every failure is one line that names what is wrong and says what is accepted: unexpected errors,
values quoted as written, symbolic link loops, a local file shadowing a built-in, a missing
subcommand, a diverged run."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from linmotor import cli as command_line

from helpers import ROOT, cli, one_line_error
from stages import README_STAGE


def test_an_unexpected_error_is_one_line_and_asks_for_a_report(monkeypatch, capsys):
    def boom(args):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(command_line, "cmd_list", boom)
    assert command_line.main(["list"]) == 1
    err = capsys.readouterr().err
    assert one_line_error(err) and "please report" in err and "ZeroDivisionError" in err


def test_values_are_quoted_as_written_before_unit_scaling(tmp_path):
    f = tmp_path / "v.toml"
    f.write_text('name = "v"\nduration = 1.0\n[plant]\nunits = "V"\nmotor = { mass = 0.1, kf = 69.0 }\n'
                 'forces = [{ type = "friction", fc = -1.0 }]\n[reference]\ntype = "sinusoid"\n'
                 'amplitude = 0.1\nomega = 5.0\n[[controllers]]\nname = "PID"\n')
    rc, out, err = cli("validate", f)
    assert rc == 2 and "fc = -1.0 is invalid" in err and "-69" not in err


def test_a_symlink_loop_is_named_so(tmp_path):
    (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
    (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
    rc, out, err = cli("validate", tmp_path / "a.toml")
    assert rc == 2 and one_line_error(err) and "symbolic link loop" in err


def test_a_local_file_shadowing_a_builtin_is_named(tmp_path):
    (tmp_path / "demo").write_text(README_STAGE)
    p = subprocess.run([sys.executable, "-m", "linmotor", "validate", "demo"], cwd=tmp_path, capture_output=True,
                       text=True, env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    assert p.returncode == 0 and "my-stage" in p.stdout
    assert "not the built-in scenario 'demo'" in p.stderr


def test_no_subcommand_is_one_line():
    rc, out, err = cli()
    assert rc == 2 and one_line_error(err) and out == ""


def test_a_diverged_run_shows_the_blow_up():
    rc, out, err = cli("run", "demo", "--set", "controllers[PID].params.kd=0", "--set", "controllers[PID].params.ki=1e9",
                       "--set", "sim.travel=0.5",
                       "--json", "-")
    assert rc == 1 and "diverged" in err and "Traceback" not in err
    rec = json.loads(out)[0]
    assert "diverged" in rec["status"] and rec["e_max_um"] > 0.4e6  # left +-0.5 m
