"""What a command imports is what its start-up costs: a one-axis run loads its kernels from numba's
cache without the registries numba installs for a compilation (numba.np.linalg, and scipy.linalg
with it), imports scipy.linalg only for the matrix balancing of a reference's initialization filter
(Case 1 has one), designs no filter it does not use (scipy.signal), draws no progress bar off a terminal
(tqdm) and reads no gantry schema; validate imports no numba. (Which modules, not how long: the
times are printed by benchmarks/bench_startup.py.)"""

from __future__ import annotations

import json
import subprocess
import sys

# (numba itself imports scipy's package root, not its subpackages)
HEAVY = ("scipy.linalg", "scipy.signal", "numba", "numba.np.linalg", "tqdm", "pandas", "matplotlib",
         "control", "optuna", "dask", "linmotor.gantry.scenario")


def _imported(argv) -> tuple[int, list]:
    code = ("import json, sys; from linmotor import cli\n"
            f"rc = cli.main({argv!r})\n"
            f"print(json.dumps([rc, sorted(m for m in {HEAVY!r} if m in sys.modules)]))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    rc, mods = json.loads(p.stdout.strip().splitlines()[-1])
    return rc, mods


def test_a_run_imports_numba_and_nothing_it_does_not_use():
    argv = ["run", "dcarc-case1-set1", "-c", "DCARC1", "--duration", "0.05", "-q"]
    _imported(argv)  # a cold cache compiles, and a compilation imports numba's registries: warm it first
    rc, mods = _imported(argv)
    assert rc == 0
    assert mods == ["numba", "scipy.linalg"]  # scipy.linalg: the initialization filter's balancing


def test_validate_imports_no_numba():
    rc, mods = _imported(["validate", "demo"])
    assert rc == 0
    assert mods == []
