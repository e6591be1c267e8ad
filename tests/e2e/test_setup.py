"""The set-up of `make test` installs what the tests need (dry runs in a clean environment)."""

from __future__ import annotations

import os
import subprocess

import pytest

from helpers import ROOT
SCRIPT = ROOT / "scripts" / "ensure_browser.sh"


def hook(**env) -> subprocess.CompletedProcess:
    clean = {"PATH": "/usr/bin:/bin", "LINMOTOR_DRY_RUN": "1", **env}
    return subprocess.run(["sh", str(SCRIPT)], env=clean, capture_output=True, text=True, timeout=30)


def test_make_test_runs_the_browser_hook_before_pytest():
    p = subprocess.run(["make", "-n", "test"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    hook_line = next(i for i, ln in enumerate(lines) if "ensure_browser.sh" in ln)
    test_line = next(i for i, ln in enumerate(lines) if "pytest" in ln)
    assert hook_line < test_line


def test_ci_calls_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci and "apt-get" not in ci  # the set-up lives in the Makefile only
    assert "make test" in (ROOT / "README.md").read_text()


@pytest.mark.skipif(os.geteuid() != 0, reason="the install branch is taken only as root")
def test_hook_installs_chromium_as_root_when_missing():
    p = hook(LINMOTOR_CHROMIUM="no-such-browser-linmotor")
    assert p.returncode == 0, p.stderr
    assert "would run: apt-get update" in p.stdout
    assert "apt-get install -y -qq chromium" in p.stdout


def test_hook_without_root_says_in_one_line_what_to_run():
    p = hook(LINMOTOR_CHROMIUM="no-such-browser-linmotor", LINMOTOR_NOT_ROOT="1")
    assert p.returncode == 0, p.stderr
    assert p.stdout.count("\n") == 1 and "sudo apt-get install -y chromium" in p.stdout
    assert "would run" not in p.stdout  # nothing is installed


def test_hook_does_nothing_when_the_browser_is_there():
    p = hook(LINMOTOR_CHROMIUM="sh")
    assert p.returncode == 0 and p.stdout == "" and p.stderr == ""
