"""The package as installed: its data (assumptions, scenario files) in the wheel, `python -m
linmotor`, quick commands that import neither numba nor matplotlib, the flat public API, and
scenarios that pickle (for worker processes)."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import tomllib
import zipfile

import numpy as np
import pytest

from linmotor import scenarios

from helpers import ROOT, cli_process
from stages import README_STAGE


def test_assumptions_are_package_data_and_speak_of_the_project_only(tmp_path):
    from linmotor.report.html import find_assumptions

    here = os.getcwd()
    try:
        os.chdir(tmp_path)  # no docs/ around
        for paper in ("dcarc", "padob"):
            text = find_assumptions(paper)
            assert text and text.lower().startswith(f"## {paper}")
    finally:
        os.chdir(here)
    text = (ROOT / "docs" / "assumptions.md").read_text().lower()
    for bad in ("brief", "design.md", "issue", "the task"):
        assert bad not in text, bad


@pytest.mark.slow
def test_the_wheel_carries_the_assumptions(tmp_path):
    p = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                        "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    wheel = next(tmp_path.glob("linmotor-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "linmotor/report/assumptions.md" in names
    assert any(n.startswith("linmotor/scenarios/") and n.endswith(".toml") for n in names)
    assert {"linmotor/codegen/c/arc.c", "linmotor/codegen/c/harness.c"} <= set(names)  # the C export


def test_python_dash_m_linmotor_runs_the_command():
    rc, out, err = cli_process("list")
    assert rc == 0 and "demo" in out


def test_every_scenario_stage_and_controller_pickles(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(README_STAGE)
    for spec in [*scenarios.builtin_names(), str(f)]:
        s = scenarios.load(spec)
        s2 = pickle.loads(pickle.dumps(s))
        assert s2.controllers == s.controllers and s2.stage.encoder == s.stage.encoder
    s = scenarios.load(str(f))
    s2 = pickle.loads(pickle.dumps(s))
    a, b = s.run("PID", 0.05), s2.run("PID", 0.05)  # the time-varying external force survives
    np.testing.assert_array_equal(a.state, b.state)


def test_no_setuptools_license_warning(tmp_path):
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert isinstance(project["license"], str)  # an SPDX expression, not the deprecated table


@pytest.mark.parametrize("args", [["--help"], ["list"], ["show", "demo"], ["validate", "demo"]])
def test_quick_commands_import_neither_numba_nor_matplotlib(args):
    code = ("import sys, io, contextlib; from linmotor import cli\n"
            "with contextlib.redirect_stdout(io.StringIO()): cli.main(%r)\n"
            "print(sorted(m for m in ('numba', 'matplotlib', 'pandas', 'scipy.linalg') if m in sys.modules))"
            % (args,))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().splitlines()[-1] == "[]"


def test_import_linmotor_as_lm_gives_the_public_api():
    code = ("import sys, linmotor as lm\n"
            "assert 'numba' not in sys.modules and 'linmotor.sim' not in sys.modules\n"
            "names = lm.__all__\n"
            "for n in names: getattr(lm, n)\n"
            "stage = lm.Stage(lm.Plant(lm.Motor(3.0), (lm.Friction(fc=6.0),)), lm.Encoder(1e-7))\n"
            "r = lm.simulate(stage, lm.PIDFF(kp=36000.0, kd=112.0), lm.Sinusoid(0.05, 6.0), duration=0.1)\n"
            "assert isinstance(r, lm.Result) and r.metrics()['e_max_um'] > 0\n"
            "assert lm.load_scenario('demo').name == 'demo' and 'DCARC1' in lm.presets()\n"
            "print(len(names))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert p.returncode == 0, p.stderr
    assert int(p.stdout) >= 30
