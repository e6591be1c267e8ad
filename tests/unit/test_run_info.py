"""The typed record of a run (RunInfo), the labels given to simulate/Scenario.run, the loop's
named bundles and the one loop source behind every backend."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from linmotor import scenarios
from linmotor.control.base import CompiledController
from linmotor.plant import Motor, Plant
from linmotor.plant.sensors import Encoder
from linmotor.plant.stage import Stage
from linmotor.reference.base import Window
from linmotor.sim import Failure, Result, RunInfo, SimulationDiverged, prepare, simulate
from linmotor.sim.engine import loop_inputs

from helpers import DCARC_REF, ZERO_REF, Sequence, dcarc_pid, sequence_step
from test_engine import _rich_stage, assert_results_identical


class PySequence(Sequence):
    """Sequence whose step is the plain Python function (not compiled)."""

    name = "py-sequence"

    def compile(self, ctx):
        cc = super().compile(ctx)
        return CompiledController(sequence_step.py_func, cc.params, cc.state, cc.signal_names)


def test_a_plain_python_step_runs_the_same_loop_bit_identically():
    stage = Stage(Plant(Motor(1.0, viscous=2.0)), Encoder(1e-7))
    u = np.sin(np.arange(300) * 0.05)
    a = simulate(stage, Sequence(u, kx=-50.0, kv=-3.0), ZERO_REF, 300 * 2e-4)
    b = simulate(stage, PySequence(u, kx=-50.0, kv=-3.0), ZERO_REF, 300 * 2e-4)
    assert a.info.backend == "compiled" and b.info.backend == "python"
    assert_results_identical(a, b)
    assert np.any(a.y != 0.0)


def test_python_backend_diverges_like_the_compiled_loop():
    stage = Stage(Plant(Motor(1.0), x0=1e-3), Encoder(0.0))
    got = []
    for backend in ("compiled", "python"):
        with pytest.raises(SimulationDiverged) as info:
            simulate(stage, Sequence(np.zeros(1), kx=1e4), ZERO_REF, 1.0, travel=0.05, backend=backend)
        got.append(info.value)
    a, b = got
    assert str(a) == str(b) and a.sample == b.sample and a.signal == b.signal == "x"
    assert a.result.info.failure == b.result.info.failure
    assert_results_identical(a.result, b.result)


def test_info_of_a_run():
    stage = _rich_stage()
    r = simulate(stage, dcarc_pid(), DCARC_REF, 0.02, delay=1, substeps=4)
    i = r.info
    assert isinstance(i, RunInfo)
    assert (i.controller, i.Ts, i.substeps, i.delay, i.u_max, i.resolution, i.kf) == ("PID", 2e-4, 4, 1, 0.55,
                                                                                     0.5e-6, 69.0)
    assert i.duration == 100 * 2e-4 and i.backend == "compiled" and i.sim_wall_s > 0.0
    assert i.scenario == "" and i.title == "PID" and i.label == "PID"
    assert i.status == "ok" == r.status and i.failure is None
    assert i.position_state == 0 and i.state_names is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        i.title = "x"
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.info = i  # a result is not patched after it is built


def test_a_diverged_run_says_where_in_its_info():
    stage = Stage(Plant(Motor(1.0), x0=1e-3), Encoder(0.0))
    u = np.zeros(100)
    u[37] = np.nan
    with pytest.raises(SimulationDiverged) as info:
        simulate(stage, Sequence(u), ZERO_REF, 0.02)
    exc = info.value
    f = exc.result.info.failure
    assert f == Failure(time=exc.time, sample=37, signal="u", reason=f.reason) and exc.sample == 37
    assert "returned u = " in f.reason and "nan" in f.reason
    assert exc.result.status == f"diverged at t = {exc.time:.6g} s (sample 37): {f.reason}"
    assert exc.result.info.duration == pytest.approx(38 * 2e-4)


def test_labels_go_in_through_simulate():
    stage = _rich_stage()
    wins = [("hold", 0.002, 0.006), Window("hold", 0.01, 0.012)]
    r = simulate(stage, dcarc_pid(), DCARC_REF, 0.02, scenario="mine", title="my run", windows=wins)
    assert r.info.scenario == "mine" and r.info.title == "my run" and r.info.label == "my run"
    assert r.windows["hold"] == [(0.002, 0.006), (0.01, 0.012)]
    m = r.metrics()
    sel = ((r.t >= 0.002) & (r.t <= 0.006)) | ((r.t >= 0.01) & (r.t <= 0.012))
    assert m["hold_e_max_um"] == pytest.approx(np.max(np.abs(r.e[sel])) * 1e6)
    plain = simulate(stage, dcarc_pid(), DCARC_REF, 0.02)
    assert "hold" not in plain.windows and "hold_e_max_um" not in plain.metrics()
    assert_results_identical(r, plain)  # labels change no number


@pytest.mark.parametrize("kw, word", [
    (dict(scenario=3), "scenario = 3"),
    (dict(title=1.5), "title = 1.5"),
    (dict(windows=[("w", 0.3, 0.1)]), "windows = "),
    (dict(windows=[("", 0.0, 0.1)]), "windows = "),
    (dict(windows=[("w", 0.0, float("nan"))]), "windows = "),
    (dict(windows=[("w", 0.1)]), "windows = "),
    (dict(windows="w"), "windows = 'w'"),
])
def test_bad_labels_are_named(kw, word):
    stage = Stage(Plant(Motor(1.0)), Encoder(0.0))
    with pytest.raises(ValueError, match="is invalid: accepted is") as info:
        simulate(stage, Sequence(np.zeros(1)), ZERO_REF, 0.01, **kw)
    assert str(info.value).startswith(word)


def test_scenario_run_labels_its_result_without_patching_it(tmp_path):
    from linmotor.scenarios.builtin import builtin_dir

    f = tmp_path / "win.toml"
    f.write_text((builtin_dir() / "demo.toml").read_text() + '\n[[windows]]\nname = "w"\nt0 = 0.5\nt1 = 1.0\n')
    sc = scenarios.load(str(f))
    r = sc.run("PID", duration=1.0)
    assert r.info.scenario == sc.name and r.info.title == f"{sc.name}: PID"
    assert r.windows["w"] == [(0.5, 1.0)] and "w_e_max_um" in r.metrics()
    t = sc.run("PID", duration=1.0, title="other")
    assert t.info.title == "other"
    assert_results_identical(r, t)


def test_save_load_keeps_the_info(tmp_path):
    stage = Stage(Plant(Motor(1.0), x0=1e-3), Encoder(0.0))
    with pytest.raises(SimulationDiverged) as info:
        simulate(stage, Sequence(np.zeros(1), kx=1e4), ZERO_REF, 1.0, travel=0.05, title="t")
    res = info.value.result
    back = Result.load(res.save(tmp_path / "d"))
    assert back.info == res.info and back.info.failure.signal == "x" and back.status == res.status


def test_a_result_saved_with_the_former_meta_dict_loads(tmp_path):
    """Files written before RunInfo: ``meta`` without status/failure/title, ``status`` beside it."""
    n = 4
    meta = {"meta": {"controller": "PID", "Ts": 2e-4, "substeps": 10, "delay": 0, "u_max": 10.0,
                     "resolution": 5e-7, "kf": 69.0, "duration": n * 2e-4, "backend": "compiled",
                     "sim_wall_s": 0.01, "scenario": "demo", "title": "demo: PID"},
            "windows": {}, "final_window": [0.0, 6e-4], "period": None, "status": "ok", "signal_names": []}
    z = np.zeros(n)
    np.savez(tmp_path / "old.npz", t=np.arange(n) * 2e-4, ref=np.zeros((n, 4)), state=np.zeros((n, 2)), y=z,
             v_meas=z, u_cmd=z, u=z, meta=np.array(json.dumps(meta)))
    r = Result.load(tmp_path / "old.npz")
    assert r.info.controller == "PID" and r.info.u_max == 10.0 and r.info.title == "demo: PID"
    assert r.status == "ok" and r.info.failure is None and r.duration == n * 2e-4


def test_the_loop_takes_named_bundles_of_fixed_types():
    from linmotor.sim import loop as L

    prep = prepare(_rich_stage(), dcarc_pid(), DCARC_REF, 0.01)
    li = loop_inputs(prep)
    assert type(li.limits) is L.Limits and li.limits.u_max == 0.55 and li.limits.delay == 0
    assert type(li.plant.nsub) is int and type(li.sensor.q) is float
    # two bundles swapped are a type error, not a silently wrong run
    with pytest.raises(TypeError):
        L.run_loop(li.step, li.control, li.plant, li.limits, li.sensor, li.out)
    # one compiled version for every controller (the step is a first-class function)
    assert len(L.run_loop.signatures) == 1
    status, k = L.run_loop(li.step, li.control, li.plant, li.sensor, li.limits, li.out)
    assert (status, k) == (L.OK, prep.n)
    assert L.python_loop() is L.run_loop.py_func
