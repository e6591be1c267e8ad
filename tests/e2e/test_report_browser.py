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
        p = browse(exe, page, tmp_path, f"--screenshot={shot}", "--window-size=1400,2000", "--hide-scrollbars")
        assert p.returncode == 0 and shot.is_file() and shot.stat().st_size > 10_000, p.stderr[-2000:]


def test_the_summary_table_shows_every_column_in_a_1400_px_window(exe, tmp_path):
    """Every run of the reproduction (the stored records: the longest names, windowed metrics), a run
    with a warning and one that diverged: no column hides behind a scroll bar at 1400 px."""
    import json

    from helpers import DATA
    from linmotor.report import html

    recs = json.loads((DATA / "reproduce_all_2s_metrics.json").read_text())
    for r in recs:
        r.update(sim_wall_s=0.52, status="ok", warnings=[])
    recs[3]["warnings"] = ["saturation: the commanded input exceeded u_max = 10 V in 45.7 % of the samples (more "
                           "than 1 %): the errors show the actuator's limit, not the controller's tracking"]
    recs[4]["status"] = "diverged at t = 0.0123 s (sample 61): the position left the travel range"
    page = html.write_report([], tmp_path / "report.html", records=recs)
    text = page.read_text(encoding="utf-8")
    assert "<th>warnings</th>" in text and "<td>saturation</td>" in text and "45.7 % of the samples" in text
    p = browse(exe, page, tmp_path, "--window-size=1400,1000", "--virtual-time-budget=5000", "--dump-dom")
    assert p.returncode == 0, p.stderr[-2000:]
    assert re.findall(r'class="table-wrap" data-overflow="(\w+)"', p.stdout) == ["no"]
    p = browse(exe, page, tmp_path, "--window-size=900,1000", "--virtual-time-budget=5000", "--dump-dom")
    assert re.findall(r'class="table-wrap" data-overflow="(\w+)"', p.stdout) == ["yes"]  # the check can fail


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
