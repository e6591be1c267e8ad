"""report.html opens in a real browser (headless Chromium) and every figure loads.

Chromium is installed by the set-up of `make test` (scripts/ensure_browser.sh) when the user
is root. As root a missing Chromium is a failure (the set-up should have installed it);
without root the test is skipped with the command to run, shown in pytest's summary.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest


CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-dev-shm-usage")



def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        exe = shutil.which(name) or (f"/usr/bin/{name}" if os.path.exists(f"/usr/bin/{name}") else None)
        if exe:
            return exe
    if os.geteuid() != 0:
        pytest.skip("headless Chromium is not installed and installing it needs root: "
                    "run 'sudo apt-get install -y chromium'")
    pytest.fail("headless Chromium is missing although the set-up of `make test` installs it as root: "
                "run `make browser` (scripts/ensure_browser.sh) and read its output")


def browse(exe: str, page: Path, tmp_path: Path, *extra) -> subprocess.CompletedProcess:
    args = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}", *extra, page.resolve().as_uri()]
    return subprocess.run(args, capture_output=True, text=True, timeout=120)


def dom_of(exe, page, tmp_path) -> str:
    p = browse(exe, page, tmp_path, "--virtual-time-budget=10000", "--dump-dom")
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout


def image_states(dom: str) -> list:
    return [re.search(r'data-status="(\w+)"', tag).group(1) if "data-status" in tag else "unmarked"
            for tag in re.findall(r"<img\b[^>]*>", dom)]


@pytest.fixture(scope="module")
def report(reproduction):
    """report.html of `reproduce all` (the one reproduction of the test run)."""
    assert reproduction.returncode == 0, reproduction.stderr[-3000:]
    return reproduction.results / "report.html"


@pytest.fixture(scope="module")
def exe():
    return chromium()


def test_every_figure_loads_in_chromium(exe, report, tmp_path):  # exe first: skip/fail before the runs
    for page in [report]:
        assert page.is_file()
        dom = dom_of(exe, page, tmp_path)
        states = image_states(dom)
        n_img = page.read_text(encoding="utf-8").count("<img ")
        assert n_img > 0 and len(states) == n_img, (page, states)
        assert states == ["loaded"] * n_img, (page, states)
        m = re.search(r'data-figures="(\d+) total, (\d+) loaded, (\d+) failed"', dom)
        assert m and m.group(1) == m.group(2) == str(n_img) and m.group(3) == "0", m
        assert "Summary of all runs" in dom
        # LINMOTOR_SCREENSHOT=path keeps the screenshot for a person to look at
        shot = Path(os.environ.get("LINMOTOR_SCREENSHOT") or tmp_path / "screenshot.png")
        p = browse(exe, page, tmp_path, f"--screenshot={shot}", "--window-size=1280,2000", "--hide-scrollbars")
        assert p.returncode == 0 and shot.is_file() and shot.stat().st_size > 10_000, p.stderr[-2000:]


def test_the_check_detects_a_missing_figure(tmp_path):
    """A negative control: a report whose PNG is gone is reported as failed."""
    exe = chromium()
    from linmotor.report import base, html

    rep = base.PaperReport(paper="x", title="broken", sections=[
        base.Section(title="s", figures=[base.Figure("gone", tmp_path / "gone.png")])])
    page = html.write_report([rep], tmp_path / "report.html", records=[])
    assert image_states(dom_of(exe, page, tmp_path)) == ["failed"]


def test_markdown_converter_handles_the_assumption_files_constructs():
    from linmotor.report.html import markdown_to_html

    h = markdown_to_html("# Title\n\nA *b* **c** `d|e`.\n\n- one\n- two\n  more\n\n1. x\n\n"
                         "| k | v |\n|---|:-:|\n| `a|b` | (||x|| <= 1) |\n", shift=2)
    assert "<h3>Title</h3>" in h and "<em>b</em>" in h and "<strong>c</strong>" in h
    assert "<li>two more</li>" in h and "<ol><li>x</li></ol>" in h
    assert "<td><code>a|b</code></td><td>(||x|| &lt;= 1)</td>" in h
