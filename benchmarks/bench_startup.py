"""Start-up cost of the command: --help, list, validate, run demo, as ratios to `import numpy`.

Each command is timed as a fresh process (median of N runs, numba's cache warm); the baseline
`python -c "import numpy"` is timed in the same run. ``--src DIR`` times another checkout's
source tree (put first on PYTHONPATH) with this environment's packages, for a before/after
comparison. Run: .venv/bin/python benchmarks/bench_startup.py [--src DIR] [--runs N]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

COMMANDS = {
    "--help": ["--help"],
    "list": ["list"],
    "validate demo": ["validate", "demo"],
    "run demo": ["run", "demo", "-q"],
    "run dcarc-case1-set1 -c DCARC1": ["run", "dcarc-case1-set1", "-c", "DCARC1", "-q"],
}

# what a run cannot avoid: importing numba, loading the compiled kernels from numba's cache,
# the simulation itself (one process: the first run loads the cache, the second does not)
ESSENTIAL = """
import time
t = time.perf_counter(); import numba; t_numba = time.perf_counter() - t
from linmotor import scenarios
s = scenarios.load("dcarc-case1-set1")
t = time.perf_counter(); r = s.run("DCARC1"); t_first = time.perf_counter() - t
t = time.perf_counter(); s.run("DCARC1"); t_second = time.perf_counter() - t
print(t_numba, t_first - t_second, r.info.sim_wall_s, t_second - r.info.sim_wall_s)
"""


def timed(args, env) -> float:
    t = time.perf_counter()
    subprocess.run(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--src", help="a source tree (its src/ directory) to time instead of the installed one")
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    env = dict(os.environ)
    if a.src:
        env["PYTHONPATH"] = a.src
    base = [sys.executable, "-c", "import numpy"]
    for args in COMMANDS.values():  # warm numba's cache and the OS file cache
        timed([sys.executable, "-m", "linmotor.cli", *args], env)
    numpy_s = statistics.median(timed(base, env) for _ in range(a.runs))
    print(f"import numpy: {numpy_s:.3f} s")
    walls = {}
    for name, args in COMMANDS.items():
        s = statistics.median(timed([sys.executable, "-m", "linmotor.cli", *args], env) for _ in range(a.runs))
        walls[name] = s
        print(f"startup: command={name!r} wall_s={s:.3f} ratio_to_numpy={s / numpy_s:.2f}")
    parts = []
    for _ in range(a.runs):
        out = subprocess.run([sys.executable, "-c", ESSENTIAL], env=env, capture_output=True, text=True).stdout
        parts.append([float(x) for x in out.split()])
    numba_s, cache_s, sim_s, prep_s = (statistics.median(p[i] for p in parts) for i in range(4))
    essential = numba_s + cache_s + sim_s
    run = walls["run dcarc-case1-set1 -c DCARC1"]
    print(f"startup: run dcarc-case1-set1 -c DCARC1: import numba {numba_s:.3f} s + kernel cache load "
          f"{cache_s:.3f} s + simulation {sim_s:.3f} s = {essential:.3f} s; the command takes {run:.3f} s "
          f"= {run / essential:.2f}x that (per-run preparation outside the loop: {prep_s:.3f} s)")


if __name__ == "__main__":
    main()
