"""The examples of README.md and docs/ run as written."""

from __future__ import annotations

import re
import tomllib

import numpy as np

from helpers import ROOT

README = ROOT / "README.md"


def test_readme_python_examples_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    assert blocks, "no Python example in README.md"
    for i, code in enumerate(blocks):
        ns: dict = {}
        exec(compile(code, f"README.md python block {i}", "exec"), ns)
        assert "res" in ns and ns["res"].metrics()["e_rms_um"] > 0


def test_the_documented_dwell_window_lies_in_a_dwell():
    text = (ROOT / "docs" / "scenarios.md").read_text()
    block = text.split("```toml")[-1].split("```")[0]
    block = block[block.index('name = "my-stage"'):]
    cfg = tomllib.loads(block)
    w = next(w for w in cfg["windows"] if w["name"] == "first_dwell")
    from linmotor.scenarios.build import build_reference
    from linmotor.scenarios.schema import ScenarioCfg

    ref = build_reference(ScenarioCfg.model_validate(cfg).reference, "doc").start_from(0.0, 0.0, 0.0)
    t = np.linspace(w["t0"], w["t1"], 200)
    assert np.max(np.abs(ref.evaluate(t)[:, 1])) < 1e-9  # at rest all through the window
