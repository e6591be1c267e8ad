"""Gain tuning: a tuned PID against the DCARC paper's PID on Case 1 set 2, then on a payload
sweep it was not tuned on; the study resumes from its storage; bad input."""

from __future__ import annotations

import json

import pytest

from linmotor import cli, scenarios
from linmotor.report.records import record

DURATION = 2.6  # two periods of the 5 rad/s sinusoid: transient and steady state

PAYLOADS = """
base = "dcarc-case1-set2"
controllers = ["PID"]
[set]
duration = 2.6
[[vary]]
path = "plant.motor.payload"
values = [0.0, 2.5, 5.0, 7.5, 10.0]
"""


def run_pid(params: dict, payload: float | None = None) -> dict:
    over = {"duration": DURATION, **{f"controllers[PID].params.{k}": v for k, v in params.items()}}
    if payload is not None:
        over["plant.motor.payload"] = payload
    return record(scenarios.load("dcarc-case1-set2", over).run("PID"))


@pytest.mark.slow
def test_tuned_pid_beats_the_papers_pid_and_holds_on_a_payload_sweep(tmp_path, capsys):
    sweep = tmp_path / "payloads.toml"
    sweep.write_text(PAYLOADS)
    out = tmp_path / "tune.json"
    code = cli.main(["tune", "dcarc-case1-set2", "-c", "PID", "--params", "kp,ki,kd", "--trials", "8",
                     "--duration", str(DURATION), "--storage", str(tmp_path / "t.sqlite"), "--evaluate", str(sweep),
                     "--json", str(out), "-q"])
    text = capsys.readouterr().out
    assert code == 0
    res = json.loads(out.read_text())
    assert res["trials"] == 8 and set(res["best_params"]) == {"kp", "ki", "kd"}
    paper = run_pid({})  # the preset's gains: Kp = 16000, Kd = 50, Ki = 300000 (eq (39)-(41))
    assert res["start_value"] == pytest.approx(paper["e_meas_rms_um"], rel=1e-12)  # measured L2[e]: the default
    # the best gains, run again independently: the same L2[e], >= 1.5x better (measured and true), no saturation
    best = run_pid(res["best_params"])
    assert best["e_meas_rms_um"] == pytest.approx(res["best_value"], rel=1e-12)
    assert paper["e_meas_rms_um"] / best["e_meas_rms_um"] >= 1.5
    assert paper["e_rms_um"] / best["e_rms_um"] >= 1.5
    assert best["saturated_fraction"] == 0.0
    # the snippet is a scenario-file entry that names the tuned gains
    assert "[[controllers]]" in text and 'preset = "PID"' in text and f"kp = {res['best_params']['kp']!r}" in text
    # on payloads 0-10 kg it was not tuned on (except 5 kg): better everywhere, never saturated
    ev = res["evaluation"]
    assert ev["best"]["cases"] == 5 and ev["best"]["failed"] == 0
    assert ev["best"]["saturated_fraction"]["max"] == 0.0
    assert ev["best"]["e_rms_um"]["max"] < ev["start"]["e_rms_um"]["max"] / 1.5
    assert run_pid(res["best_params"], 10.0)["e_rms_um"] == pytest.approx(
        ev["best"]["e_rms_um"]["max"], rel=1e-12)


@pytest.mark.slow
def test_study_resumes_from_its_storage(tmp_path, capsys):
    st = tmp_path / "s.sqlite"
    args = ["tune", "dcarc-case1-set2", "-c", "PID", "--params", "kp,kd", "--duration", "0.3", "--storage", str(st),
            "-q", "--json", str(tmp_path / "r.json")]
    assert cli.main(args + ["--trials", "5"]) == 0
    first = json.loads((tmp_path / "r.json").read_text())
    assert cli.main(args + ["--trials", "8"]) == 0
    second = json.loads((tmp_path / "r.json").read_text())
    capsys.readouterr()
    assert (first["trials"], second["trials"]) == (5, 8)
    assert second["study"] == first["study"] and second["best_value"] <= first["best_value"]
    import optuna

    study = optuna.load_study(study_name=second["study"], storage=f"sqlite:///{st}")
    assert len(study.trials) == 8 and study.trials[0].params == {"kp": 16000.0, "kd": 50.0}  # the start first


@pytest.mark.parametrize("extra, expect", [
    (["--params", "kq"], "--params 'kq' is invalid for PID: accepted are kp, kd, ki"),
    (["--params", "kp", "--range", "kp=5:1"], "--range 'kp=5:1' is invalid"),
    (["--params", "disturbance_ff"], "no default range"),
    (["--params", "kp", "--objective", "speed"], "--objective 'speed' is invalid"),
    (["--params", "kp", "--trials", "0"], "--trials"),
])
def test_bad_input(capsys, extra, expect):
    code = cli.main(["tune", "dcarc-case1-set2", "-c", "PID", *extra])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("linmotor: error: ") and expect in err, err


def test_storage_that_is_not_sqlite(tmp_path, capsys):
    junk = tmp_path / "junk.sqlite"
    junk.write_text("text")
    code = cli.main(["tune", "dcarc-case1-set2", "-c", "PID", "--params", "kp", "--storage", str(junk)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "is not an SQLite database" in err


def test_robust_worst_case_tuning_judges_every_case(tmp_path, capsys):
    sweep = tmp_path / "rob.toml"
    sweep.write_text('base = "dcarc-case1-set2"\ncontrollers = ["PID"]\n[set]\nduration = 0.6\n'
                     '[[vary]]\npath = "plant.motor.payload"\nvalues = [0.0, 10.0]\n')
    out = tmp_path / "r.json"
    assert cli.main(["tune", "dcarc-case1-set2", "-c", "PID", "--params", "kp,kd", "--trials", "6", "--robust",
                     str(sweep), "--aggregate", "worst", "--max-chattering", "0.5", "--json", str(out), "-q"]) == 0
    capsys.readouterr()
    res = json.loads(out.read_text())
    over = {f"controllers[PID].params.{k}": v for k, v in res["best_params"].items()}
    runs = [record(scenarios.load("dcarc-case1-set2", {"duration": 0.6, "plant.motor.payload": m, **over}).run("PID"))
            for m in (0.0, 10.0)]
    assert res["aggregate"] == "worst"
    assert res["best_value"] == pytest.approx(max(r["e_meas_rms_um"] for r in runs), rel=1e-12)
    assert max(r["chattering"] for r in runs) <= 0.5 and max(r["saturated_fraction"] for r in runs) == 0.0
    assert res["best_value"] <= res["start_value"]
