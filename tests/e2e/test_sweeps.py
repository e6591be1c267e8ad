"""Sweeps: sweep files, designs, the store, resume after SIGKILL, Dask = local pool, the
command's output and bad input."""

from __future__ import annotations

import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import helpers
from helpers import ROOT, command
from linmotor.papers.dcarc_studies import payload_friction_sweep
from linmotor import cli, sweeps
from linmotor.sweeps import runner
from linmotor.sweeps.store import Store

# wall-clock and placement fields differ from run to run; everything else must not
VOLATILE = {"sim_wall_s", "wall_s", "worker"}

def payload_sweep(design: str, samples: int, duration: float) -> str:
    """The Case 1 payload x friction sweep (PID, DCARC1) at a short duration."""
    return payload_friction_sweep(["PID", "DCARC1"], samples, design=design, seed=3, fixed={"duration": duration},
                                  name=None, metrics=())


def write(tmp_path, text, name="s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def stable(records):
    return [{k: v for k, v in r.items() if k not in VOLATILE} for r in records]


def main_err(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    return code, err


# ---------------------------------------------------------------- sweep files, designs
class TestDesigns:
    def test_grid_is_the_product_in_file_order(self, tmp_path):
        s = sweeps.load(write(tmp_path, """
base = "dcarc-case1-set1"
controllers = ["PID"]
[[vary]]
path = "plant.motor.payload"
values = [0.0, 5.0]
[[vary]]
path = "plant.motor.viscous"
uniform = [0.1, 0.3]
points = 3
[[vary]]
path = "encoder.seed"
integers = [1, 2]
"""))
        assert len(s.cases) == 12
        assert [c.params["plant.motor.payload"] for c in s.cases[:6]] == [0.0] * 6
        assert [c.params["plant.motor.viscous"] for c in s.cases[:6]] == pytest.approx([0.1, 0.1, 0.2, 0.2, 0.3, 0.3])
        assert [c.params["encoder.seed"] for c in s.cases[:4]] == [1, 2, 1, 2]
        assert all(isinstance(c.params["encoder.seed"], int) for c in s.cases)
        assert len({c.scenario_hash for c in s.cases}) == 12

    def test_lhs_has_one_point_per_stratum(self, tmp_path):
        n = 16
        s = sweeps.load(write(tmp_path, payload_sweep(design="lhs", samples=n, duration=1.0)))
        pay = np.array([c.params["plant.motor.payload"] for c in s.cases])
        vis = np.array([c.params["plant.motor.viscous"] for c in s.cases]) / 0.2  # relative factors
        assert sorted(np.floor(pay / 10.0 * n).astype(int)) == list(range(n))
        assert sorted(np.floor((vis - 0.7) / 0.6 * n + 1e-9).astype(int)) == list(range(n))

    def test_sobol_needs_a_power_of_two(self, tmp_path, capsys):
        s = sweeps.load(write(tmp_path, payload_sweep(design="sobol", samples=8, duration=1.0)))
        pay = np.array([c.params["plant.motor.payload"] for c in s.cases])
        assert sorted(np.floor(pay / 10.0 * 8).astype(int)) == list(range(8))  # balanced in 1-D
        code, err = main_err(capsys, "sweep", write(tmp_path, payload_sweep(
            design="sobol", samples=10, duration=1.0), "b.toml"))
        assert code == 2 and "samples = 10 is invalid with design = 'sobol'" in err and "8 or 16" in err

    def test_random_is_seeded_and_relative_scales_the_base_value(self, tmp_path):
        a = sweeps.load(write(tmp_path, payload_sweep(design="random", samples=50, duration=1.0)))
        b = sweeps.load(write(tmp_path, payload_sweep(design="random", samples=50, duration=1.0), "b.toml"))
        assert [c.params for c in a.cases] == [c.params for c in b.cases]
        vis = np.array([c.params["plant.motor.viscous"] for c in a.cases])
        assert np.all((vis >= 0.2 * 0.7) & (vis <= 0.2 * 1.3)) and np.ptp(vis) > 0.06
        assert all(c.overrides["duration"] == 1.0 for c in a.cases)

    def test_normal_and_loguniform(self, tmp_path):
        s = sweeps.load(write(tmp_path, """
base = "dcarc-case1-set1"
design = "random"
samples = 200
[[vary]]
path = "plant.motor.payload"
normal = [5.0, 1.0]
[[vary]]
path = "plant.forces[1].fc"
loguniform = [0.01, 1.0]
"""))
        pay = np.array([c.params["plant.motor.payload"] for c in s.cases])
        fc = np.array([c.params["plant.forces[1].fc"] for c in s.cases])
        assert abs(pay.mean() - 5.0) < 0.2 and abs(pay.std() - 1.0) < 0.15
        assert abs(np.log10(fc).mean() + 1.0) < 0.1 and fc.min() >= 0.01 and fc.max() <= 1.0
        assert s.controllers == ("PID", "DCARC1", "DCARC2", "DCARC1-fast", "ARC")  # default: all of the base


# ---------------------------------------------------------------- bad input: exit 2, one line
BASE_HEAD = 'base = "dcarc-case1-set1"\ncontrollers = ["PID"]\ndesign = "random"\nsamples = 4\n'


@pytest.mark.parametrize("body, expect", [
    ('[[vary]]\npath = "plant.motor.paylod"\nuniform = [0.0, 1.0]\n', "vary[0].path: plant.motor.paylod does not exist"),
    ('[[vary]]\npath = "plant.motor.payload"\nuniform = [2.0, 2.0]\n', "empty or invalid range"),
    ('[[vary]]\npath = "plant.motor.payload"\nnormal = [1.0, -0.5]\n', "scale -0.5"),
    ('[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\nnormal = [1.0, 0.1]\n',
     "accepted is exactly one of"),
    ('[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\nspread = 2\n', "vary[0].spread: unknown key"),
    ('[[vary]]\npath = "plant.motor.mass"\nuniform = [-1.0, 0.0]\n', "case 0"),
])
def test_bad_sweep_file(tmp_path, capsys, body, expect):
    code, err = main_err(capsys, "sweep", write(tmp_path, BASE_HEAD + body))
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("linmotor: error: ") and "Traceback" not in err
    assert expect in err, err


def test_bad_controller_and_design(tmp_path, capsys):
    code, err = main_err(capsys, "sweep", write(tmp_path, BASE_HEAD.replace('["PID"]', '["PIDX"]')
                                                + '[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n'))
    assert code == 2 and "'PIDX' is invalid" in err and "DCARC1" in err
    code, err = main_err(capsys, "sweep", write(tmp_path, BASE_HEAD.replace('"random"', '"halton"')
                                                + '[[vary]]\npath = "plant.motor.payload"\nuniform = [0.0, 1.0]\n'))
    assert code == 2 and "design" in err and "'grid', 'random', 'lhs' or 'sobol'" in err


def small_sweep(tmp_path, duration=0.3, samples=3):
    return write(tmp_path, payload_sweep(design="random", samples=samples, duration=duration))


def test_store_that_is_not_sqlite_or_read_only(tmp_path, capsys):
    f = small_sweep(tmp_path)
    junk = tmp_path / "junk.sqlite"
    junk.write_text("not a database\n")
    code, err = main_err(capsys, "sweep", f, "--store", junk)
    assert code == 2 and err.count("\n") == 1 and "is not an SQLite database" in err and str(junk) in err
    other = tmp_path / "other.sqlite"
    with sqlite3.connect(other) as db:
        db.execute("CREATE TABLE t (x)")
    code, err = main_err(capsys, "sweep", f, "--store", other)
    assert code == 2 and "not a linmotor sweep store" in err
    ro = tmp_path / "ro.sqlite"
    Store(ro).close()
    ro.chmod(0o444)
    try:
        code, err = main_err(capsys, "sweep", f, "--store", ro)
    finally:
        ro.chmod(0o644)
    assert code == 2 and err.count("\n") == 1 and "is read-only" in err


def test_bad_options(tmp_path, capsys):
    f = small_sweep(tmp_path)
    code, err = main_err(capsys, "sweep", f, "--workers", "0")
    assert code == 2 and "--workers" in err and "integer >= 1" in err
    code, err = main_err(capsys, "sweep", f, "--dask", "nonsense")
    assert code == 2 and "--dask 'nonsense' is invalid" in err
    code, err = main_err(capsys, "sweep", tmp_path / "missing.toml")
    assert code == 2 and "no such file" in err


def test_dask_address_that_does_not_answer(tmp_path):
    import socket

    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.monotonic()
    p = subprocess.run(command("sweep", small_sweep(tmp_path), "--dask", f"127.0.0.1:{port}"),
                       capture_output=True, text=True, timeout=60)
    elapsed = time.monotonic() - t0
    assert p.returncode == 2, p.stderr
    assert p.stderr.count("\n") == 1 and f"--dask 127.0.0.1:{port}: no Dask scheduler answered" in p.stderr
    assert elapsed < 20  # a clear error, not a hang (the connect timeout is 4 s; imports add the rest)


# ---------------------------------------------------------------- running, store, report
@pytest.mark.slow
def test_sweep_rows_equal_single_runs_and_worst_case_command_reproduces(tmp_path, capsys):
    f = small_sweep(tmp_path, duration=0.2, samples=3)
    out = tmp_path / "out"
    code = cli.main(["sweep", str(f), "--workers", "2", "--json", str(tmp_path / "s.json"), "--out", str(out), "-q"])
    assert code == 0
    recs = json.loads((tmp_path / "s.json").read_text())
    assert len(recs) == 6 and [r["case"] for r in recs] == [0, 0, 1, 1, 2, 2]
    assert {r["controller"] for r in recs} == {"PID", "DCARC1"}
    for name in ("report.html", "metrics.json", "metrics.csv", "results.parquet", "worst_cases.txt",
                 "s_e_max_um.png", "s_e_rms_um.svg", "store.sqlite"):
        assert (out / name).is_file(), name
    import pandas as pd

    df = pd.read_parquet(out / "results.parquet")
    assert len(df) == 6 and "plant.motor.payload" in df and np.allclose(df["e_max_um"], [r["e_max_um"] for r in recs])
    # the worst PID case's command line gives the same record as the sweep
    lines = (out / "worst_cases.txt").read_text().splitlines()
    head, cmd = lines[0], lines[1]
    assert head.startswith("# PID case ")
    case = int(head.split()[3].rstrip(":"))
    import shlex

    argv = shlex.split(cmd)[1:] + ["--json", str(tmp_path / "one.json")]
    assert cli.main(argv) == 0
    one = json.loads((tmp_path / "one.json").read_text())[0]
    mine = next(r for r in recs if r["case"] == case and r["controller"] == "PID")
    assert mine["e_max_um"] == max(r["e_max_um"] for r in recs if r["controller"] == "PID")
    for k, v in one.items():
        if k not in VOLATILE:
            assert mine[k] == v, k
    capsys.readouterr()


def test_diverged_case_is_recorded_and_the_sweep_goes_on(tmp_path):
    f = write(tmp_path, """
base = "dcarc-case1-set1"
controllers = ["PID"]
[set]
duration = 0.4
[[vary]]
path = "sim.travel"
values = [10.0, 0.001, 5.0]
""")
    sw = sweeps.load(f)
    store = Store(tmp_path / "d.sqlite")
    out = runner.run(sw, store, workers=1)
    assert (out.ran, out.failed) == (3, 1)
    recs = runner.records(sw, store)
    assert [r["status"] == "ok" for r in recs] == [True, False, True]
    assert "diverged" in recs[1]["status"] and "travel range" in recs[1]["status"]
    rows = store.rows()
    assert sorted(r["status"] for r in rows.values()) == ["diverged", "ok", "ok"]
    # rerun: nothing left to do, nothing run twice
    again = runner.run(sw, store, workers=1)
    assert (again.ran, again.skipped) == (0, 3) and store.count() == 3


@pytest.mark.slow
def test_dask_local_cluster_equals_local_pool_bit_for_bit(tmp_path):
    sw = sweeps.load(small_sweep(tmp_path, duration=0.5, samples=3))
    a, b = Store(":memory:"), Store(":memory:")
    pa = runner.run(sw, a, workers=2)
    pb = runner.run(sw, b, workers=2, dask="local")
    assert (pa.executor, pb.executor) == ("pool", "dask") and pb.workers == 2
    ra, rb = runner.records(sw, a), runner.records(sw, b)
    assert len(ra) == 6 and stable(ra) == stable(rb)
    for x, y in zip(ra, rb):  # bit for bit: the floats' bytes, lists included
        for k in x:
            if k not in VOLATILE and isinstance(x[k], float):
                assert np.float64(x[k]).tobytes() == np.float64(y[k]).tobytes(), k


def children(pid: int) -> list:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(d.name))
            except (OSError, IndexError, ValueError):
                pass
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def store_count(store: Path) -> int:
    """Rows committed to a sweep store that another process is writing (0 until its table exists)."""
    if not store.exists():
        return 0
    try:
        with sqlite3.connect(store, timeout=5) as db:
            return db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


@pytest.mark.slow
def test_sigkill_mid_sweep_then_resume(tmp_path):
    """Kill the sweep (parent and workers) once a few runs are committed, rerun, compare with one
    uninterrupted run. Many short runs: the kill lands mid-sweep, at a count of finished runs."""
    f = small_sweep(tmp_path, duration=0.2, samples=24)
    store = tmp_path / "k.sqlite"
    total = 48
    kill_at = random.Random().randint(2, 6)  # a different moment of the sweep on every test run
    p = subprocess.Popen(command("sweep", f, "--workers", "2", "--store", store, "-q"),
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and p.poll() is None and store_count(store) < kill_at:
            time.sleep(0.005)
        assert p.poll() is None, "the sweep finished before it could be killed"
        workers = children(p.pid)
        os.kill(p.pid, signal.SIGKILL)  # the parent only, like kill -9 PID: its workers must follow
        p.wait(timeout=30)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and any(alive(w) for w in workers):
            time.sleep(0.1)
        assert workers and not any(alive(w) for w in workers), "orphaned worker processes"
    finally:
        try:
            os.killpg(p.pid, signal.SIGKILL)  # whatever is left of the process group
        except ProcessLookupError:
            pass
        p.wait(timeout=30)
    assert p.returncode == -signal.SIGKILL
    with sqlite3.connect(store) as db:
        before = db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    assert 2 <= before < total
    out = tmp_path / "resumed.json"
    r = helpers.cli("sweep", f, "--workers", "2", "--store", store, "--json", out)  # the rerun: in this process
    assert r.returncode == 0, r.stderr
    assert f"{total - before} runs done now" in r.stderr and f"{before} already in the store" in r.stderr
    with sqlite3.connect(store) as db:
        keys = db.execute("SELECT scenario_hash, controller, COUNT(*) FROM runs GROUP BY 1, 2").fetchall()
    assert len(keys) == total and all(k[2] == 1 for k in keys)
    resumed = json.loads(out.read_text())
    # the uninterrupted reference, in this process
    sw = sweeps.load(f)
    ref = Store(":memory:")
    runner.run(sw, ref, inline=True)
    assert stable(resumed) == stable(runner.records(sw, ref))


def test_documented_sweep_files_are_valid():
    import re

    root = ROOT
    blocks = []
    for doc in ("docs/sweeps.md", "README.md"):
        blocks += re.findall(r"^```[a-z]*\n(.*?)^```$", (root / doc).read_text(encoding="utf-8"), flags=re.S | re.M)
    found = [b for b in blocks if "[[vary]]" in b]
    assert len(found) >= 2
    for text in found:
        s = sweeps.load_text(text, "doc example")
        assert s.cases and s.controllers


def test_base_scenario_file_beside_the_sweep(tmp_path, capsys):
    d = tmp_path / "study"
    d.mkdir()
    assert cli.main(["show", "demo", "--set", "duration=0.2"]) == 0
    (d / "mine.toml").write_text(capsys.readouterr().out)
    f = write(d, 'base = "mine.toml"\n[[vary]]\npath = "plant.motor.payload"\nvalues = [0.5, 1.5]\n')
    sw = sweeps.load(f)
    assert Path(sw.base) == d / "mine.toml" and "duration = 0.2" in sw.base_text
    store = Store(":memory:")
    out = runner.run(sw, store, inline=True)
    assert out.ran == 2 * len(sw.controllers) and out.failed == 0
    recs = runner.records(sw, store)
    assert {r["plant.motor.payload"] for r in recs} == {0.5, 1.5} and all(r["duration_s"] == pytest.approx(0.2) for r in recs)


def test_help_imports_neither_dask_nor_optuna_nor_matplotlib():
    code = ("import sys; from linmotor import cli; cli.build_parser()\n"
            "print(sorted(m for m in ('dask', 'distributed', 'optuna', 'matplotlib', 'pyarrow') if m in sys.modules))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"
