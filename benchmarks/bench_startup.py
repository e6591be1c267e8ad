"""Start-up cost of the command: --help, list, validate, run demo, as ratios to `import numpy`.

Each command is timed as a fresh process (N runs, numba's and Python's bytecode caches warm): the
median and the minimum of the wall time, and the median CPU time (user + sys of the process, from
the operating system's accounting of the finished child); the baseline `python -c "import numpy"`
is timed in the same run. On a shared machine the minimum wall time and the CPU time are the
figures the load disturbs least; the load average is printed at the start and the end. ``--src
DIR`` times another checkout's source tree (put first on PYTHONPATH) with this environment's
packages, for a comparison. Run: .venv/bin/python benchmarks/bench_startup.py [--src DIR] [--runs N]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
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
RUN = "run dcarc-case1-set1 -c DCARC1"

# what a run cannot avoid: importing numba, loading the compiled kernels from numba's cache,
# the simulation itself (one process: the first run loads the cache, the second does not); and
# of the second run, the pilot run and estimate of substeps = 'auto' apart from the loop
ESSENTIAL = """
import time
from time import perf_counter as w, process_time as c
t, u = w(), c(); import numba; t_numba, u_numba = w() - t, c() - u
from linmotor import scenarios
from linmotor.sim import engine
choose = engine._choose_substeps
spent = []
def timed_choose(*a, **k):
    t, u = w(), c(); r = choose(*a, **k); spent.append((w() - t, c() - u)); return r
engine._choose_substeps = timed_choose
s = scenarios.load("dcarc-case1-set1")
t, u = w(), c(); r = s.run("DCARC1"); t_first, u_first = w() - t, c() - u
t, u = w(), c(); s.run("DCARC1"); t_second, u_second = w() - t, c() - u
print(t_numba, t_first - t_second, r.info.sim_wall_s, t_second - r.info.sim_wall_s, spent[-1][0], r.info.substeps,
      u_numba, u_first - u_second, u_second, spent[-1][1])
"""


def timed(args, env) -> tuple[float, float]:
    """(wall, CPU = user + sys) seconds of one run of ``args`` as a child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def repeated(args, env, runs: int) -> dict:
    walls, cpus = zip(*(timed(args, env) for _ in range(runs)))
    return {"wall": statistics.median(walls), "wall_min": min(walls), "cpu": statistics.median(cpus)}


def loop_seconds(env, runs: int) -> float:
    """The median wall time of the compiled loop inside the run command (``sim_wall_s`` of its
    ``--json`` record)."""
    out = []
    for _ in range(runs):
        p = subprocess.run([sys.executable, "-m", "linmotor.cli", *COMMANDS[RUN], "--json", "-"], env=env,
                           capture_output=True, text=True, check=True)
        out.append(json.loads(p.stdout)[0]["sim_wall_s"])
    return statistics.median(out)


def load() -> str:
    return "/".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--src", help="a source tree (its src/ directory) to time instead of the installed one")
    ap.add_argument("--runs", type=int, default=10)
    a = ap.parse_args()
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # Python's bytecode cache warm, as numba's (a user's normal case)
    if a.src:
        env["PYTHONPATH"] = a.src
    print(f"startup: load average at the start {load()} (1/5/15 min) on {os.cpu_count()} CPUs")
    base = [sys.executable, "-c", "import numpy"]
    for args in COMMANDS.values():  # warm numba's cache and the OS file cache
        timed([sys.executable, "-m", "linmotor.cli", *args], env)
    numpy_t = repeated(base, env, a.runs)
    print(f"import numpy: {numpy_t['wall']:.3f} s")
    print(f"startup: command='import numpy' wall_s={numpy_t['wall']:.3f} wall_min_s={numpy_t['wall_min']:.3f} "
          f"cpu_s={numpy_t['cpu']:.3f}")
    walls = {}
    for name, args in COMMANDS.items():
        t = repeated([sys.executable, "-m", "linmotor.cli", *args], env, a.runs)
        walls[name] = t
        print(f"startup: command={name!r} wall_s={t['wall']:.3f} ratio_to_numpy={t['wall'] / numpy_t['wall']:.2f} "
              f"wall_min_s={t['wall_min']:.3f} cpu_s={t['cpu']:.3f} cpu_ratio_to_numpy={t['cpu'] / numpy_t['cpu']:.2f}")
    v = walls["validate demo"]
    print(f"startup: validate demo / import numpy: wall {v['wall'] / numpy_t['wall']:.2f}x (minimum "
          f"{v['wall_min'] / numpy_t['wall_min']:.2f}x), cpu {v['cpu'] / numpy_t['cpu']:.2f}x")
    parts = []
    for _ in range(a.runs):
        out = subprocess.run([sys.executable, "-c", ESSENTIAL], env=env, capture_output=True, text=True).stdout
        parts.append([float(x) for x in out.split()])
    (numba_s, cache_s, sim_s, prep_s, choose_s, nsub, numba_c, cache_c, run_c, choose_c) = (
        statistics.median(p[i] for p in parts) for i in range(10))
    essential = numba_s + cache_s + sim_s
    run = walls[RUN]
    print(f"startup: run dcarc-case1-set1 -c DCARC1: import numba {numba_s:.3f} s + kernel cache load "
          f"{cache_s:.3f} s + simulation {sim_s:.3f} s = {essential:.3f} s; the command takes {run['wall']:.3f} s "
          f"= {run['wall'] / essential:.2f}x that (per-run preparation outside the loop: {prep_s:.3f} s)")
    print(f"startup: run dcarc-case1-set1 -c DCARC1 in one process, CPU time: import numba {numba_c:.3f} s, "
          f"kernel cache load {cache_c:.3f} s, a run with the cache loaded {run_c:.3f} s, of it the auto "
          f"substeps pilot and estimate {choose_c:.3f} s")
    loop = loop_seconds(env, a.runs)
    print(f"startup: run dcarc-case1-set1 -c DCARC1 wall_s={run['wall']:.3f} wall_min_s={run['wall_min']:.3f} "
          f"cpu_s={run['cpu']:.3f} loop_s={loop:.3f} startup_s={run['wall'] - loop:.3f} "
          f"auto_substeps_s={choose_s:.3f} substeps={nsub:g}")
    print(f"startup: load average at the end {load()}")


if __name__ == "__main__":
    main()
