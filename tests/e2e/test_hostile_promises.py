"""The newer commands (identify, experiment, analyze, sweep, tune) and the output targets held to
the promises of ``run``: nothing of the user's lost, no output that is an input, nothing lost to
a closed stream, memory bounded by the input, no silent nonsense, the right exit code and one
line. In-process through ``helpers.cli``, as subprocesses (``helpers.cli_process``) where closed
streams and signals are the point.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from helpers import ROOT, cli, one_line_error, write

SHORT = ("--duration", "0.05", "-q")


# ---- 1. --out keeps what linmotor did not write, with its mode and times ----------------------

@pytest.mark.slow
@pytest.mark.parametrize("command", [["run", "demo", *SHORT], ["analyze", "demo", "-q"]])
def test_out_keeps_the_users_hidden_files_directories_and_modes(tmp_path, command):
    d = tmp_path / "o"
    assert cli(*command, "--out", d).returncode == 0
    (d / ".gitignore").write_text("*.npz\n")
    (d / "notes").mkdir()
    (d / "notes" / ".keep").write_text("")
    (d / "empty").mkdir()
    (d / "priv").mkdir()
    (d / "priv" / "data").write_text("mine")
    os.chmod(d / "priv", 0o700)
    os.utime(d / "priv" / "data", (1.5e9, 1.5e9))
    os.utime(d / "priv", (1.5e9, 1.5e9))
    (d / "link").symlink_to(tmp_path)
    rc, out, err = cli(*command, "--out", d)
    assert rc == 0, err
    assert (d / ".gitignore").read_text() == "*.npz\n" and (d / "notes" / ".keep").is_file()
    assert (d / "empty").is_dir() and (d / "priv" / "data").read_text() == "mine"
    assert stat.S_IMODE((d / "priv").stat().st_mode) == 0o700
    assert (d / "priv" / "data").stat().st_mtime == 1.5e9 and (d / "priv").stat().st_mtime == 1.5e9
    assert (d / "link").is_symlink() and os.readlink(d / "link") == str(tmp_path)
    assert (d / "metrics.json").is_file() or (d / "analysis.json").is_file()


# ---- 2. an output that is an input or another output ------------------------------------------

@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("inputs")
    assert cli("show", "demo").returncode == 0
    write(d / "s.toml", cli("show", "demo").stdout)
    assert cli("experiment", "blocked-force", "demo", "--out", d / "map.csv", "-q").returncode == 0
    x = np.linspace(0, 0.1, 400)
    write(d / "log.csv", "t,x,u\n" + "".join(f"{i * 1e-3},{0.1 * np.sin(20 * i * 1e-3)},{np.cos(3 * i * 1e-3)}\n"
                                             for i in range(x.size)))
    write(d / "sw.toml", 'base = "s.toml"\ndesign = "grid"\n[[vary]]\npath = "plant.motor.payload"\n'
                         'values = [0.0, 1.0]\n')
    return d


@pytest.mark.parametrize("args, opt", [
    (["run", "{d}/s.toml", "--json", "{d}/s.toml"], "--json"),
    (["analyze", "{d}/s.toml", "--json", "{d}/s.toml"], "--json"),
    (["identify", "motion", "{d}/log.csv", "--json", "{d}/log.csv"], "--json"),
    (["identify", "motion", "{d}/log.csv", "--scenario-out", "{d}/log.csv"], "--scenario-out"),
    (["identify", "cogging", "{d}/map.csv", "--json", "{d}/map.csv"], "--json"),
    (["identify", "cogging", "{d}/map.csv", "--scenario-out", "{d}/x.toml", "--json", "{d}/x.toml"], "--scenario-out"),
    (["experiment", "blocked-force", "{d}/s.toml", "--out", "{d}/s.toml"], "--out"),
    (["experiment", "excitation", "demo", "--out", "{d}/e.npz", "--npz", "{d}/e.npz", "--speeds", "0.1"], "--npz"),
    (["sweep", "{d}/sw.toml", "--json", "{d}/sw.toml"], "--json"),
    (["sweep", "{d}/sw.toml", "--json", "{d}/s.toml"], "--json"),
    (["sweep", "{d}/sw.toml", "--store", "{d}/st.sqlite", "--json", "{d}/st.sqlite"], "--json"),
    (["tune", "demo", "-c", "PID", "--params", "kp", "--trials", "1", "--storage", "{d}/t.sqlite",
      "--json", "{d}/t.sqlite"], "--json"),
    (["run", "{d}/s.toml", "--json", "{d}/hard.toml"], "--json"),   # a hard link of the scenario
    (["run", "{d}/s.toml", "--json", "{d}/soft.toml"], "--json"),   # a symbolic link to it
])
def test_an_output_that_is_an_input_or_another_output_is_refused(files, args, opt):
    if not (files / "hard.toml").exists():
        os.link(files / "s.toml", files / "hard.toml")
        (files / "soft.toml").symlink_to(files / "s.toml")
    before = {p.name: p.read_bytes() for p in files.iterdir() if p.is_file()}
    rc, out, err = cli(*[a.format(d=files) for a in args], "-q")
    assert rc == 2 and one_line_error(err) and opt in err and "is the same file as" in err, err
    assert {p.name: p.read_bytes() for p in files.iterdir() if p.is_file()} == before


# ---- 3. --json - with standard output closed ------------------------------------------------

@pytest.mark.parametrize("args", [["run", "demo", *SHORT, "--json", "-"],
                                  ["identify", "cogging", "{d}/map.csv", "--json", "-"],
                                  ["sweep", "{d}/sw.toml", "-q", "--json", "-"],
                                  ["experiment", "blocked-force", "demo", "-q"]])
def test_an_output_to_a_closed_standard_output_is_an_error(files, args):
    cmd = [sys.executable, "-m", "linmotor", *[a.format(d=files) for a in args]]
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=120,
                       close_fds=True, preexec_fn=lambda: os.close(1))
    assert p.returncode == 1 and one_line_error(p.stderr) and "standard output is closed" in p.stderr, p.stderr


# ---- 4. --npz writes the name given ----------------------------------------------------------

def test_npz_is_written_under_the_name_given_or_refused(tmp_path):
    (tmp_path / "result.npz").write_text("keep")
    args = ["experiment", "excitation", "demo", "--out", "/dev/null", "--speeds", "0.1", "-q"]
    rc, out, err = cli(*args, "--npz", tmp_path / "result.bin")
    assert rc == 2 and one_line_error(err) and "--npz" in err and ".npz" in err
    assert (tmp_path / "result.npz").read_text() == "keep" and not (tmp_path / "result.bin").exists()
    rc, out, err = cli(*args, "--npz", "/dev/full")
    assert rc == 1 and "/dev/full" in err and "No space left" in err and not os.path.exists("/dev/full.npz")
    assert cli(*args, "--npz", "/dev/null").returncode == 0 and not os.path.exists("/dev/null.npz")


# ---- 5. identify cogging: memory linear in the map's length ----------------------------------

#: the command in a child process whose address space is capped, printing its peak resident memory
_BOUNDED = """
import resource, runpy, sys
cap = int(sys.argv[1])
resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
sys.argv = ["linmotor", *sys.argv[2:]]
try:
    runpy.run_module("linmotor", run_name="__main__")
finally:
    print("maxrss_kb", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)
"""


def bounded(cap_bytes: int, *args):
    p = subprocess.run([sys.executable, "-c", _BOUNDED, str(cap_bytes), *map(str, args)], capture_output=True,
                       text=True, cwd=ROOT, timeout=900)
    lines = p.stderr.strip().splitlines()
    return p.returncode, p.stdout, "\n".join(lines[:-1]), int(lines[-1].split()[1]) * 1024


def cogging_map(path, n: int, pitch: float = 0.05, span: float = 0.33):
    x = np.linspace(0.05, 0.05 + span, n)
    rng = np.random.default_rng(1)
    f = (1.4 * np.sin(2 * np.pi * x / pitch + 0.3) + 2.8 * np.sin(4 * np.pi * x / pitch + 1.0)
         + 2.1 * np.sin(6 * np.pi * x / pitch + 2.0) + 0.05 * rng.standard_normal(n))
    np.savetxt(path, np.column_stack((x, f)), delimiter=",", header="position,force", comments="", fmt="%.9g")
    return path


@pytest.mark.slow
@pytest.mark.parametrize("n", [20_000, 1_000_000])
def test_identify_cogging_of_a_long_map_fits_in_bounded_memory(tmp_path, n):
    m = cogging_map(tmp_path / "map.csv", n)
    rc, out, err, peak = bounded(2 * 1024**3, "identify", "cogging", m, "--json", tmp_path / "c.json", "-q")
    assert rc == 0, err
    assert peak < 1024**3, f"{peak / 1e6:.0f} MB"
    est = json.loads((tmp_path / "c.json").read_text())
    assert est["cogging"]["pitch"] == pytest.approx(0.05, rel=1e-5)
    assert est["cogging"]["amplitudes"][:3] == pytest.approx([1.4, 2.8, 2.1], abs=0.01)
