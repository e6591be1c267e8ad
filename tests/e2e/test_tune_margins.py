"""Tuning under stability-margin constraints: every trial's loop model (that of `linmotor analyze`)
is checked first; the best gains keep the margins when analysed independently; a trial that misses
them is pruned without being simulated; a law without a linear model is tuned without them."""

from __future__ import annotations

import json
import re

import pytest

from linmotor import cli, scenarios
from linmotor.analysis import loop_model, margins
from linmotor.report.records import record

KEYS = ("crossover_hz", "phase_margin_deg", "gain_margin_db", "sensitivity_peak_db", "modulus_margin")


def _analysis(name: str, controller: str, params: dict, **over) -> dict:
    s = scenarios.load(name, {**over, **{f"controllers[{controller}].params.{k}": v for k, v in params.items()}})
    return margins(loop_model(s.stage, s.controller(controller), s.options))


def _tune(capsys, *args):
    code = cli.main(["tune", *args, "-q"])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.slow
def test_tuned_demo_pid_keeps_the_default_margins_when_analysed_independently(tmp_path, capsys):
    out = tmp_path / "t.json"
    code, text, _ = _tune(capsys, "demo", "-c", "PID", "--params", "kp,ki,kd", "--trials", "12", "--duration", "0.3",
                          "--storage", str(tmp_path / "t.sqlite"), "--json", str(out))
    assert code == 0
    res = json.loads(out.read_text())
    assert res["constraints"]["min_phase_margin_deg"] == 30.0 and res["constraints"]["max_sensitivity_db"] == 6.0
    assert res["constraints"]["min_gain_margin_db"] == 6.0 and res["margins_constrained"] is True
    # the printed best parameters (repr digits) rerun to the same metric, bit for bit
    line = next(ln for ln in text.splitlines() if ln.startswith("# best parameters: "))
    printed = {k: float(v) for k, v in re.findall(r"(\w+) = ([-+0-9.eE]+)", line)}
    assert printed == res["best_params"]
    rerun = record(scenarios.load("demo", {"duration": 0.3, **{f"controllers[PID].params.{k}": v
                                                                 for k, v in printed.items()}}).run("PID"))
    assert rerun["e_meas_rms_um"] == res["best_value"]
    # an independent analysis of the best parameters: within the defaults, and the margins reported
    m = _analysis("demo", "PID", printed)
    assert m["closed_loop_stable"] and m["phase_margin_deg"] >= 30.0 and m["sensitivity_peak_db"] <= 6.0
    assert m["gain_margin_db"] is None or m["gain_margin_db"] >= 6.0
    for k in KEYS:
        assert res["best_margins"][k] == pytest.approx(m[k], rel=1e-9)
    start = _analysis("demo", "PID", res["start_params"])
    for k in KEYS:
        assert res["start_margins"][k] == pytest.approx(start[k], rel=1e-9)
    assert "best margins: stable yes" in text and "start margins: stable yes" in text
    # it did improve on the start under those constraints
    assert res["best_value"] < res["start_value"]


@pytest.mark.slow
def test_case1_set2_pid_tuned_with_the_defaults_keeps_them(capsys):
    """The issue's command, as written: the whole 10.1 s scenario, 30 trials."""
    code, out, _ = _tune(capsys, "dcarc-case1-set2", "-c", "PID", "--params", "kp,ki,kd", "--trials", "30",
                         "--json", "-")
    assert code == 0
    res = json.loads(out)
    b = res["best_margins"]
    assert b["closed_loop_stable"] and b["phase_margin_deg"] >= 30 and b["sensitivity_peak_db"] <= 6
    assert b["gain_margin_db"] is None or b["gain_margin_db"] >= 6
    m = _analysis("dcarc-case1-set2", "PID", res["best_params"])
    for k in KEYS:
        assert b[k] == pytest.approx(m[k], rel=1e-9)
    assert res["best_value"] < res["start_value"] and res["trials"] == 30


@pytest.mark.slow
def test_a_trial_that_misses_the_margins_is_pruned_before_it_is_simulated(tmp_path, capsys):
    """kp 50-100x the preset's with kd = 50: every such loop is unstable or has little phase margin."""
    out = tmp_path / "p.json"
    st = tmp_path / "p.sqlite"
    code, _, _ = _tune(capsys, "demo", "-c", "PID", "--params", "kp", "--range", "kp=8e5:1.6e6", "--trials", "3",
                       "--duration", "0.1", "--storage", str(st), "--json", str(out))
    assert code == 0
    res = json.loads(out.read_text())
    assert res["trials"] == 3 and res["pruned_trials"] == 2 and res["feasible_trials"] == 1
    assert res["best_params"] == {"kp": 16000.0}       # only the start met the constraints
    import optuna

    study = optuna.load_study(study_name=res["study"], storage=f"sqlite:///{st}")
    pruned = [t for t in study.trials if t.state == optuna.trial.TrialState.PRUNED]
    assert len(pruned) == 2
    for t in pruned:
        assert "metrics" not in t.user_attrs          # never simulated
        m = _analysis("demo", "PID", t.params)        # and rightly pruned
        assert (not m["closed_loop_stable"] or m["phase_margin_deg"] < 30 or m["sensitivity_peak_db"] > 6
                or (m["gain_margin_db"] is not None and m["gain_margin_db"] < 6))
        assert t.user_attrs["pruned"] in ("unstable", "margins")


def test_starting_gains_that_miss_a_margin_are_simulated_but_never_the_best(capsys):
    """The demo's PID has PM 54.8 deg: with --min-phase-margin 80 nothing is feasible (exit 1)."""
    code, _, err = _tune(capsys, "demo", "-c", "PID", "--params", "kp", "--range", "kp=15000:17000",
                         "--trials", "2", "--duration", "0.05", "--min-phase-margin", "80")
    assert code == 1 and "phase margin >= 80 deg" in err and "on every case" in err, err
    assert "1 pruned by the margins" in err and "1 simulated" in err


def test_a_margin_switched_off_is_noted_and_recorded(capsys):
    code, out, err = _tune(capsys, "demo", "-c", "PID", "--params", "kp", "--trials", "1", "--duration", "0.05",
                           "--max-sensitivity-db", "none", "--min-gain-margin", "0", "--json", "-")
    assert code == 0
    res = json.loads(out)
    assert res["constraints"]["max_sensitivity_db"] is None and res["constraints"]["min_gain_margin_db"] is None
    assert res["constraints"]["min_phase_margin_deg"] == 30.0
    assert any("--max-sensitivity-db off" in n for n in res["margin_notes"])
    assert any("--min-gain-margin off" in n for n in res["margin_notes"])


@pytest.mark.parametrize("opt, value", [("--min-phase-margin", "-5"), ("--max-sensitivity-db", "x"),
                                        ("--min-gain-margin", "inf")])
def test_a_bad_margin_limit_is_one_line(capsys, opt, value):
    code = cli.main(["tune", "demo", "-c", "PID", "--params", "kp", opt, value])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and opt in err and "0 or none" in err, err


@pytest.mark.slow
def test_padob_is_constrained_on_the_dob_of_its_first_phase(capsys):
    code, out, err = _tune(capsys, "padob-case1", "-c", "PADOB", "--params", "K0", "--trials", "1",
                           "--duration", "0.05", "--json", "-")
    assert code == 0, err
    res = json.loads(out)
    assert res["margins_constrained"] and any("DOB of its first phase" in n for n in res["margin_notes"])
    dob = _analysis("padob-case1", "DOB", {"K0": res["start_params"]["K0"]})  # the scenario's DOB: the same law (14)
    s = scenarios.load("padob-case1")
    same = all(getattr(s.controller("DOB"), f) == getattr(s.controller("PADOB"), f)
               for f in ("Mn", "Bn", "K0", "lam", "q_kind", "q_order", "q_bandwidth"))
    assert same
    for k in KEYS:
        assert res["start_margins"][k] == pytest.approx(dob[k], rel=1e-9)


PLUGIN = '''
from dataclasses import dataclass, field

from linmotor.components import check_fields, spec
from linmotor.control.base import CompiledController, Controller
from linmotor.control.registry import preset
from linmotor.jit import njit
from linmotor.layout import Layout

PARAMS = Layout("PNParams", "kp", "kd")
STATE = Layout("PNState")
SIGNALS = Layout("PNSignals", "u_p", header=False)
P, G = PARAMS.at, SIGNALS.at


@njit(cache=True)
def pn_step(k, t, y, v, ref, u_prev, p, s, sig):
    sig[G.u_p] = p[P.kp] * (ref[0] - y)
    return sig[G.u_p] + p[P.kd] * (ref[1] - v)


@dataclass(frozen=True)
class PN(Controller):
    kp: float = field(default=16000.0, metadata=spec("V/m", ge=0.0, force=True, doc="proportional gain"))
    kd: float = field(default=50.0, metadata=spec("V/(m/s)", ge=0.0, force=True, doc="derivative gain"))
    name: str = "PN"

    def __post_init__(self):
        check_fields(self)

    def compile(self, ctx):
        return CompiledController(pn_step, PARAMS.pack(kp=self.kp, kd=self.kd), STATE.pack(),
                                  params_layout=PARAMS, state_layout=STATE, signals_layout=SIGNALS)


preset("PN", PN, "PD without a linear model")
'''


def test_a_plugin_without_a_linear_model_is_tuned_without_margins_and_says_so(tmp_path, capsys):
    (tmp_path / "pn_law.py").write_text(PLUGIN)
    (tmp_path / "s.toml").write_text(
        'plugins = ["pn_law"]\nname = "pn"\nduration = 0.05\n[plant]\nunits = "V"\n'
        'motor = { mass = 0.1, viscous = 0.2, kf = 69.0 }\n[reference]\ntype = "sinusoid"\namplitude = 0.01\n'
        'omega = 5.0\n[[controllers]]\nname = "PN"\n')
    code = cli.main(["tune", str(tmp_path / "s.toml"), "-c", "PN", "--params", "kp", "--trials", "2",
                     "--json", str(tmp_path / "r.json")])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    res = json.loads((tmp_path / "r.json").read_text())
    assert res["margins_constrained"] is False and res["pruned_trials"] == 0
    assert res["best_margins"] is None and res["start_margins"] is None
    assert "tuned without margin constraints" in cap.err and "tuned without margin constraints" in cap.out


# ---- robust over a mode and a current loop, p90, Pareto front -------------------------------------

ROBUST = """
base = "dcarc-case1-set2"
controllers = ["PID"]
[set]
duration = 0.15
[[vary]]
path = "plant.flexible.frequency"
values = [400.0, 800.0]
[[vary]]
path = "plant.amplifier.bandwidth"
values = [1000.0, 3000.0]
"""
ROBUST_CASES = [{"plant.flexible.frequency": f, "plant.amplifier.bandwidth": b}
                for f in (400.0, 800.0) for b in (1000.0, 3000.0)]


@pytest.mark.slow
def test_robust_tuning_over_a_mode_and_a_current_loop_keeps_the_margins_on_every_case(tmp_path, capsys):
    import numpy as np

    sw = tmp_path / "rob.toml"
    sw.write_text(ROBUST)
    code, out, _ = _tune(capsys, "dcarc-case1-set2", "-c", "PID", "--params", "kp,kd", "--trials", "6",
                         "--robust", str(sw), "--aggregate", "p90", "--json", "-")
    assert code == 0
    res = json.loads(out)
    assert res["aggregate"] == "p90"
    over = {f"controllers[PID].params.{k}": v for k, v in res["best_params"].items()}
    ms = [_analysis("dcarc-case1-set2", "PID", res["best_params"], **c) for c in ROBUST_CASES]
    for m in ms:   # the margins hold on every case of the sweep
        assert m["closed_loop_stable"] and m["phase_margin_deg"] >= 30 and m["sensitivity_peak_db"] <= 6
    b = res["best_margins"]   # and the reported ones are the worst case
    assert b["phase_margin_deg"] == pytest.approx(min(m["phase_margin_deg"] for m in ms), rel=1e-9)
    assert b["sensitivity_peak_db"] == pytest.approx(max(m["sensitivity_peak_db"] for m in ms), rel=1e-9)
    assert b["modulus_margin"] == pytest.approx(min(m["modulus_margin"] for m in ms), rel=1e-9)
    runs = [record(scenarios.load("dcarc-case1-set2", {"duration": 0.15, **c, **over}).run("PID"))
            for c in ROBUST_CASES]
    assert res["best_value"] == pytest.approx(float(np.percentile([r["e_meas_rms_um"] for r in runs], 90)),
                                              rel=1e-12)


@pytest.mark.slow
def test_two_objectives_give_a_pareto_front_as_table_figure_and_json(tmp_path, capsys):
    out_dir = tmp_path / "par"
    code, out, _ = _tune(capsys, "demo", "-c", "PID", "--params", "kp,kd", "--trials", "8", "--duration", "0.2",
                         "--objectives", "e_meas_rms_um,chattering", "--out", str(out_dir), "--json", "-")
    assert code == 0
    res = json.loads(out)
    front = res["pareto"]
    assert res["objectives"] == ["e_meas_rms_um", "chattering"] and front
    vals = [(p["objectives"]["e_meas_rms_um"], p["objectives"]["chattering"]) for p in front]
    for a in vals:   # no point of the front dominates another
        assert not any(b != a and b[0] <= a[0] and b[1] <= a[1] for b in vals)
    for p in front:  # each within the margins, its objectives those of a rerun
        m = p["margins"]
        assert m["closed_loop_stable"] and m["phase_margin_deg"] >= 30 and m["sensitivity_peak_db"] <= 6
    p = front[0]
    r = record(scenarios.load("demo", {"duration": 0.2, **{f"controllers[PID].params.{k}": v
                                                           for k, v in p["params"].items()}}).run("PID"))
    assert (r["e_meas_rms_um"], r["chattering"]) == (p["objectives"]["e_meas_rms_um"], p["objectives"]["chattering"])
    assert res["best_value"] == min(v[0] for v in vals)
    assert (out_dir / "tune_pareto.png").stat().st_size > 0 and (out_dir / "tune_pareto.svg").exists()
    import pandas as pd

    table = pd.read_csv(out_dir / "pareto.csv")
    assert len(table) == len(front) and {"kp", "kd", "e_meas_rms_um", "chattering", "phase_margin_deg"} <= set(table)


@pytest.mark.parametrize("extra, expect", [
    (["--objectives", "e_meas_rms_um"], "--objectives 'e_meas_rms_um' is invalid"),
    (["--objectives", "e_meas_rms_um,speed"], "--objectives 'e_meas_rms_um,speed' is invalid"),
    (["--objectives", "e_meas_rms_um,chattering", "--objective", "e_rms_um"], "--objective 'e_rms_um' is invalid "
                                                                               "with --objectives"),
    (["--out", "x"], "--out x: accepted only with --objectives"),
    (["--aggregate", "p50"], "--aggregate"),
])
def test_bad_objectives_and_out(capsys, extra, expect):
    code = cli.main(["tune", "demo", "-c", "PID", "--params", "kp", *extra])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and expect in err, err
