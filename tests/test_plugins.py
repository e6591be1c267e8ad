"""A user's controller, from an installed plugin (entry points) or a scenario's `plugins` key, is
usable by name in a scenario file and on the command line, like a built-in one."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from helpers import ROOT

PLUGIN = '''
"""A proportional-derivative law with velocity feedforward: a user's own controller."""
from dataclasses import dataclass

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


@dataclass(frozen=True)
class PDV(Controller):
    kp: float = 16000.0
    kd: float = 50.0
    kv: float = 0.2
    name: str = "PDV"

    def compile(self, ctx):
        return CompiledController(pdv_step, PARAMS.pack(kp=self.kp, kd=self.kd, kv=self.kv), STATE.pack(),
                                  params_layout=PARAMS, state_layout=STATE, signals_layout=SIGNALS)


preset("{name}", PDV, "a user's PD with velocity feedforward", kd=60.0)
'''

SCENARIO = '''
{plugins}
name = "plugged"
duration = 0.2
[plant]
units = "V"
motor = {{ mass = 0.1, viscous = 0.2, kf = 69.0 }}
[reference]
type = "sinusoid"
amplitude = 0.01
omega = 5.0
[[controllers]]
name = "{name}"
params = {{ kp = 20000.0 }}
[[controllers]]
name = "PID"
'''


def linmotor(*args, cwd, pythonpath=None):
    env = {**os.environ}
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join([str(pythonpath), env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, "-m", "linmotor", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=180)


def test_an_installed_plugin_controller_is_listed_and_runs_by_name(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "pdv_plugin.py").write_text(PLUGIN.replace("{name}", "PDV"))
    dist = site / "pdv_plugin-0.1.dist-info"  # what pip writes for an installed distribution
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: pdv-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[linmotor.controllers]\npdv = pdv_plugin\n")
    (tmp_path / "s.toml").write_text(SCENARIO.format(plugins="", name="PDV"))
    p = linmotor("list", cwd=tmp_path, pythonpath=site)
    assert p.returncode == 0 and "PDV" in p.stdout and "a user's PD" in p.stdout, p.stderr
    p = linmotor("show", "s.toml", cwd=tmp_path, pythonpath=site)
    assert p.returncode == 0 and "kd = 60.0" in p.stdout and "kp = 20000.0" in p.stdout, p.stderr
    p = linmotor("run", "s.toml", "--controller", "PDV", "--json", "-", cwd=tmp_path, pythonpath=site)
    assert p.returncode == 0, p.stderr
    rec = json.loads(p.stdout)[0]
    assert rec["controller"] == "PDV" and 0 < rec["e_max_um"] < 1e4
    p = linmotor("run", "s.toml", "--controller", "PDV", "--set", "controllers[PDV].params.kq=1", cwd=tmp_path,
                 pythonpath=site)
    assert p.returncode == 2 and "'kq' is invalid for PDV" in p.stderr and p.stderr.count("\n") == 1


def test_a_scenario_plugins_key_loads_a_module_beside_the_file(tmp_path):
    (tmp_path / "my_law.py").write_text(PLUGIN.replace("{name}", "MyLaw"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    f = tmp_path / "s.toml"
    f.write_text(SCENARIO.format(plugins='plugins = ["my_law"]', name="MyLaw"))
    p = linmotor("validate", f, cwd=elsewhere)
    assert p.returncode == 0 and "MyLaw" in p.stdout, p.stderr
    p = linmotor("run", f, "-c", "MyLaw", "--json", "-", cwd=elsewhere)
    assert p.returncode == 0 and json.loads(p.stdout)[0]["controller"] == "MyLaw", p.stderr
    f.write_text(SCENARIO.format(plugins='plugins = ["no_such_module_here"]', name="MyLaw"))
    p = linmotor("validate", f, cwd=elsewhere)
    assert p.returncode == 2 and "plugins[0]" in p.stderr and "no_such_module_here" in p.stderr
    assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr


def test_without_the_plugin_the_name_is_unknown(tmp_path):
    (tmp_path / "s.toml").write_text(SCENARIO.format(plugins="", name="PDV"))
    p = linmotor("validate", "s.toml", cwd=tmp_path)
    assert p.returncode == 2 and "'PDV' is invalid" in p.stderr and "PID" in p.stderr
