"""A stage that is not a paper's, end to end: simulated experiments -> identify with --base ->
the measured plant FRF -> analyze around it -> run the updated scenario."""

from __future__ import annotations

import json

import pytest

from helpers import DATA, cli

STAGE = DATA / "mystage.toml"   # 2.4 kg, kf 35 N/A, 10 kHz, delay 1, 1 um encoder, S-curve moves


@pytest.mark.slow
def test_experiment_identify_into_the_base_analyze_the_measured_plant_and_run(tmp_path):
    run, new, frf = tmp_path / "run.csv", tmp_path / "mine.toml", tmp_path / "frf.csv"
    rc, _, err = cli("experiment", "excitation", STAGE, "--speeds", "0.0537,0.1063,0.2091", "--stroke", "0.05",
                     "--out", run)
    assert rc == 0, err
    rc, so, err = cli("identify", "motion", run, "--pitch", "0.032", "--harmonics", "2", "--kf", "35", "--json", "-",
                      "--base", STAGE, "--scenario-out", new)
    assert rc == 0, err
    est = json.loads(so)
    assert est["warnings"] == []      # quantization alone is not model error
    truth = {"mass": 2.4, "viscous": 6.0, "coulomb": 2.5, "bias": 0.8}
    for k, v in truth.items():
        assert est[k] == pytest.approx(v, rel=0.01), k
    rc, _, err = cli("experiment", "frf", new, "--out", frf, "-q")
    assert rc == 0, err
    rc, so, err = cli("analyze", new, "--plant-frf", frf, "--json", "-", "-q")
    assert rc == 0, err
    rec = json.loads(so)[0]
    rc, so, err = cli("analyze", STAGE, "--json", "-", "-q")
    base = json.loads(so)[0]
    assert rec["closed_loop_stable"] is True and rec["phase_margin_deg"] >= 30
    assert rec["crossover_hz"] == pytest.approx(base["crossover_hz"], rel=0.01)
    rc, so, err = cli("run", new, "--json", "-", "-q")
    assert rc == 0, err
    r = json.loads(so)[0]
    assert r["status"] == "ok" and r["warnings"] == []
