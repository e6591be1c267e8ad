"""A user's controller or force term, from an installed plugin (entry points) or a scenario's
`plugins` key, is usable by name in a scenario file and on the command line, like a built-in one."""

from __future__ import annotations

import pytest

import json
import os

from helpers import ROOT, cli_process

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


FORCE_PLUGIN = '''
"""A spring pulling the mover towards x0, F = k (x - x0): a user's own force law."""
from dataclasses import dataclass, field

from linmotor.components import check_fields, register, spec
from linmotor.layout import Layout
from linmotor.plant.forces import ForceLaw

SPRING = Layout("SpringParams", "k", "x0")
P = SPRING.at


@register("force", "{tag}")
@dataclass(frozen=True)
class Spring(ForceLaw):
    k: float = field(metadata=spec("N/m", ge=0.0, force=True))
    x0: float = field(default=0.0, metadata=spec("m"))
    layout = SPRING

    def __post_init__(self):
        check_fields(self)

    @staticmethod
    def law(x, v, p):
        return p[P.k] * (x - p[P.x0])
'''

FORCE_SCENARIO = '''
{plugins}
name = "sprung"
duration = 0.2
[plant]
units = "V"
motor = {{ mass = 0.1, viscous = 0.2, kf = 69.0 }}
forces = [{force}]
[reference]
type = "sinusoid"
amplitude = 0.01
omega = 5.0
[[controllers]]
name = "PID"
'''


def linmotor(*args, cwd, pythonpath=None):
    """The command in a fresh process (a plugin's registration must not outlive its test)."""
    env = {"PYTHONPATH": os.pathsep.join([str(pythonpath), os.environ.get("PYTHONPATH", "")])} if pythonpath else None
    return cli_process(*args, cwd=cwd, env=env)


@pytest.mark.slow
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


def e_max(p) -> float:
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)[0]["e_max_um"]


@pytest.mark.slow
def test_an_installed_plugin_force_term_runs_from_a_scenario_file(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "pdv_plugin.py").write_text(PLUGIN.replace("{name}", "PDV"))
    (site / "spring_plugin.py").write_text(FORCE_PLUGIN.replace("{tag}", "spring"))
    dist = site / "pdv_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: pdv-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[linmotor.controllers]\npdv = pdv_plugin\n\n"
                                           "[linmotor.forces]\nspring = spring_plugin\n")
    runs = {}
    for label, force in (("none", ""), ("k0", '{ type = "spring", k = 0.0 }'),
                         ("stiff", '{ type = "spring", k = 2000.0, x0 = -0.05 }')):
        (tmp_path / f"{label}.toml").write_text(FORCE_SCENARIO.format(plugins="", force=force))
        runs[label] = e_max(linmotor("run", f"{label}.toml", "--controller", "PID", "--json", "-", cwd=tmp_path,
                                     pythonpath=site))
    # a zero spring is no force at all (the same result to the last bit); a stiff one pulls the mover off
    assert runs["k0"] == runs["none"]
    assert runs["stiff"] > 2 * runs["none"]
    p = linmotor("show", "stiff.toml", cwd=tmp_path, pythonpath=site)
    assert p.returncode == 0 and 'type = "spring"' in p.stdout and "x0 = -0.05" in p.stdout, p.stderr
    # the plugin's own range check, with the file, key path and value
    (tmp_path / "bad.toml").write_text(FORCE_SCENARIO.format(plugins="", force='{ type = "spring", k = -1.0 }'))
    p = linmotor("validate", "bad.toml", cwd=tmp_path, pythonpath=site)
    assert p.returncode == 2 and "plant.forces[0] (spring)" in p.stderr and "k = -1.0 is invalid" in p.stderr
    assert p.stderr.count("\n") == 1
    # without the distribution the type is unknown, and the accepted ones are named
    p = linmotor("validate", "stiff.toml", cwd=tmp_path)
    assert p.returncode == 2 and "'spring'" in p.stderr and "friction" in p.stderr, p.stderr


@pytest.mark.slow
def test_a_scenario_plugins_key_loads_a_force_term_beside_the_file(tmp_path):
    (tmp_path / "my_spring.py").write_text(FORCE_PLUGIN.replace("{tag}", "my_spring"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    f = tmp_path / "s.toml"
    f.write_text(FORCE_SCENARIO.format(plugins='plugins = ["my_spring"]',
                                       force='{ type = "my_spring", k = 2000.0, x0 = -0.05 }'))
    p = linmotor("validate", f, cwd=elsewhere)
    assert p.returncode == 0, p.stderr
    stiff = e_max(linmotor("run", f, "--json", "-", cwd=elsewhere))
    f.write_text(FORCE_SCENARIO.format(plugins='plugins = ["my_spring"]', force=""))
    assert stiff > 2 * e_max(linmotor("run", f, "--json", "-", cwd=elsewhere))


def test_a_force_law_is_the_compiled_kernel_s_force(tmp_path, monkeypatch):
    """The kernel subtracts the law's force, with the parameters the term packs."""
    import importlib

    import numpy as np

    from linmotor.plant import Motor, Plant
    from linmotor.plant.kernel import rhs_py

    (tmp_path / "spring_inproc.py").write_text(FORCE_PLUGIN.replace("{tag}", "spring_inproc"))
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = importlib.import_module("spring_inproc")
    term = mod.Spring(k=300.0, x0=0.01)
    plant = Plant(motor=Motor(mass=2.0), forces=(term,))
    cp = plant.compile()
    rhs = rhs_py(cp.ti, cp.pf)
    for x in (-0.2, 0.01, 0.3):
        ds = rhs(0.0, np.array([x, 0.5]), 1.0, 0.25)  # u = 1 V (kf = 1), external 0.25 N
        assert ds[1] == (1.0 + 0.25 - 300.0 * (x - 0.01)) / 2.0
    assert float(term.force(np.array([0.3]))[0]) == 300.0 * (0.3 - 0.01)


def test_a_broken_installed_force_plugin_is_one_line_naming_it(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "bad_forces.py").write_text('raise RuntimeError("broken on purpose")\n')
    dist = site / "bad_forces-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: bad-forces\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[linmotor.forces]\nbad = bad_forces\n")
    p = linmotor("validate", "demo", cwd=tmp_path, pythonpath=site)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert "force plugin 'bad' (bad_forces) cannot be loaded: RuntimeError: broken on purpose" in p.stderr


@pytest.mark.slow
def test_a_sweep_runs_a_local_plugin_controller_on_worker_processes(tmp_path):
    """The workers (spawned processes) load the base from a copy elsewhere, yet find its plugins."""
    (tmp_path / "my_law.py").write_text(PLUGIN.replace("{name}", "PDV"))
    (tmp_path / "plugged.toml").write_text(SCENARIO.format(plugins='plugins = ["my_law"]', name="PDV"))
    (tmp_path / "sw.toml").write_text('base = "plugged.toml"\ncontrollers = ["PDV"]\n[[vary]]\n'
                                      'path = "controllers[PDV].params.kp"\nvalues = [10000.0, 40000.0]\n')
    p = linmotor("sweep", tmp_path / "sw.toml", "--workers", "2", "--store", tmp_path / "s.sqlite",
                 "--json", "-", cwd=ROOT)
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert [r["status"] for r in rows] == ["ok", "ok"], rows
    e = sorted(r["e_max_um"] for r in rows)
    assert e[0] < e[1]  # the stiffer gain tracks better: the plugin law really ran with each kp


def test_a_plugin_named_as_a_module_found_elsewhere_is_an_error_naming_the_file(tmp_path):
    """A local json.py is not imported (the standard library's json is); a local control.py would shadow
    python-control: either way the file and the entry are named, with what to do."""
    for mod, elsewhere in (("json", "already imported from"), ("control", "on the Python path at")):
        (tmp_path / f"{mod}.py").write_text(PLUGIN.replace("{name}", "Shadowed"))
        f = tmp_path / f"s_{mod}.toml"
        f.write_text(SCENARIO.format(plugins=f'plugins = ["{mod}"]', name="Shadowed"))
        p = linmotor("validate", f, cwd=ROOT)
        assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
        assert (f"{f}: plugins[0]: '{mod}' is invalid: the file {tmp_path / (mod + '.py')} has the name of a module "
                f"{elsewhere}") in p.stderr, p.stderr
        assert "rename the file and the entry, e.g. to my_law" in p.stderr
        (tmp_path / f"{mod}.py").unlink()
    # a package directory of that name too
    (tmp_path / "control").mkdir()
    (tmp_path / "control" / "__init__.py").write_text(PLUGIN.replace("{name}", "Shadowed"))
    p = linmotor("validate", tmp_path / "s_control.toml", cwd=ROOT)
    assert p.returncode == 2 and f"the file {tmp_path / 'control' / '__init__.py'} has the name" in p.stderr


def test_an_installed_module_as_a_plugin_is_still_imported(tmp_path):
    """Without a file of that name beside the scenario, an entry is an installed module (found on the path)."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "pdv_installed.py").write_text(PLUGIN.replace("{name}", "PDV"))
    (tmp_path / "s.toml").write_text(SCENARIO.format(plugins='plugins = ["pdv_installed", "json"]', name="PDV"))
    p = linmotor("validate", "s.toml", cwd=tmp_path, pythonpath=site)
    assert p.returncode == 0 and "(PDV, PID)" in p.stdout, p.stderr


def test_a_plugin_that_is_not_a_module_name_says_what_is_accepted(tmp_path):
    (tmp_path / "s.toml").write_text(SCENARIO.format(plugins='plugins = ["../plug/raises"]', name="PID"))
    p = linmotor("validate", "s.toml", cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert ("s.toml: plugins[0]: is not a module name; accepted is a module name such as my_law or lab.controllers"
            in p.stderr and "got '../plug/raises'" in p.stderr and "pattern" not in p.stderr), p.stderr
