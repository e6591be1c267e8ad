"""docs/architecture.md's worked example runs as written."""

from __future__ import annotations

import re
import subprocess
import sys

from helpers import ROOT


def test_the_controller_example_runs(tmp_path):
    text = (ROOT / "docs" / "architecture.md").read_text()
    block = re.search(r"## How to add a controller.*?```python\n(.*?)```", text, re.S).group(1)
    (tmp_path / "my_law.py").write_text(block)
    (tmp_path / "s.toml").write_text(
        'plugins = ["my_law"]\nname = "arch"\nduration = 0.2\n[plant]\nunits = "V"\n'
        'motor = { mass = 0.1, viscous = 0.2, kf = 69.0 }\n[reference]\ntype = "sinusoid"\namplitude = 0.01\n'
        'omega = 5.0\n[[controllers]]\nname = "PDV"\n')
    p = subprocess.run([sys.executable, "-m", "linmotor", "run", str(tmp_path / "s.toml"), "--json", "-"],
                       capture_output=True, text=True, cwd=ROOT, timeout=180)
    assert p.returncode == 0, p.stderr
    assert '"controller": "PDV"' in p.stdout
