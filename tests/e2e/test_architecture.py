"""docs/architecture.md's worked example runs as written."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from helpers import ROOT, cli_process


def _section() -> str:
    text = (ROOT / "docs" / "architecture.md").read_text()
    return text[text.index("## How to add a controller"):text.index("## World-side components")]


def test_the_controller_example_runs(tmp_path):
    block = re.search(r"```python\n(.*?)```", _section(), re.S).group(1)
    (tmp_path / "my_law.py").write_text(block)
    (tmp_path / "s.toml").write_text(
        'plugins = ["my_law"]\nname = "arch"\nduration = 0.2\n[plant]\nunits = "V"\n'
        'motor = { mass = 0.1, viscous = 0.2, kf = 69.0 }\n[reference]\ntype = "sinusoid"\namplitude = 0.01\n'
        'omega = 5.0\n[[controllers]]\nname = "PDV"\n')
    p = cli_process("run", tmp_path / "s.toml", "--json", "-")
    assert p.returncode == 0, p.stderr
    assert '"controller": "PDV"' in p.stdout


def test_the_controller_console_example_runs_as_a_doctest(tmp_path):
    """The console example after the module (parameters() by name, pack naming a missing value) holds."""
    section = _section()
    (tmp_path / "my_law.py").write_text(re.search(r"```python\n(.*?)```", section, re.S).group(1))
    (tmp_path / "console.txt").write_text(re.search(r"```pycon\n(.*?)```", section, re.S).group(1))
    check = ("import doctest, pathlib, sys\nimport my_law\n"
             "t = doctest.DocTestParser().get_doctest(pathlib.Path('console.txt').read_text(), vars(my_law).copy(),"
             " 'architecture.md', None, 0)\n"
             "r = doctest.DocTestRunner()\nr.run(t)\nprint('tried', r.tries, 'failed', r.failures)\n"
             "sys.exit(1 if r.failures or r.tries < 5 else 0)\n")
    p = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True, cwd=tmp_path, timeout=180)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "failed 0" in p.stdout


def _example(section: str) -> str:
    text = (ROOT / "docs" / "architecture.md").read_text()
    return re.search(rf"## {section}.*?```python\n(.*?)```", text, re.S).group(1)


def _run(tmp_path, name, body, *args):
    (tmp_path / f"{name}.toml").write_text(body)
    return cli_process(*args, tmp_path / f"{name}.toml")


SCENARIO = ('plugins = ["{mod}"]\nname = "arch"\nduration = 0.2\n[plant]\nunits = "V"\n'
            'motor = {{ mass = 0.1, viscous = 0.2, kf = 69.0 }}\nforces = [{force}]\n[reference]\n{ref}\n'
            '[[controllers]]\nname = "PID"\n')
SINE = 'type = "sinusoid"\namplitude = 0.01\nomega = 5.0'


@pytest.mark.slow
def test_the_force_term_example_runs(tmp_path):
    (tmp_path / "my_spring.py").write_text(_example("How to add a force term"))
    e = {}
    for label, force in (("free", ""), ("sprung", '{ type = "spring", k = 2000.0, x0 = -0.05 }')):
        p = _run(tmp_path, label, SCENARIO.format(mod="my_spring", force=force, ref=SINE), "run", "--json", "-")
        assert p.returncode == 0, p.stderr
        e[label] = json.loads(p.stdout)[0]["e_max_um"]
    assert e["sprung"] > 2 * e["free"]  # the spring pulls the mover off the reference
    p = _run(tmp_path, "bad", SCENARIO.format(mod="my_spring", force='{ type = "spring", k = -1.0 }', ref=SINE),
             "validate")
    assert p.returncode == 2 and "plant.forces[0] (spring): k = -1.0 is invalid" in p.stderr


@pytest.mark.slow
def test_the_reference_example_runs(tmp_path):
    (tmp_path / "my_ramp.py").write_text(_example("How to add a reference"))
    body = SCENARIO.format(mod="my_ramp", force="", ref='type = "ramp"\nspeed = 0.01')
    p = _run(tmp_path, "ramp", body, "show")
    assert p.returncode == 0 and 'type = "ramp"' in p.stdout and "start = 0.0" in p.stdout, p.stderr
    p = _run(tmp_path, "ramp", body, "run", "--json", "-")
    assert p.returncode == 0, p.stderr
    rec = json.loads(p.stdout)[0]
    assert rec["controller"] == "PID" and 0 < rec["e_max_um"] < 1e3
    p = _run(tmp_path, "bad", body.replace("speed = 0.01", "speed = 0.0"), "validate")
    assert p.returncode == 2 and "reference (ramp): speed = 0.0 is invalid" in p.stderr
