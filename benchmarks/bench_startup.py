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
}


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
    for name, args in COMMANDS.items():
        s = statistics.median(timed([sys.executable, "-m", "linmotor.cli", *args], env) for _ in range(a.runs))
        print(f"startup: command={name!r} wall_s={s:.3f} ratio_to_numpy={s / numpy_s:.2f}")


if __name__ == "__main__":
    main()
