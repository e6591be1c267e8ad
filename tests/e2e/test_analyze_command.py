"""``linmotor analyze`` and the measured frequency response of the nonlinear simulation."""

from __future__ import annotations

import json

import numpy as np
import pytest


from linmotor.analysis.measure import compare, measure_frf
from linmotor.control import registry
from linmotor.plant import Friction, Motor, Plant
from linmotor.plant.sensors import Encoder
from linmotor.sim import SimOptions
from linmotor.plant.stage import Stage

from helpers import cli


# substeps: the count ``substeps = 'auto'`` chooses for each stage (its estimate, over the whole 9 s of
# the measurement, costs 30-50 times the measurement itself; tests/unit covers the choice)
@pytest.mark.parametrize("name, motor, friction, substeps", [
    ("PID", Motor.from_normalized(0.1, 0.2, 69.0), Friction(fc=0.02 * 69.0), 1),
    ("PI-DOB", Motor(12.0, viscous=72.38), Friction(fc=2.0, b=1.0), 8),
])
def test_measured_frf_with_small_friction_matches_the_model(name, motor, friction, substeps):
    """Quantized encoder, Coulomb friction, constant speed: within 1 dB and 5 deg, 1 Hz to Nyquist/3."""
    st = Stage(Plant(motor, (friction,)), Encoder(resolution=0.5e-6))
    opt = SimOptions(substeps=substeps)
    m = measure_frf(st, registry.make(name), opt, velocity=0.05)
    c = compare(m)
    assert c["f_lo_hz"] == pytest.approx(1.0) and c["f_hi_hz"] >= 0.99 * (0.5 / opt.Ts) / 3
    assert c["lines"] > 50
    assert c["L_max_abs_db"] < 1.0 and c["L_max_abs_deg"] < 5.0
    import control as ct

    assert isinstance(m, ct.FrequencyResponseData) and isinstance(m.plant, ct.FrequencyResponseData)
    r = m.S.values / m.S_model
    assert np.max(np.abs(20 * np.log10(np.abs(r)))) < 1.0
    n = m.f_hz.size and int(round(1 / (opt.Ts * 1.0))) * 8      # the 8 averaged periods of 1 s
    assert np.min(m.result.v[-n:]) > 0   # the mover never reversed: friction stayed a constant force


def test_measurement_shows_what_the_model_leaves_out():
    """Large Stribeck friction around a slow speed: the measurement departs from the model (an ideal
    encoder, so that only the friction's nonlinearity is left out; without it the two agree)."""
    out = {}
    for fs, substeps in ((0.5 * 69, 32), (0.0, 1)):  # the counts substeps = 'auto' chooses (see above)
        st = Stage(Plant(Motor.from_normalized(0.1, 0.2, 69.0), (Friction(fc=0.02 * 69, fs=fs, vs=0.01),)),
                   Encoder(resolution=0.0))
        out[fs] = compare(measure_frf(st, registry.make("PID"), SimOptions(substeps=substeps), velocity=0.01,
                                      amplitude=2.0))
    assert out[0.0]["L_max_abs_deg"] < 0.2 and out[0.0]["L_max_abs_db"] < 0.05
    assert out[0.5 * 69]["L_max_abs_deg"] > 2.0 and out[0.5 * 69]["L_max_abs_db"] > 0.2


def test_analyze_command_json_and_figures(tmp_path):
    out = tmp_path / "out"
    rc, so, se = cli("analyze", "dcarc-case1-set1", "-c", "PID", "-c", "DCARC1", "--json", "-", "--out", out, "-q")
    assert rc == 0, se
    recs = json.loads(so)
    assert [r["controller"] for r in recs] == ["PID", "DCARC1"]
    for key in ("closed_loop_stable", "crossover_hz", "phase_margin_deg", "gain_margin_db", "sensitivity_peak_db",
                "modulus_margin", "gain_margin_hz", "sensitivity_peak_hz", "modulus_margin_hz"):
        assert key in recs[0]
    assert recs[0]["closed_loop_stable"] is True
    assert 40 < recs[0]["phase_margin_deg"] < 70
    assert recs[1]["model"]["pid_equivalent"]["ki"] == pytest.approx(3e5)
    for stem in ("dcarc_case1_set1_pid_bode", "dcarc_case1_set1_dcarc1_nyquist"):
        assert (out / f"{stem}.png").stat().st_size > 10_000 and (out / f"{stem}.svg").exists()
    assert json.loads((out / "analysis.json").read_text()) == recs


def test_analyze_measure_writes_the_frf(tmp_path):
    rc, so, se = cli("analyze", "padob-case1", "-c", "DOB", "--measure", "--out", tmp_path, "--json",
                          tmp_path / "a.json")
    assert rc == 0, se
    rec = json.loads((tmp_path / "a.json").read_text())[0]
    assert rec["measured_L_max_abs_db"] < 1.0 and rec["measured_L_max_abs_deg"] < 5.0
    lines = (tmp_path / "padob_case1_dob_frf.csv").read_text().splitlines()
    assert lines[0].startswith("f_hz,L_db,L_deg,L_model_db") and len(lines) > 40
    assert "measured_L_max_abs_db" in so


def test_analyze_skips_controllers_without_a_linear_part():
    rc, so, se = cli("analyze", "padob-case1")
    assert rc == 0
    assert "PADOB: skipped" in se and "PI-DOB" in so and "PADOB-paper " not in so


@pytest.mark.parametrize("args, words", [
    (["-c", "PADOB"], ["--controller PADOB", "PADOB", "one-period memory", "accepted are"]),
    (["--set", "plant.flexible={frequency=2600.0}"], ["plant.flexible", "frequency = 2600.0", "Nyquist frequency 2500"]),
    (["--set", "plant.flexible={frequency=200.0, damping=0.0}"], ["plant.flexible", "damping = 0.0", "> 0"]),
    (["--set", "plant.flexible={frequency=200.0, load_fraction=1.0}"], ["load_fraction = 1.0", "(0, 1)"]),
    (["--set", "plant.flexible={frequency=200.0, load_fraction=-0.2}"], ["load_fraction = -0.2", "(0, 1)"]),
    (["--set", "plant.amplifier={bandwidth=-3.0}"], ["plant.amplifier", "bandwidth = -3.0"]),
    (["--velocity", "inf"], ["--velocity", "'inf'", "finite speed"]),
    (["-c", "nope"], ["'nope'", "accepted is one of"]),
])
def test_bad_input_exit_2_one_line(args, words):
    scen = "padob-case1" if "PADOB" in args else "dcarc-case1-set1"
    rc, so, se = cli("analyze", scen, *args)
    assert rc == 2
    assert se.count("\n") == 1 and se.startswith("linmotor: error: ")
    for w in words:
        assert w in se, (w, se)


def test_scenario_without_any_linear_controller(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('name = "p"\nduration = 2.0\n[plant]\nmotor = { mass = 12.0, viscous = 72.38 }\n'
                 '[reference]\ntype = "cosine"\namplitude = 0.1\nomega = 3.141592653589793\n'
                 '[[controllers]]\nname = "PADOB"\n')
    rc, so, se = cli("analyze", f)
    assert rc == 2 and se.count("\n") == 1 and "none of its controllers (PADOB) has a linear part" in se


