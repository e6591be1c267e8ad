"""The Python examples of the README run as written."""

from __future__ import annotations

import re

from helpers import ROOT

README = ROOT / "README.md"


def test_readme_python_examples_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    assert blocks, "no Python example in README.md"
    for i, code in enumerate(blocks):
        ns: dict = {}
        exec(compile(code, f"README.md python block {i}", "exec"), ns)
        assert "res" in ns and ns["res"].metrics()["e_rms_um"] > 0
