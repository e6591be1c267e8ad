"""What a run writes: files with the mode of an ordinary file, records with the measured error
beside the true one, inputs named with their unit."""

from __future__ import annotations

import json
import stat
import subprocess
import sys

import numpy as np
import pytest

from linmotor.sim import Result

from helpers import ROOT, cli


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


def test_records_carry_the_measured_error_and_per_period_rms(tmp_path):
    rc, out, err = cli("run", "padob-case1", "-c", "DOB", "--duration", "4.0", "--json", "-", "--out", tmp_path)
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


def test_u_peak_and_units_per_run(tmp_path):
    rc, out, err = cli("run", "padob-case1", "-c", "DOB", "--duration", "0.5", "--json", "-", "--out", tmp_path)
    rec = json.loads(out)[0]
    assert rec["u_peak"] > 0 and rec["u_unit"] == "N"
    html = (tmp_path / "report.html").read_text()
    assert "inputs in N" in html and "inputs in V" not in html
    rec = json.loads(cli("run", "demo", "--duration", "0.2", "--json", "-")[1])[0]
    assert rec["u_unit"] == "V"
