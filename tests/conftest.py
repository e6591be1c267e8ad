"""Fixtures shared by tests/unit (the library, in-process, fast) and tests/e2e (the command as a
user runs it, the papers' reproductions, the browser, packaging).

``reproduction`` is `linmotor reproduce all --duration 2`, run once per test run, whichever
process of a parallel run asks first (the others wait for it and read its files).
"""

from __future__ import annotations

import fcntl
import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from helpers import REPRODUCE_DURATION, ROOT, command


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


@pytest.fixture(scope="session")
def reproduction(tmp_path_factory) -> Reproduction:
    shared = tmp_path_factory.getbasetemp()
    if shared.name.startswith("popen-gw"):  # a pytest-xdist worker: its parent is shared by all
        shared = shared.parent
    base = shared / "reproduce-all"
    base.mkdir(parents=True, exist_ok=True)
    with open(base / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = base / "returncode.txt"
        if not done.exists():
            p = subprocess.run(command("reproduce", "all", "--out", base / "results", "--duration",
                                       REPRODUCE_DURATION, "--json", base / "all.json", "--quiet"),
                               capture_output=True, text=True, timeout=1200, cwd=ROOT)
            (base / "stdout.txt").write_text(p.stdout)
            (base / "stderr.txt").write_text(p.stderr)
            done.write_text(str(p.returncode))
    return Reproduction(int(done.read_text()), (base / "stdout.txt").read_text(),
                        (base / "stderr.txt").read_text(), base / "results", base / "all.json")


def pytest_collection_modifyitems(config, items):
    """Everything under tests/e2e is end to end (``-m "not e2e"`` leaves it out)."""
    for item in items:
        if "e2e" in Path(str(item.fspath)).parts:
            item.add_marker(pytest.mark.e2e)


def pytest_report_header(config):
    return f"linmotor tests: python {sys.version.split()[0]}, root {ROOT}"
