"""A measured plant FRF: `experiment frf` measures one on the simulated stage, `analyze --plant-frf`
closes the scenario's controllers around it (python-control FrequencyResponseData throughout)."""

from __future__ import annotations

import json

import control as ct
import numpy as np
import pytest

from helpers import DATA, cli
from linmotor import scenarios
from linmotor.analysis import loop_model
from linmotor.analysis.frf import FRF, read_csv, write_csv

STAGE = DATA / "mystage.toml"   # 2.4 kg, kf 35 N/A, 10 kHz, delay 1, 1 um encoder
# the stage as the linear model has it, but for friction and quantization: its cogging left out
RIGID = ("--set", 'plant.forces=[{type="friction", fc=2.5}]')


@pytest.mark.slow
def test_the_measured_frf_analyses_as_the_model_within_half_a_db_and_two_degrees(tmp_path):
    frf, out = tmp_path / "frf.csv", tmp_path / "out"
    rc, _, err = cli("experiment", "frf", STAGE, *RIGID, "--out", frf)
    assert rc == 0, err
    rc, so, err = cli("analyze", STAGE, *RIGID, "--json", "-", "-q")
    assert rc == 0, err
    model = json.loads(so)[0]
    rc, so, err = cli("analyze", STAGE, *RIGID, "--plant-frf", frf, "--json", "-", "--out", out, "-q")
    assert rc == 0, err
    rec = json.loads(so)[0]
    assert set(model) - {"model"} <= set(rec)          # the same fields as the model-based analysis
    assert rec["frf_coherent_lines"] >= 40
    assert rec["frf_vs_model_max_abs_db"] <= 0.5 and rec["frf_vs_model_max_abs_deg"] <= 2.0, rec
    assert rec["closed_loop_stable"] is True
    assert rec["crossover_hz"] == pytest.approx(model["crossover_hz"], rel=0.01)
    assert rec["phase_margin_deg"] == pytest.approx(model["phase_margin_deg"], abs=1.0)
    assert rec["gain_margin_db"] == pytest.approx(model["gain_margin_db"], abs=0.5)
    assert rec["modulus_margin"] == pytest.approx(model["modulus_margin"], abs=0.01)
    for stem in ("mystage_pid_frf_bode", "mystage_pid_frf_nyquist"):
        assert (out / f"{stem}.png").stat().st_size > 10_000
    lines = (out / "mystage_pid_plant_frf.csv").read_text().splitlines()
    assert lines[0].startswith("f_hz,P_db,P_deg,L_db") and len(lines) == rec["frf_lines"] + 1


def _model_plant(tmp_path, delay_samples=0, fmt="polar"):
    """The scenario's own model plant written as an FRF file (with extra samples of delay)."""
    s = scenarios.load(str(STAGE))
    m = loop_model(s.stage, s.controllers[0], s.options)
    f = np.unique(np.round(np.logspace(0, np.log10(1600), 120)))
    p = m.response(m.plant, f) * np.exp(-2j * np.pi * f * s.options.Ts * delay_samples)
    path = tmp_path / f"p{delay_samples}_{fmt}.csv"
    if fmt == "polar":
        write_csv(FRF(p, f, coherence=np.ones(f.size)), path, header="model plant")
    else:
        path.write_text("f_hz,real,imag\n" + "\n".join(f"{float(a)!r},{float(b.real)!r},{float(b.imag)!r}" for a, b in zip(f, p)) + "\n")
    return path, s, m


def test_the_margins_come_from_the_measured_data_not_the_model(tmp_path):
    (p0, s, m), (p3, _, _) = _model_plant(tmp_path), _model_plant(tmp_path, 3)
    recs = []
    for p in (p0, p3):
        rc, so, err = cli("analyze", STAGE, "--plant-frf", p, "--json", "-", "-q")
        assert rc == 0, err
        recs.append(json.loads(so)[0])
    rc, so, _ = cli("analyze", STAGE, "--json", "-", "-q")
    model = json.loads(so)[0]
    assert recs[0]["phase_margin_deg"] == pytest.approx(model["phase_margin_deg"], abs=0.05)
    assert recs[0]["frf_vs_model_max_abs_db"] < 1e-6
    # three more samples of delay in the measured plant: the phase margin drops by 360 fc 3 Ts
    fc = recs[1]["crossover_hz"]
    assert recs[1]["phase_margin_deg"] == pytest.approx(model["phase_margin_deg"] - 360 * fc * 3e-4, abs=0.2)
    assert recs[1]["frf_vs_model_max_abs_deg"] == pytest.approx(360 * 1600 * 3e-4, abs=1.0)


def test_the_file_formats_read_alike_and_bad_files_are_one_line(tmp_path):
    (pp, s, m), (pc, _, _) = _model_plant(tmp_path), _model_plant(tmp_path, fmt="cartesian")
    a, b = read_csv(pp, s.options.Ts), read_csv(pc, s.options.Ts)
    assert isinstance(a, ct.FrequencyResponseData) and a.coherence is not None and b.coherence is None
    np.testing.assert_allclose(a.values, b.values, rtol=1e-6)
    np.testing.assert_allclose(a.omega, 2 * np.pi * a.f_hz)
    bad = {"cols.csv": ("f_hz,gain\n1,2\n2,3\n", "the columns are f_hz, gain"),
           "order.csv": ("f_hz,real,imag\n2,1,1\n1,1,1\n", "increasing order"),
           "nan.csv": ("f_hz,magnitude,phase_deg\n1,1,0\n2,x,0\n", "row 3, column 'magnitude'"),
           "nyq.csv": ("f_hz,real,imag\n1,1,1\n6000,1,1\n", "Nyquist frequency 5000 Hz")}
    for name, (text, words) in bad.items():
        (tmp_path / name).write_text(text)
        rc, so, err = cli("analyze", STAGE, "--plant-frf", tmp_path / name)
        assert rc == 2 and so == "", (name, err)
        assert len(err.strip().splitlines()) == 1 and words in err and "--plant-frf" in err, (name, err)
    rc, _, err = cli("analyze", STAGE, "--plant-frf", pp, "--measure")
    assert rc == 2 and "give one of them" in err
