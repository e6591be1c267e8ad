"""The exported C step is the simulated step: every built-in controller's C module, run in the
simulated loop (software in the loop), gives the numba run bit for bit; a plugin's own C gets the
same check; the runtime replays a run's inputs from its measured positions; float32 stays within
the bounds docs/deploy.md states."""

from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest

import linmotor as lm
from helpers import cli, cli_process, one_line_error, write
from linmotor.deploy.precision import precision_change
from linmotor.deploy.runtime import runtime
from linmotor.deploy.sil import run_c

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed (apt-get install gcc)")

DCARC = ("PID", "ARC", "DCARC1", "DCARC2", "DCARC1-fast")
PADOB = ("DOB", "PI-DOB", "PADOB", "PADOB-paper")
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-ffp-contract=off"]


def _scenario(name: str):
    if name in DCARC:
        return lm.load_scenario("dcarc-case1-set1")
    if name.startswith("PADOB"):  # a period of 0.2 s: the learning laws take over within the run (at 0.4 s)
        return lm.load_scenario("padob-case1", {"reference.omega": 10 * math.pi})
    return lm.load_scenario("padob-case1")


def _same(a, b) -> list:
    """The recorded arrays in which two results differ (an empty list: bit for bit the same)."""
    diff = [f for f in ("y", "v_meas", "u_cmd", "u", "state")
            if not np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True)]
    assert list(a.signals) == list(b.signals)
    return diff + [k for k in a.signals if not np.array_equal(a.signals[k], b.signals[k], equal_nan=True)]


@pytest.mark.parametrize("name", DCARC + PADOB)
def test_the_c_step_in_the_loop_is_the_numba_run_bit_for_bit(name):
    s = _scenario(name)
    d = 0.6 if name in PADOB else 0.4
    a = s.run(name, d)
    b = run_c(s, name, d)
    assert b.info.backend == "c" and a.info.backend == "compiled"
    assert _same(a, b) == []
    assert np.any(a.u_cmd != 0.0)
    if name.startswith("PADOB"):
        assert a.signals["phase"][-1] == 1.0  # the learning law (17)-(18) ran in C too


def test_the_exported_module_compiles_with_the_strict_flags_and_changes_with_the_scenario(tmp_path):
    rc, out, err = cli("export", "c", "dcarc-case1-set1", "-c", "DCARC1", "-c", "PID", "--out", tmp_path / "m")
    assert rc == 0, err
    for n in ("DCARC1", "PID"):
        c, h = tmp_path / "m" / f"{n}.c", tmp_path / "m" / f"{n}.h"
        assert "#include <math.h>" in c.read_text() and "malloc" not in c.read_text()
        r = subprocess.run(["gcc", *STRICT, "-c", str(c), "-o", str(tmp_path / f"{n}.o")], capture_output=True,
                           text=True)
        assert r.returncode == 0, r.stderr
        assert (f"double {n}_step(const {n}_params *p, {n}_state *s, long k, double t, double y, double v,\n"
                "    const double ref[4], double u_prev);") in h.read_text()
    text = (tmp_path / "m" / "PID.c").read_text()
    assert ".kp = 16000.0" in text
    rc, _, err = cli("export", "c", "dcarc-case1-set1", "-c", "PID", "--set", "controllers[0].params.kp=12345",
                     "--out", tmp_path / "m2")
    assert rc == 0, err
    assert ".kp = 12345.0" in (tmp_path / "m2" / "PID.c").read_text()


def test_run_backend_c_prints_the_numba_runs_metrics():
    args = ("run", "dcarc-case1-set1", "-c", "DCARC1", "--duration", "0.2", "--json", "-")
    rc, out, err = cli(*args)
    rc2, out2, err2 = cli(*args, "--backend", "c")
    assert rc == 0 and rc2 == 0, err + err2
    a, b = json.loads(out)[0], json.loads(out2)[0]
    assert b.pop("backend") == "c"
    a.pop("sim_wall_s"), b.pop("sim_wall_s")
    assert a == b


def test_bad_backend_precision_and_a_missing_compiler_are_one_line(tmp_path, monkeypatch):
    rc, _, err = cli("run", "dcarc-case1-set1", "-c", "PID", "--backend", "fortran")
    assert rc == 2 and one_line_error(err) and "--backend 'fortran'" in err and "compiled, c" in err
    rc, _, err = cli("run", "dcarc-case1-set1", "-c", "PID", "--precision", "float32")
    assert rc == 2 and one_line_error(err) and "--backend c" in err
    monkeypatch.setenv("CC", "/nonexistent/gcc")
    r = cli("run", "dcarc-case1-set1", "-c", "PID", "--backend", "c")
    assert r.returncode == 1 and one_line_error(r.stderr) and "install it" in r.stderr and "gcc" in r.stderr
    r = cli("export", "c", "dcarc-case1-set1", "-c", "PID", "--out", tmp_path)
    assert r.returncode == 0 and "written unchecked" in r.stderr and (tmp_path / "PID.c").is_file()


@pytest.mark.parametrize("name", ("DCARC1", "DOB", "PADOB"))
def test_the_runtime_replays_a_runs_inputs_from_its_measured_positions(name):
    s = _scenario(name)
    d = 0.5
    res = s.run(name, d)
    ctrl = lm.runtime(s, name, duration=d)
    u_max = s.stage.actuator.u_max
    for _ in range(2):  # and again after reset()
        u = np.array([ctrl.step(float(res.y[k]), k * ctrl.Ts) for k in range(res.y.size)])
        assert ctrl.u_cmd == res.u_cmd[-1]
        assert np.array_equal(u, np.minimum(np.maximum(res.u_cmd, -u_max), u_max))
        assert np.array_equal(u, res.u)  # delay = 0: the saturated input is the applied one
        assert ctrl.signals == {k: float(v[-1]) for k, v in res.signals.items()}
        ctrl.reset()
    fresh = lm.runtime(s, name, duration=d).state
    assert ctrl.k == 0 and all(np.array_equal(ctrl.state[k], fresh[k]) for k in fresh)
    with pytest.raises(ValueError, match=r"sample k = 2500 is invalid: accepted are samples 0 to 2499"):
        for k in range(2501):
            ctrl.step(0.0, k * ctrl.Ts)


def test_the_runtime_names_its_state_and_signals():
    ctrl = runtime("dcarc-case1-set1", "DCARC1", duration=0.01)
    assert list(ctrl.state)[:3] == ["started", "e_prev", "p_prev"]
    assert np.array_equal(ctrl.state["theta"], [0.1, 0.2, 0.1] + [0.0] * 7)
    ctrl.step(1e-6, 0.0)
    assert ctrl.state["started"] == 1.0 and set(ctrl.signals) >= {"p", "u_a", "u_s", "de"}


# the bounds of docs/deploy.md (the float32 table): |change of L2[e]| and |change of e_M| [um]
FLOAT32_BOUND_UM = {"DCARC1": 0.05, "PID": 0.05, "DOB": 0.05}


@pytest.mark.parametrize("name", sorted(FLOAT32_BOUND_UM))
def test_float32_changes_the_error_within_the_documented_bound(name):
    s = _scenario(name) if name in DCARC else lm.load_scenario("padob-case1")
    ch = precision_change(s, name, 1.0)
    assert ch["status"] == "ok"
    assert abs(ch["dL2_um"]) <= FLOAT32_BOUND_UM[name] and abs(ch["deM_um"]) <= FLOAT32_BOUND_UM[name]
    assert ch["du_replay_max"] > 0.0  # float32 is not double: the check could fail


PLUGIN = '''
from dataclasses import dataclass

from linmotor.codegen import CBody
from linmotor.control.base import CompiledController, Controller
from linmotor.control.registry import preset
from linmotor.jit import njit
from linmotor.layout import Layout

PARAMS = Layout("PDVParams", "kp", "kd", "kv")
STATE = Layout("PDVState")
SIGNALS = Layout("PDVSignals", "u_p", header=False)
P, G = PARAMS.at, SIGNALS.at


@njit(cache=False)
def pdv_step(k, t, y, v, ref, u_prev, p, s, sig):
    sig[G.u_p] = p[P.kp] * (ref[0] - y)
    return sig[G.u_p] + p[P.kd] * (ref[1] - v) + p[P.kv] * ref[1]


C_STEP = """
LM_STEP_SIGNATURE
{
    (void)k; (void)t; (void)u_prev;
    s->sig[G(u_p)] = p->kp * (real)(ref[RF_pos] - y);
    return s->sig[G(u_p)] + p->kd * ((real)ref[RF_vel] - v) + p->kv * (real)ref[RF_vel]%s;
}
"""


@dataclass(frozen=True)
class PDV(Controller):
    kp: float = 16000.0
    kd: float = 50.0
    kv: float = 0.2
    name: str = "PDV"
    c_body = CBody(text=C_STEP % "{extra}")

    def compile(self, ctx):
        return CompiledController(pdv_step, PARAMS.pack(kp=self.kp, kd=self.kd, kv=self.kv), STATE.pack(),
                                  params_layout=PARAMS, state_layout=STATE, signals_layout=SIGNALS)


preset("PDV", PDV, "a user's PD with velocity feedforward and its own C")
'''

SCENARIO = '''
plugins = ["pdv_c"]
name = "plugged"
duration = 0.2
[plant]
units = "V"
motor = { mass = 0.1, viscous = 0.2, kf = 69.0 }
[reference]
type = "sinusoid"
amplitude = 0.01
omega = 5.0
[[controllers]]
name = "PDV"
params = { kp = 20000.0 }
'''


@pytest.mark.slow
@pytest.mark.parametrize("extra, same", (("", True), (" + 1e-12", False)))
def test_a_plugin_controller_with_its_own_c_gets_the_same_check(tmp_path, extra, same):
    write(tmp_path / "pdv_c.py", PLUGIN.replace("{extra}", extra))
    write(tmp_path / "s.toml", SCENARIO)
    args = ("run", tmp_path / "s.toml", "--json", "-")
    a = cli_process(*args, cwd=tmp_path)
    b = cli_process(*args, "--backend", "c", cwd=tmp_path)
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    ra, rb = json.loads(a.stdout)[0], json.loads(b.stdout)[0]
    assert (ra["e_max_um"] == rb["e_max_um"] and ra["u_rms"] == rb["u_rms"]) is same
    e = cli_process("export", "c", tmp_path / "s.toml", "--out", tmp_path / "out", cwd=tmp_path)
    assert e.returncode == 0 and (tmp_path / "out" / "PDV.c").is_file(), e.stderr


@pytest.mark.slow
def test_a_controller_without_c_is_one_line(tmp_path):
    plugin = PLUGIN.replace("    c_body = CBody(text=C_STEP % \"{extra}\")\n", "")
    write(tmp_path / "pdv_c.py", plugin)
    write(tmp_path / "s.toml", SCENARIO)
    r = cli_process("export", "c", tmp_path / "s.toml", "--out", tmp_path / "out", cwd=tmp_path)
    assert r.returncode == 2 and one_line_error(r.stderr)
    assert "pdv_c.pdv_step has no C body" in r.stderr and "c_body" in r.stderr
    assert not (tmp_path / "out").exists()


def test_export_bench_prints_the_cost_per_step():
    rc, out, err = cli("export", "c", "dcarc-case1-set1", "-c", "PID", "--bench", "--json", "-")
    assert rc == 0, err
    rec = json.loads(out)[0]
    assert rec["calls"] >= 100_000 and 0 < rec["ns_per_step"] < 1e5
    assert rec["object"]["text"] > 0 and rec["params_bytes"] == 8 * 10
    if shutil.which("valgrind"):
        assert 10 < rec["instructions_per_step"] < 10_000
    if not shutil.which("arm-none-eabi-gcc"):
        assert rec["arm"].startswith("skipped: arm-none-eabi-gcc not found")
    assert "ns per step (median of 100000 calls)" in err


def test_a_diverging_c_run_is_reported_as_the_numba_run_is():
    s = lm.load_scenario("dcarc-case1-set1", {"sim.travel": "1e-6"})  # the first move leaves the travel range
    with pytest.raises(lm.SimulationDiverged) as a:
        s.run("PID", 0.2)
    with pytest.raises(lm.SimulationDiverged) as b:
        run_c(s, "PID", 0.2)
    assert str(a.value) == str(b.value) and b.value.result.info.backend == "c"
    assert _same(a.value.result, b.value.result) == []


def test_the_target_example_of_docs_deploy_compiles_against_the_exported_module(tmp_path):
    from helpers import ROOT

    text = (ROOT / "docs" / "deploy.md").read_text(encoding="utf-8")
    example = next(b for b in text.split("```c\n")[1:] if "controller_isr" in b).split("```")[0]
    write(tmp_path / "isr.c", example)
    rc, _, err = cli("export", "c", "dcarc-case1-set1", "-c", "DCARC1", "--out", tmp_path / "m")
    assert rc == 0, err
    r = subprocess.run(["gcc", *STRICT, "-DU_MAX=10.0", "-I", str(tmp_path / "m"), "-c", str(tmp_path / "isr.c"),
                        "-o", str(tmp_path / "isr.o")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
