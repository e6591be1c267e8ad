"""Fixtures shared by tests/unit (the library, in-process, fast) and tests/e2e (the command as a
user runs it, the papers' reproductions, the browser, packaging).

``reproduction`` is `linmotor reproduce all --duration 2`, run once per test run. When the run
includes tests/e2e, the process that starts the session (pytest itself, or pytest-xdist's
controller, which otherwise waits) starts it in the background at once, so it overlaps the other
tests; a test that needs it waits for it to finish. Otherwise (LINMOTOR_TEST_NO_PREFETCH=1, or
paths outside tests/e2e) the first test that asks runs it.
"""

from __future__ import annotations

import os

# one BLAS thread per process: the run has a process per core already (pytest-xdist's workers, the
# commands they start), and OpenBLAS's threads spin while they wait for a core (set before numpy)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
# the stored numbers (tests/data) are compared bit for bit: they were written with OpenBLAS's
# Haswell kernels and numpy's AVX2 loops, and a CPU with AVX-512 would take other kernels that
# round differently in the last bit; pinning both makes the comparison the same on any x86-64
# machine with AVX2 (the Makefile sets them too, before any Python starts)
def _has_avx2() -> bool:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            return " avx2" in f.read()
    except OSError:
        return False


if _has_avx2():
    os.environ.setdefault("OPENBLAS_CORETYPE", "Haswell")
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", "X86_V4 AVX512_ICL AVX512_SPR")

import json  # noqa: E402
import resource
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from helpers import REPRODUCE_DURATION, ROOT, command

TESTS = Path(__file__).resolve().parent
#: where the session's background reproduction writes (inherited by pytest-xdist's workers)
SHARED = "LINMOTOR_TEST_REPRODUCTION"
#: the background reproduction of this session (in the process that started the session)
_background: list = []


@dataclass(frozen=True)
class Reproduction:
    """The outputs of one `linmotor reproduce all --duration 2 --json all.json`."""

    returncode: int
    stdout: str
    stderr: str
    results: Path      # the --out directory: report.html, metrics.json/csv, dcarc/, padob/
    json: Path         # the --json records

    def records(self) -> list:
        return json.loads(self.json.read_text())


def _script(base: Path) -> str:
    """One shell line: the reproduction, its outputs, and its exit code written last (atomically)."""
    cmd = " ".join(shlex.quote(str(a)) for a in command(
        "reproduce", "all", "--out", base / "results", "--duration", REPRODUCE_DURATION,
        "--json", base / "all.json", "--quiet"))
    q = {k: shlex.quote(str(base / k)) for k in ("stdout.txt", "stderr.txt", "rc.part", "returncode.txt")}
    return f"{cmd} > {q['stdout.txt']} 2> {q['stderr.txt']}; echo $? > {q['rc.part']} && mv {q['rc.part']} " \
           f"{q['returncode.txt']}"


def _needs_reproduction(config) -> bool:
    if os.environ.get("LINMOTOR_TEST_NO_PREFETCH"):
        return False
    args = [a for a in config.args if not a.startswith("-")] or [str(TESTS)]
    for a in args:
        p = Path(a.split("::")[0]).resolve()
        if p == TESTS or p == TESTS.parent or p == TESTS / "e2e" or TESTS / "e2e" in p.parents:
            return True
    return False


def _warm_compiled_code(config) -> None:
    """Compile the simulation loop, the plant and PID into numba's cache once, before the processes
    of the run start, when the cache is cold (a fresh clone, or a change to the compiled code):
    otherwise each of pytest-xdist's workers and the background reproduction compiles the same
    kernels at the same time (some 15 s of CPU each)."""
    if not (_needs_reproduction(config) or getattr(config.option, "numprocesses", None)):
        return  # one process: it compiles what it needs once anyway
    from linmotor import jit

    d = Path(os.environ["NUMBA_CACHE_DIR"]) if os.environ.get("NUMBA_CACHE_DIR") else jit.cache_dir()
    if d is None or list(d.glob("sim_*/loop.run_loop-*.nbi")):
        return
    subprocess.run(command("run", "demo", "--duration", "0.01", "-q"), cwd=ROOT, stdin=subprocess.DEVNULL,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=600, check=False)


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist starts its workers, which inherit SHARED
def pytest_sessionstart(session):
    config = session.config
    if hasattr(config, "workerinput") or SHARED in os.environ:
        return  # a worker, or a nested run
    _warm_compiled_code(config)
    if not _needs_reproduction(config):
        return  # a run without the end-to-end tests
    base = Path(tempfile.mkdtemp(prefix="linmotor-reproduction-"))
    os.environ[SHARED] = str(base)
    _background.append((base, subprocess.Popen(["sh", "-c", _script(base)], cwd=ROOT, stdin=subprocess.DEVNULL,
                                               start_new_session=True)))


def pytest_sessionfinish(session):
    for base, p in _background:
        if p.poll() is None:  # e.g. stopped early by -x: do not leave it running
            os.killpg(p.pid, 9)
            p.wait()
        shutil.rmtree(base, ignore_errors=True)
        os.environ.pop(SHARED, None)


@pytest.fixture(scope="session")
def reproduction(tmp_path_factory) -> Reproduction:
    base = Path(os.environ.get(SHARED) or tmp_path_factory.mktemp("reproduce-all"))
    done = base / "returncode.txt"
    if SHARED in os.environ:  # the session started it in the background
        deadline = time.monotonic() + 1200
        while not done.exists():
            assert time.monotonic() < deadline, "the background reproduction did not finish in 20 minutes"
            time.sleep(0.5)
    else:  # run without tests/e2e in its paths, or with LINMOTOR_TEST_NO_PREFETCH set
        subprocess.run(["sh", "-c", _script(base)], cwd=ROOT, timeout=1200)
    return Reproduction(int(done.read_text()), (base / "stdout.txt").read_text(),
                        (base / "stderr.txt").read_text(), base / "results", base / "all.json")


def pytest_collection_modifyitems(config, items):
    """Everything under tests/e2e is end to end (``-m "not e2e"`` leaves it out).

    The order is the schedule of pytest-xdist's workers: the files with tests marked slow first (their
    slow tests first), so that the run does not end with one long test on one core while the others
    idle; the files whose tests read the session's background reproduction last, when it is done.
    Each file's tests stay together (its module fixtures are made once)."""
    for item in items:
        if "e2e" in Path(str(item.fspath)).parts:
            item.add_marker(pytest.mark.e2e)

    def slow(item):
        return item.get_closest_marker("slow") is not None

    files: dict = {}
    for i, item in enumerate(items):
        files.setdefault(item.nodeid.split("::")[0], []).append(item)
    rank = {}
    for f, its in files.items():
        rank[f] = 2 if any("reproduction" in it.fixturenames for it in its) else 0 if any(map(slow, its)) else 1
    order = sorted(files, key=lambda f: rank[f])  # stable: collection order within each rank
    items[:] = [it for f in order for it in sorted(files[f], key=lambda it: not slow(it))]


def pytest_addoption(parser):
    parser.addoption("--cpu-durations", type=int, default=None, metavar="N",
                     help="list the N tests (0: all) that took the most CPU time: this process and the commands "
                          "it waited for, setup to teardown; unlike --durations, not inflated by the machine's load")


_T0 = pytest.StashKey[float]()
_CPU: list = []


def _cpu_s() -> float:
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    item.stash[_T0] = _cpu_s()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    if call.when == "teardown" and _T0 in item.stash:  # travels with the report to xdist's controller
        outcome.get_result().user_properties.append(("cpu_s", _cpu_s() - item.stash[_T0]))


def pytest_runtest_logreport(report):
    if report.when == "teardown":
        _CPU.extend((v, report.nodeid) for k, v in report.user_properties if k == "cpu_s")


def pytest_terminal_summary(terminalreporter, config):
    n = config.getoption("--cpu-durations")
    if n is None or not _CPU:
        return
    rows = sorted(_CPU, reverse=True)
    terminalreporter.write_sep("=", f"CPU time of the costliest tests ({len(rows)} tests, "
                                    f"{sum(r[0] for r in rows):.1f} s in all)")
    for cpu, nodeid in rows[:n or None]:
        terminalreporter.write_line(f"{cpu:8.2f}s  {nodeid}")


def pytest_report_header(config):
    return f"linmotor tests: python {sys.version.split()[0]}, root {ROOT}"
