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
import sys
import types
from pathlib import Path

import pytest

from linmotor import cli
from linmotor.commands import reproduce

from helpers import reproduced_all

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


def stand_in(paper: str, payloads):
    """A paper module stand-in: demo runs, a table and a figure per payload."""
    from linmotor import scenarios
    from linmotor.report import base, figures, records

    def reproduce(out_dir, duration=None, progress=None):
        import pandas as pd

        rep = base.PaperReport(paper=paper, title=f"Stand-in for {paper}")
        for m in payloads:
            s = scenarios.load("demo", {"plant.motor.payload": m})
            r = s.run("PID", duration)
            rec = records.record(r, f"demo-payload{m:g}")
            rep.records.append(rec)
            png = figures.save(figures.error_panels([r], f"demo, payload {m:g} kg"), out_dir,
                                      f"demo-payload{m:g}")
            rep.sections.append(base.Section(
                title=f"Payload {m:g} kg", text="A paragraph.\n\n| a | b |\n|---|---|\n| 1 | 2 |\n",
                tables=[base.Table("Ours beside the paper's", pd.DataFrame(
                    {"controller": ["PID"], "paper [µm]": [1.0], "ours [µm]": [rec["e_max_um"]]}))],
                figures=[base.Figure(f"Tracking error, payload {m:g} kg", png)]))
        return rep

    mod = types.ModuleType(f"browser_standin_{paper}")
    mod.reproduce = reproduce
    return mod


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """report.html from `reproduce all`: the real papers when present, else stand-ins."""
    out = tmp_path_factory.mktemp("report")
    if all(importlib_spec(m) for m in reproduce.PAPERS.values()):
        rc, so, se, results, _ = reproduced_all(tmp_path_factory)
        assert rc == 0, se[-3000:]
        return results / "report.html"
    mods = {"dcarc": stand_in("dcarc", (0.0, 2.0)), "padob": stand_in("padob", (1.0,))}
    old = dict(reproduce.PAPERS)
    try:
        for p, m in mods.items():
            sys.modules[m.__name__] = m
            reproduce.PAPERS[p] = m.__name__
        rc = cli.main(["reproduce", "all", "--out", str(out), "--duration", "0.05", "--quiet"])
    finally:
        reproduce.PAPERS.clear()
        reproduce.PAPERS.update(old)
        for m in mods.values():
            sys.modules.pop(m.__name__, None)
    assert rc == 0
    return out / "report.html"


def importlib_spec(mod):
    import importlib.util

    return importlib.util.find_spec(mod) is not None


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
