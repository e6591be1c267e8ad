"""docs/architecture.md's worked example runs as written."""

from __future__ import annotations

import re
import subprocess
import sys

from helpers import ROOT


def _section() -> str:
    text = (ROOT / "docs" / "architecture.md").read_text()
    return text[text.index("## How to add a controller"):text.index("## What is still to come")]


def test_the_controller_example_runs(tmp_path):
    block = re.search(r"```python\n(.*?)```", _section(), re.S).group(1)
    (tmp_path / "my_law.py").write_text(block)
    (tmp_path / "s.toml").write_text(
        'plugins = ["my_law"]\nname = "arch"\nduration = 0.2\n[plant]\nunits = "V"\n'
        'motor = { mass = 0.1, viscous = 0.2, kf = 69.0 }\n[reference]\ntype = "sinusoid"\namplitude = 0.01\n'
        'omega = 5.0\n[[controllers]]\nname = "PDV"\n')
    p = subprocess.run([sys.executable, "-m", "linmotor", "run", str(tmp_path / "s.toml"), "--json", "-"],
                       capture_output=True, text=True, cwd=ROOT, timeout=180)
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
