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


# ---- 6 and 9. identify motion: logs it cannot fit are refused, never hang, never print nonsense ----

@pytest.fixture(scope="module")
def motion_logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    rc, out, err = cli("experiment", "excitation", "demo", "--speeds", "0.1,0.2", "--out", d / "log.csv", "-q")
    assert rc == 0, err
    t, x, u = np.loadtxt(d / "log.csv", delimiter=",", comments="#", skiprows=2).T

    def save(name, t, x, u):
        np.savetxt(d / name, np.column_stack((t, x, u)), delimiter=",", header="t,x,u", comments="", fmt="%.12g")

    save("constant_position.csv", t, np.full_like(x, 0.1), u)
    save("constant_speed.csv", t, 0.1 * t, u)
    save("huge_positions.csv", t, x * 1e300, u)
    save("tiny_positions.csv", t, x * 1e-300, u)
    save("huge_times.csv", t * 1e290, x, u)
    save("huge_inputs.csv", t, x, u * 1e307)
    return d


@pytest.mark.parametrize("log, extra, needle", [
    ("constant_position.csv", [], "moves over 0 m"),
    ("constant_position.csv", ["--pitch", "0.05"], "moves over 0 m"),
    ("constant_speed.csv", [], "does not determine"),
    ("huge_positions.csv", [], "positions within"),
    ("tiny_positions.csv", [], "moves over"),
    ("huge_times.csv", [], "sample period"),
    ("huge_inputs.csv", [], "inputs within"),
    ("log.csv", ["--pitch", "1e-300"], "pitch = 1e-300"),
    ("log.csv", ["--pitch", "1e300"], "the log's travel"),
    ("log.csv", ["--pitch", "1e-9"], "two samples' travel"),
    ("log.csv", ["--cutoff", "2500"], "half the Nyquist"),
    ("log.csv", ["--pitch", "0.05", "--harmonics", "auto"], "auto is for identify cogging"),
])
def test_identify_motion_refuses_a_log_that_does_not_determine_the_fit(motion_logs, log, extra, needle):
    rc, out, err = cli("identify", "motion", motion_logs / log, *extra, "--json", motion_logs / "est.json")
    assert rc == 2 and one_line_error(err) and needle in err, err
    assert out == "" and not (motion_logs / "est.json").exists()


def test_identify_motion_refuses_a_regression_too_large_for_memory(monkeypatch):
    from linmotor.identify import motion

    monkeypatch.setattr(motion, "MAX_REGRESSION_FLOATS", 1000.0)  # the bound of a 1e7-row log, scaled down
    t = np.arange(400) * 1e-3
    with pytest.raises(ValueError, match="decimate the log or fit fewer harmonics"):
        motion.identify_motion(t, 0.01 * np.sin(20 * t), np.cos(20 * t), pitch=0.005, harmonics=100)


# ---- 10. identify cogging: a map shorter than two periods, harmonics beyond what it resolves ----

def test_identify_cogging_refuses_a_pitch_longer_than_half_the_map_and_unresolved_harmonics(tmp_path):
    short = cogging_map(tmp_path / "short.csv", 30, span=0.029)
    rc, out, err = cli("identify", "cogging", short)
    assert rc == 2 and one_line_error(err) and "less than two periods" in err, err
    full = cogging_map(tmp_path / "map.csv", 331)
    rc, out, err = cli("identify", "cogging", full, "--harmonics", "100")
    assert rc == 2 and one_line_error(err) and "Nyquist" in err and "at most 24 harmonics" in err, err
    rc, out, err = cli("identify", "cogging", full, "--pitch", "0.2")
    assert rc == 0 and "less than two pitches" in err, err


# ---- 7. a scenario of 2e5 unknown keys: the work per file is bounded --------------------------

def test_a_scenario_of_two_hundred_thousand_keys_is_refused_before_it_is_parsed(tmp_path):
    from linmotor.scenarios import source

    f = write(tmp_path / "many.toml", cli("show", "demo").stdout
              + "".join(f"[junk{i}]\nk = 1\n" for i in range(200_000)))
    calls = []
    real = source.tomllib.loads
    source.tomllib.loads = lambda text: calls.append(1) or real(text)
    try:
        rc, out, err = cli("validate", f)
    finally:
        source.tomllib.loads = real
    assert rc == 2 and one_line_error(err) and "more than 10000 keys and tables" in err, err
    assert calls == []  # refused from a count of its lines, not after parsing 400 000 lines of TOML
    few = write(tmp_path / "few.toml", cli("show", "demo").stdout + "".join(f"[junk{i}]\nk = 1\n" for i in range(3000)))
    rc, out, err = cli("validate", few)
    assert rc == 2 and one_line_error(err) and "junk0: unknown key" in err and len(err) < 400, err


# ---- 12. sweep and tune: unknown metrics, a sweep store as a study storage, absurd values ------

def test_sweep_and_tune_refuse_what_would_be_reported_as_nonsense(tmp_path):
    sw = write(tmp_path / "m.toml", 'base = "demo"\nmetrics = ["foo_e_max_um"]\ndesign = "grid"\n[[vary]]\n'
                                    'path = "plant.motor.payload"\nvalues = [0.0, 1.0]\n')
    rc, out, err = cli("sweep", sw, "-q")
    assert rc == 2 and one_line_error(err) and "'foo' is not a window" in err, err
    ok = write(tmp_path / "ok.toml", 'base = "demo"\ndesign = "grid"\n[set]\nduration = 0.02\n[[vary]]\n'
                                     'path = "plant.motor.payload"\nvalues = [0.0]\n')
    store = tmp_path / "st.sqlite"
    assert cli("sweep", ok, "--store", store, "-q", "-j", "1").returncode == 0
    before = store.read_bytes()
    rc, out, err = cli("tune", "demo", "-c", "PID", "--params", "kp", "--trials", "1", "--duration", "0.02",
                       "--storage", store, "-q")
    assert rc == 2 and one_line_error(err) and "is a sweep store" in err, err
    assert store.read_bytes() == before
    for key in ("encoder.resolution", "encoder.noise_std"):
        rc, out, err = cli("validate", "demo", "--set", f"{key}=1e308")
        assert rc == 2 and one_line_error(err) and key in err and "1000" in err, err


# ---- 13. bad input is exit 2 with one line, never "unexpected error" -------------------------

@pytest.mark.parametrize("args, needle", [
    (["validate", "demo", "--set", "sim.Ts=1e-308"], "samples"),
    (["validate", "demo", "--set", "duration=1e308"], "samples"),
    (["tune", "demo", "-c", "PID", "--params", "kp", "--trials", "1", "--duration", "1e308", "-q"], "samples"),
    (["validate", "dcarc-case2", "--set", "reference.a_max=1e-300"], "a_max = 1e-300"),
    (["validate", "dcarc-case2", "--set", "reference.j_max=1e-300"], "j_max = 1e-300"),
    (["validate", "demo", "--set", "plant.external.frequency=1e308"], "plant.external.frequency"),
    (["identify", "cogging", "{d}/huge_forces.csv"], "forces within"),
    (["sweep", "{d}/seed.toml"], "seed"),
    (["validate", "{d}/extends.toml"], "5000 characters"),
    (["validate", "a" * 5000], "5000 characters"),
    (["sweep", "a" * 5000], "too long"),
])
def test_bad_input_is_exit_2_in_one_line(tmp_path, args, needle):
    x = np.linspace(0.05, 0.38, 331)
    np.savetxt(tmp_path / "huge_forces.csv", np.column_stack((x, 1e300 * np.sin(2 * np.pi * x / 0.05))),
               delimiter=",", header="position,force", comments="")
    write(tmp_path / "seed.toml", 'base = "demo"\nseed = -1\ndesign = "random"\nsamples = 2\n[[vary]]\n'
                                  'path = "plant.motor.payload"\nuniform = [0.0, 1.0]\n')
    write(tmp_path / "extends.toml", f'extends = "{"a" * 5000}"\n')
    rc, out, err = cli(*[a.format(d=tmp_path) for a in args])
    assert rc == 2 and one_line_error(err) and needle in err and "please report" not in err, err


# ---- 14. messages: in the user's words, one short line, no library warnings ------------------

def test_messages_name_the_users_mistake_in_one_short_line(tmp_path, motion_logs):
    rc, out, err = cli("experiment", "blocked-force", "demo", "--start", "-5e-3", "--stop", "0.05", "--out",
                       tmp_path / "m.csv", "-q")
    assert rc == 0, err  # a negative number in e-notation is a value, not an option
    assert np.loadtxt(tmp_path / "m.csv", delimiter=",", comments="#", skiprows=2)[0, 0] == pytest.approx(-5e-3)
    rc, out, err = cli("analyze", "demo", "--velocity", "1e308")
    assert rc == 2 and one_line_error(err) and "--velocity" in err and "RuntimeWarning" not in err, err
    rc, out, err = cli("validate", "demo", "--set", "sim.Ts=[" + ", ".join(["1.0"] * 20000) + "]")
    assert rc == 2 and one_line_error(err) and "sim.Ts" in err and len(err) < 1100, len(err)
    lines = (motion_logs / "log.csv").read_text().splitlines()
    write(tmp_path / "trailing.csv", "\n".join(["t,x,u"] + [ln + "," for ln in lines[2:]]) + "\n")
    rc, out, err = cli("identify", "motion", tmp_path / "trailing.csv", "-q")
    assert rc == 0 and "mass" in out, err  # a trailing comma on every row is an empty last field
    sw = write(tmp_path / "nokind.toml", 'base = "demo"\n[[vary]]\npath = "plant.motor.payload"\n')
    rc, out, err = cli("sweep", sw)
    assert rc == 2 and one_line_error(err) and "no values or distribution is given" in err, err
    rc, out, err = cli("run", "demo", *SHORT, "--json", "/dev/full")
    assert rc == 1 and one_line_error(err) and "cannot write /dev/full" in err, err


# ---- 11. experiments and measurements of a loop that does not work are flagged --------------

def test_an_experiment_whose_loop_does_not_follow_is_flagged_in_the_file_and_on_stderr(tmp_path):
    out = tmp_path / "e.csv"
    rc, so, err = cli("experiment", "excitation", "demo", "--speeds", "0.1", "--bandwidth", "1e-300", "--out", out)
    assert rc == 0 and "warning: loop: the stage did not follow" in err, err
    assert "# warning: loop: the stage did not follow" in out.read_text()
    rc, so, err = cli("experiment", "blocked-force", "demo", "--noise", "1e308", "--out", tmp_path / "m.csv")
    assert rc == 2 and one_line_error(err) and "--noise" in err and not (tmp_path / "m.csv").exists(), err


def test_analyze_does_not_measure_an_unstable_loop():
    rc, out, err = cli("analyze", "dcarc-case1-set1", "-c", "PID", "--measure", "--json", "-",
                       "--set", 'plant.flexible={frequency=200.0, sensor="load"}')
    assert rc == 0, err
    rec = json.loads(out)[0]
    assert rec["closed_loop_stable"] is False and not any(k.startswith("measured_") for k in rec)
    assert "not measured: the loop is unstable" in err


# ---- 8. a --dask address that is not a Dask scheduler ----------------------------------------

@pytest.mark.parametrize("greeting, needle", [(None, "sent nothing"),            # an HTTP server waits for a request
                                              (b"HTTP/1.0 400 Bad\r\n\r\n", "replied 'HTTP/1.0"),
                                              ("2GB", "the first of 2147483648 bytes")])
def test_a_dask_address_that_is_not_a_scheduler_is_one_line_saying_what_answered(tmp_path, greeting, needle):
    import socket
    import struct
    import threading

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    port = srv.getsockname()[1]
    held = []

    def serve():
        while True:
            try:
                c, _ = srv.accept()
            except OSError:
                return
            held.append(c)
            if greeting == "2GB":
                c.sendall(struct.pack("<QQ", 1, 2 * 1024**3))
            elif greeting is not None:
                c.sendall(greeting)

    threading.Thread(target=serve, daemon=True).start()
    sw = write(tmp_path / "s.toml", 'base = "demo"\ndesign = "grid"\n[set]\nduration = 0.02\n[[vary]]\n'
                                    'path = "plant.motor.payload"\nvalues = [0.0]\n')
    try:
        rc, out, err = cli("sweep", sw, "--dask", f"127.0.0.1:{port}", "-q")
    finally:
        srv.close()
        for c in held:
            c.close()
    assert rc == 2 and one_line_error(err) and "not a Dask scheduler" in err and needle in err, err


# ---- 13 (concurrency). two tunings of one storage at once both finish -------------------------

@pytest.mark.slow
def test_two_tunings_of_one_storage_at_once_both_finish(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from helpers import cli_process

    args = ("tune", "demo", "-c", "PID", "--params", "kp", "--trials", "3", "--duration", "0.05",
            "--storage", tmp_path / "t.sqlite", "--json", "-")
    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda _: cli_process(*args), range(2)))
    for rc, out, err in runs:
        assert rc == 0 and "Traceback" not in err and "please report" not in err, err
        assert json.loads(out)["trials"] == 3


def test_identify_motion_refuses_a_cutoff_below_four_cycles_of_the_log(motion_logs):
    rc, out, err = cli("identify", "motion", motion_logs / "log.csv", "--cutoff", "1e-9")
    assert rc == 2 and one_line_error(err) and "four cycles over the log" in err and "Singular" not in err, err
