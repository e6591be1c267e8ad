"""identify motion|cogging --base SCENARIO --scenario-out NEW.toml: the base with only what the fit
measured replaced; refused without --base; a map in N converted into a base in V; units warned about."""

from __future__ import annotations

import json

import numpy as np
import pytest

from helpers import DATA, cli
from linmotor import scenarios

STAGE = DATA / "mystage.toml"   # 2.4 kg, kf 35 N/A, 10 kHz, delay 1, S-curve moves, 1 um encoder


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("stage")
    exc, mp = d / "exc.csv", d / "map.csv"
    for args in (("experiment", "excitation", STAGE, "--out", exc, "--speeds", "0.1063,0.2091", "--stroke", "0.05"),
                 ("experiment", "blocked-force", STAGE, "--out", mp, "--start", "0", "--stop", "0.2")):
        rc, _, err = cli(*args)
        assert rc == 0, err
    return d, exc, mp


def _dump(path):
    return scenarios.load_config(str(path))[0].model_dump(mode="python", exclude_none=True)


def test_motion_into_the_base_replaces_only_the_fitted_values(logs):
    d, exc, _ = logs
    new = d / "new.toml"
    rc, out, err = cli("identify", "motion", exc, "--pitch", "0.032", "--harmonics", "2", "--kf", "35",
                       "--json", d / "m.json", "--base", STAGE, "--scenario-out", new)
    assert rc == 0, err
    est = json.loads((d / "m.json").read_text())
    a, b = _dump(STAGE), _dump(new)
    text = new.read_text()
    assert "From exc.csv" in text and "#   plant.motor.mass = " in text   # which values came from which log
    # the fitted values, in the base's units (N): the truth within 1 %
    assert b["plant"]["motor"]["mass"] == pytest.approx(est["mass"]) == pytest.approx(2.4, rel=0.01)
    assert b["plant"]["motor"]["viscous"] == pytest.approx(est["viscous"])
    assert b["plant"]["forces"][1]["fc"] == pytest.approx(est["coulomb"])
    assert b["plant"]["external"]["bias"] == pytest.approx(est["bias"])
    assert b["plant"]["forces"][0]["amplitudes"] == pytest.approx(est["cogging"]["amplitudes"])
    assert b["plant"]["motor"]["mass"] != a["plant"]["motor"]["mass"]   # really replaced (2.4 is not hit exactly)
    # everything else as the base holds it: reference (the S-curve), delay, encoder, u_max, sim, controllers
    for x in (a, b):
        x.pop("name")
        x["plant"]["motor"].pop("mass"), x["plant"]["motor"].pop("viscous")
        x["plant"]["forces"][1].pop("fc"), x["plant"]["external"].pop("bias"), x["plant"]["forces"].pop(0)
    assert a == b
    assert b["reference"]["type"] == "point_to_point" and b["reference"]["j_max"] == 400.0
    assert b["sim"]["delay"] == 1
    rc, _, err = cli("run", new, "--duration", "0.05")
    assert rc == 0, err


def test_scenario_out_without_base_is_refused_in_one_line(logs):
    d, exc, mp = logs
    for args in (("identify", "motion", exc, "--scenario-out", d / "x.toml"),
                 ("identify", "cogging", mp, "--scenario-out", d / "x.toml")):
        rc, out, err = cli(*args)
        assert rc == 2 and out == ""
        assert len(err.strip().splitlines()) == 1 and "needs --base SCENARIO" in err, err
    assert not (d / "x.toml").exists()


def test_a_map_in_newtons_into_a_base_in_volts_is_converted_with_its_kf_and_says_so(logs):
    d, _, mp = logs
    new = d / "cog.toml"
    rc, out, err = cli("identify", "cogging", mp, "--pitch", "0.032", "--harmonics", "2", "--json", d / "c.json",
                       "--base", "demo", "--scenario-out", new)
    assert rc == 0, err
    assert "converted from N to the base's V with its motor.kf = 69 N/V" in err
    est = json.loads((d / "c.json").read_text())["cogging"]
    b = _dump(new)
    cog = [f for f in b["plant"]["forces"] if f["type"].startswith("cogging")]
    assert len(cog) == 1
    assert cog[0]["amplitudes"] == pytest.approx([a / 69.0 for a in est["amplitudes"]])
    assert est["amplitudes"][0] == pytest.approx(1.2, rel=0.05)   # the stage's 1.2 N
    a = _dump("demo")
    assert b["reference"] == a["reference"] and b["plant"]["motor"] == a["plant"]["motor"]


def test_a_log_and_a_map_in_millimetres_are_warned_about(logs):
    d, exc, mp = logs
    rows = np.loadtxt(exc, delimiter=",", skiprows=2)
    mm = d / "mm.csv"
    np.savetxt(mm, np.column_stack((rows[:, 0] * 1e3, rows[:, 1] * 1e3, rows[:, 2])), delimiter=",",
               header="t,x,u", comments="", fmt="%.12g")
    rc, out, err = cli("identify", "motion", mm, "--kf", "35")
    assert rc == 0, err
    assert "the positions span" in err and "check that positions are in metres" in err, err
    assert "the sample period is 0.1 s" in err, err
    m = np.loadtxt(mp, delimiter=",", skiprows=2)
    mmap = d / "mmap.csv"
    np.savetxt(mmap, np.column_stack((m[:, 0] * 1e3, m[:, 1])), delimiter=",", header="position,force",
               comments="", fmt="%.12g")
    rc, out, err = cli("identify", "cogging", mmap)
    assert rc == 0, err
    assert "longer than a linear motor's magnet pitch" in err, err
    rc, out, err = cli("identify", "motion", exc, "--kf", "35")   # the same log in metres and seconds: no word
    assert rc == 0 and "metres" not in err, err
