"""Bad input and hostile environments, tried as a new user would.

Every key of three built-in scenarios (every controller parameter included) gets a string, a
boolean, NaN, inf, -inf, zero, a negative and a huge value, on the command line with ``--set``.
For each, ``validate`` and ``run`` must agree: both reject it with the same one-line error (exit
2), or validate accepts it and the run either succeeds or stops with a one-line divergence message
(exit 1). Never a traceback, never an "unexpected error". Then the output targets: devices,
FIFOs, symbolic links, unwritable and impossible paths, a full device, name collisions; and, as
real subprocesses, interrupted (SIGINT, SIGTERM, SIGKILL) and concurrent writes of one
directory, which must always hold one complete set of outputs.
"""

from __future__ import annotations

import json
import os
import random
import re
import signal
import stat
import subprocess
import sys
import threading
import time
import tomllib
from pathlib import Path

import pytest



from helpers import ROOT, cli

SCENARIOS = ("demo", "padob-case1", "dcarc-case2")
SHORT = {"demo": "0.05", "padob-case1": "0.05", "dcarc-case2": "0.05"}
NUMBER_VALUES = {"string": '"abc"', "boolean": "true", "nan": "nan", "inf": "inf", "-inf": "-inf",
                 "zero": "0", "negative": "-1", "huge": "1e300"}
INT_VALUES = {**NUMBER_VALUES, "huge": "1000000000000", "float": "2.5"}
STRING_VALUES = {"boolean": "true", "number": "1", "empty": '""', "unknown": '"no-such-value"'}
LIST_VALUES = {"string": '"abc"', "booleans": "[true]", "nans": "[nan]", "empty": "[]", "scalar": "1.0",
               "huge": "[1e300]"}


def leaves(node, path=""):
    """(key path, value) of every leaf of a resolved scenario (lists of tables by index)."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(node, list) and node and all(isinstance(x, dict) for x in node):
        for i, x in enumerate(node):
            yield from leaves(x, f"{path}[{i}]")
    else:
        yield path, node


def cases():
    out = []
    for name in SCENARIOS:
        rc, text, err = cli("show", name)
        assert rc == 0, err
        resolved = tomllib.loads(text)
        CONTROLLERS[name] = [c["name"] for c in resolved["controllers"]]
        for path, value in leaves(resolved):
            if isinstance(value, bool):
                values = {"string": '"no"', "number": "1", "float": "0.0"}
            elif isinstance(value, int):
                values = INT_VALUES
            elif isinstance(value, float):
                values = NUMBER_VALUES
            elif isinstance(value, str):
                values = STRING_VALUES
            else:
                values = LIST_VALUES
            out += [(name, path, kind, v) for kind, v in values.items()]
    return out


#: scenario -> the names of its controllers, in order
CONTROLLERS: dict = {}
CASES = cases()


def controller_of(name: str, path: str) -> list:
    """``run``'s ``-c`` for a parameter of one controller entry (``controllers[2].params.kp``): that
    controller alone, the only one the value changes; [] (every controller) for any other key (the world
    side, or an entry's name or preset, which may rename it)."""
    m = re.match(r"controllers\[(\d+)\]\.params\.", path)
    return ["-c", CONTROLLERS[name][int(m.group(1))]] if m else []


def check_one(name: str, path: str, value: str) -> str | None:
    """None if validate and run agree and speak in one line; else what went wrong."""
    sets = ["--set", f"{path}={value}"]
    if path != "duration":
        sets = ["--set", f"duration={SHORT[name]}", *sets]
    v_rc, v_out, v_err = cli("validate", name, *sets)
    r_rc, r_out, r_err = cli("run", name, *sets, *controller_of(name, path), "-q")
    for rc, err, cmd in ((v_rc, v_err, "validate"), (r_rc, r_err, "run")):
        if "Traceback" in err or "please report" in err:
            return f"{cmd}: {err.strip()}"
        if rc != 0 and (err.count("\n") != 1 or not err.startswith("linmotor: error: ")):
            return f"{cmd}: not one line: {err!r}"
    if v_rc == 2:
        if r_rc != 2 or r_err != v_err:
            return f"validate rejected ({v_err.strip()}) but run gave {r_rc}: {r_err.strip()}"
        if "invalid" not in v_err and "should" not in v_err and "not" not in v_err:
            return f"the error does not say what is accepted: {v_err.strip()}"
    elif v_rc == 0:
        if r_rc == 2:
            return f"validate accepted, run rejected: {r_err.strip()}"
        if r_rc == 1 and "diverged" not in r_err:
            return f"run failed without diverging: {r_err.strip()}"
        if r_rc not in (0, 1):
            return f"run exit {r_rc}"
    else:
        return f"validate exit {v_rc}: {v_err.strip()}"
    return None


@pytest.mark.slow
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_key_with_hostile_values_validate_equals_run(scenario):
    mine = [c for c in CASES if c[0] == scenario]
    assert len(mine) >= 100  # every key of the scenario, eight kinds of value each
    problems = []
    for name, path, kind, value in mine:
        why = check_one(name, path, value)
        if why:
            problems.append(f"{path}={value} ({kind}): {why}")
    assert not problems, "\n".join(problems[:25]) + f"\n({len(problems)} of {len(mine)})"


@pytest.mark.parametrize("sets, needle", [
    (["controllers[PID].params.kp=1e300"], None),                  # accepted: a huge gain diverges
    (["sim.substeps=1000000000000"], "RK4 steps would take"),
    (["duration=1000000.0"], "GB of memory"),
    (["reference.omega=1e300"], "reference.omega"),
    (["encoder.velocity_filter_order=1000000000000"], "velocity_filter_order"),
])
def test_values_that_would_exhaust_the_machine_are_refused_with_the_figure(sets, needle):
    rc, out, err = cli("validate", "demo", *[a for s in sets for a in ("--set", s)])
    if needle is None:
        assert rc == 0, err
    else:
        assert rc == 2 and needle in err and err.count("\n") == 1


def test_repeats_of_a_billion_are_refused_before_any_allocation():
    rc, out, err = cli("validate", "dcarc-case2", "--set", "reference.repeats=1000000000")
    assert rc == 2 and "reference.repeats" in err and "100000" in err


# ---- output targets ---------------------------------------------------------------------------

def run_json(dest, *extra):
    return cli("run", "demo", "--duration", "0.05", "-q", "--json", dest, *extra)


def test_json_onto_a_device_writes_through_and_keeps_the_device():
    rc, out, err = run_json("/dev/null")
    assert rc == 0, err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_json_onto_a_fifo_with_a_reader_writes_through(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = {}

    def reader():
        with open(fifo) as f:
            got["text"] = f.read()

    t = threading.Thread(target=reader)
    t.start()
    time.sleep(0.2)
    rc, out, err = run_json(fifo)
    t.join(10)
    assert rc == 0, err
    assert json.loads(got["text"])[0]["controller"] == "PID"
    assert stat.S_ISFIFO(fifo.stat().st_mode)  # still a FIFO


def test_json_onto_a_fifo_without_reader_fails_at_once_in_one_line(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    rc, out, err = run_json(fifo)
    assert rc == 1 and err.count("\n") == 1 and "no process reads" in err
    assert stat.S_ISFIFO(fifo.stat().st_mode)


def test_json_onto_a_symlink_updates_its_target_and_keeps_the_link(tmp_path):
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    rc, out, err = run_json(link)
    assert rc == 0, err
    assert link.is_symlink() and json.loads(target.read_text())[0]["controller"] == "PID"


@pytest.mark.parametrize("dest, code, needle", [
    ("{tmp}", 2, "is a directory"),
    ("/etc/hostname/x.json", 2, "is not a directory"),
    ("/proc/linmotor.json", 2, "not writable"),
    ("{tmp}/" + "n" * 300 + ".json", 2, "too long"),
    ("/dev/full", 1, "No space left on device"),
])
def test_json_targets_that_cannot_be_written(tmp_path, dest, code, needle):
    rc, out, err = run_json(dest.format(tmp=tmp_path))
    assert rc == code and needle in err and err.count("\n") == 1, err


@pytest.mark.parametrize("dest, needle", [
    ("/etc/hostname", "not a directory"),
    ("/etc/hostname/sub", "is not a directory"),
    ("/proc/linmotor-out", "not writable"),
    ("{tmp}/" + "d" * 300, "too long"),
])
def test_out_targets_that_cannot_be_written_are_refused_before_running(tmp_path, dest, needle):
    t0 = time.perf_counter()
    rc, out, err = cli("run", "dcarc-case1-set1", "-q", "--out", dest.format(tmp=tmp_path))
    assert rc == 2 and needle in err and err.count("\n") == 1, err
    assert time.perf_counter() - t0 < 5.0  # refused before the 10 s scenario ran


def test_standard_output_on_a_full_device_is_one_line(tmp_path):
    with open("/dev/full", "w") as full:
        p = subprocess.run([sys.executable, "-m", "linmotor", "run", "demo", "--duration", "0.05", "-q", "--json", "-"],
                           stdout=full, stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=120)
    last = p.stderr.strip().splitlines()[-1]  # the table went to stderr before, as with any --json -
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert last.startswith("linmotor: error: ") and "standard output" in last


def test_a_non_ascii_name_on_an_ascii_terminal(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('name = "Bühne"\nduration = 0.05\n[plant]\nmotor = { mass = 1.0 }\n[reference]\n'
                 'type = "sinusoid"\namplitude = 0.01\nomega = 3.0\n[[controllers]]\nname = "Régler"\npreset = "PID"\n')
    p = subprocess.run([sys.executable, "-m", "linmotor", "run", str(f), "-q"], capture_output=True, cwd=ROOT,
                       env={**os.environ, "PYTHONIOENCODING": "ascii", "LC_ALL": "C"}, timeout=120)
    assert p.returncode == 0 and b"Traceback" not in p.stderr
    assert b"R\\xe9gler" in p.stdout


def test_controller_names_that_collide_as_files_are_refused(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('name = "s"\nduration = 0.05\n[plant]\nmotor = { mass = 1.0 }\n[reference]\ntype = "sinusoid"\n'
                 'amplitude = 0.01\nomega = 3.0\n[[controllers]]\nname = "A/B"\npreset = "PID"\n'
                 '[[controllers]]\nname = "a_b"\npreset = "PID"\n')
    for cmd in ("validate", "run"):
        rc, out, err = cli(cmd, f, *(["--out", tmp_path / "o"] if cmd == "run" else []))
        assert rc == 2 and "'A/B' and 'a_b'" in err
    assert not (tmp_path / "o").exists()


# ---- interrupted and concurrent writes (real subprocesses) --------------------------------------

def complete_set(d: Path) -> tuple:
    """The set in ``d``: (metrics.json text, file names); asserts that it is whole."""
    names = sorted(p.name for p in d.iterdir())
    assert not [n for n in names if (n.startswith(".") and n != ".linmotor-set") or n.endswith(".part")], names
    recs = json.loads((d / "metrics.json").read_text())
    ctrls = {r["controller"] for r in recs}
    assert {n for n in names if n.endswith(".npz")} == {f"dcarc_case2_{c.lower().replace('-', '_')}.npz" for c in ctrls}
    assert {"metrics.csv", "report.html", "dcarc_case2_error.png", "dcarc_case2_error.svg"} <= set(names)
    html = (d / "report.html").read_text()
    for r in recs:
        assert f"{r['e_max_um']:.4g}"[:4] in html or r["controller"] in html
    return (d / "metrics.json").read_text(), names


def start(out: Path, *sets) -> subprocess.Popen:
    """``run dcarc-case2`` of two controllers (a set of several runs' files) into ``out``, as a user runs it."""
    args = [sys.executable, "-m", "linmotor", "run", "dcarc-case2", "-c", "PID", "-c", "DCARC1", "-q", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def previous_set(tmp_path_factory):
    d = tmp_path_factory.mktemp("outs") / "out"
    p = start(d, "duration=0.3")
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    return d, complete_set(d)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_an_interrupted_run_leaves_the_old_set_or_the_new_one(previous_set, sig):
    d, _ = previous_set
    old_metrics, old_names = complete_set(d)
    rng = random.Random(sig)
    for attempt in range(2):
        p = start(d, "duration=0.6", f"plant.external.bias={attempt + 1}.0")
        if attempt == 0:  # while it writes the new set: once its staging directory is there
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and p.poll() is None and not any(
                    q.name.startswith(".linmotor-staging") for q in d.parent.iterdir()):
                time.sleep(0.002)
        else:  # at a moment of the run drawn at random (importing, simulating or writing)
            time.sleep(rng.uniform(0.3, 2.5))
        p.send_signal(sig)
        _, err = p.communicate(timeout=300)
        if sig != signal.SIGKILL and p.returncode >= 0:  # < 0: it came before Python ran linmotor at all
            assert p.returncode == 128 + sig or p.returncode == 0, (p.returncode, err)
            assert p.returncode == 0 or (err.count("\n") == 1 and "Traceback" not in err), err
        metrics, names = complete_set(d)
        assert metrics == old_metrics or json.loads(metrics)[0]["duration_s"] == pytest.approx(0.6)
        if metrics != old_metrics:
            old_metrics = metrics
        leftovers = [p.name for p in d.parent.iterdir() if p.name.startswith(".linmotor-staging")]
        if sig != signal.SIGKILL:
            assert not leftovers, leftovers  # cleaned on every exit path it can see
    # a killed writer's staging directory is removed by the next writer of the same directory
    p = start(d, "duration=0.3")
    assert p.wait(timeout=300) == 0
    assert not [p.name for p in d.parent.iterdir() if p.name.startswith(".linmotor-staging")]
    complete_set(d)


#: the command as ``python -m linmotor`` runs it, with a signal sent while it imports its command line
_SIGNAL_DURING_IMPORT = """
import os, signal, sys, time, runpy
class Stall:
    def find_spec(self, name, path=None, target=None):
        if name == "linmotor.cli":
            os.kill(os.getpid(), signal.SIG{sig})
            time.sleep(30)
        return None
sys.meta_path.insert(0, Stall())
sys.argv = ["linmotor", "list"]
runpy.run_module("linmotor", run_name="__main__")
"""


@pytest.mark.parametrize("sig", ["INT", "TERM"])
def test_a_signal_while_the_command_imports_is_its_one_line(sig):
    p = subprocess.run([sys.executable, "-c", _SIGNAL_DURING_IMPORT.format(sig=sig)], capture_output=True,
                       text=True, cwd=ROOT, timeout=60)
    assert p.returncode == 128 + getattr(signal, f"SIG{sig}"), (p.returncode, p.stderr)
    assert p.stderr.count("\n") == 1 and p.stderr.startswith("linmotor: error: ") and "Traceback" not in p.stderr
    assert ("interrupted" if sig == "INT" else "terminated by signal 15") in p.stderr


@pytest.mark.slow
def test_two_concurrent_runs_into_one_directory_leave_one_complete_set(tmp_path):
    d = tmp_path / "out"
    a = start(d, "duration=0.4", "plant.external.bias=0.5")
    b = start(d, "duration=0.5", "plant.external.bias=-0.5")
    for p in (a, b):
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    metrics, names = complete_set(d)
    durations = {r["duration_s"] for r in json.loads(metrics)}
    assert len(durations) == 1 and durations <= {0.4, 0.5}  # one run's set, never a mixture


# ---- inputs that are not files, outputs that would replace what linmotor did not write ----------

@pytest.mark.parametrize("args, needle", [
    (["validate", "/dev/zero"], "not a regular file"),
    (["identify", "cogging", "/dev/zero"], "not a regular file"),
    (["identify", "motion", "/dev/zero"], "not a regular file"),
    (["sweep", "/dev/zero"], "not a regular file"),
    (["validate", ""], "empty path"),
    (["run", "demo", "--out", ""], "empty path"),
    (["run", "demo", "--json", ""], "empty path"),
    (["run", "demo", "--out", "."], "current directory"),
    (["run", "demo", "--out", ".."], "current directory"),
    (["validate", "demo", "--set", "plant.forces=[]", "--set", "plant.forces[0].fc=1"], "0 entries"),
    (["validate", "demo", "--set", "controllers[-1].params.kp=1"], "accepted is an index from 0"),
    (["validate", "demo", "--set", 'name="a\\u0000b"'], "name"),
    (["validate", "demo", "--set", "sim.Ts=" + "[" * 3000 + "]" * 3000], "nested too deeply"),
    (["validate", "demo", "--set", "reference.init_filter.beta=[1e308, 1e308, 1e308]"], "beta"),
])
def test_inputs_and_outputs_that_are_refused_at_once(tmp_path, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    t0 = time.perf_counter()
    rc, out, err = cli(*args)
    assert rc == 2 and needle in err and err.count("\n") == 1, err
    assert "please report" not in err and time.perf_counter() - t0 < 10


def test_an_out_directory_of_other_files_is_not_replaced(tmp_path):
    d = tmp_path / "mine"
    d.mkdir()
    (d / "thesis.tex").write_text("precious")
    rc, out, err = cli("run", "demo", "--duration", "0.05", "-q", "--out", d)
    assert rc == 2 and "did not write" in err
    assert (d / "thesis.tex").read_text() == "precious" and len(list(d.iterdir())) == 1


def test_user_files_in_an_output_directory_survive_and_old_outputs_do_not(tmp_path):
    d = tmp_path / "out"
    assert cli("run", "demo", "--duration", "0.05", "-q", "--out", d)[0] == 0
    (d / "notes.txt").write_text("mine")
    assert cli("run", "dcarc-case2", "-c", "PID", "--duration", "0.05", "-q", "--out", d)[0] == 0
    names = {p.name for p in d.iterdir()}
    assert "notes.txt" in names and "dcarc_case2_pid.npz" in names
    assert "demo_pid.npz" not in names and "demo_error.png" not in names  # the earlier set's files


def test_closed_standard_streams_are_one_line(tmp_path):
    for args, stdio, needle in ((["validate", "-"], {"stdin": subprocess.DEVNULL}, None),):
        pass
    p = subprocess.run(f"{sys.executable} -m linmotor validate - <&-", shell=True, capture_output=True,
                       text=True, cwd=ROOT, timeout=60)
    assert p.returncode == 2 and "standard input is closed" in p.stderr and "please report" not in p.stderr
    p = subprocess.run(f"{sys.executable} -m linmotor run demo --duration 0.05 >&-", shell=True, capture_output=True,
                       text=True, cwd=ROOT, timeout=120)
    assert p.returncode == 0 and "please report" not in p.stderr and "Traceback" not in p.stderr


def test_huge_sweeps_are_refused_before_any_case_is_drawn(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('base = "demo"\ndesign = "grid"\n[[vary]]\npath = "plant.motor.payload"\n'
                 'integers = [0, 1000000000000]\n')
    t0 = time.perf_counter()
    rc, out, err = cli("sweep", f, "-j", "1")
    assert rc == 2 and "cases, too many" in err and "the grid of 1000000000001 values" in err and time.perf_counter() - t0 < 10


def test_a_plugin_that_exits_is_reported(tmp_path):
    (tmp_path / "exits.py").write_text("import sys\nsys.exit(0)\n")
    f = tmp_path / "s.toml"
    f.write_text('plugins = ["exits"]\nname = "p"\nduration = 0.05\n[plant]\nmotor = { mass = 1.0 }\n'
                 '[reference]\ntype = "sinusoid"\namplitude = 0.01\nomega = 3.0\n[[controllers]]\nname = "PID"\n')
    rc, out, err = cli("validate", f)
    assert rc == 2 and "plugins[0]" in err and "SystemExit" in err


@pytest.mark.parametrize("args, needle", [
    (["tune", "demo", "-c", "PID", "--params", "kp", "--seed", "-1", "--trials", "2"], "--seed -1"),
    (["tune", "demo", "-c", "PID", "--params", "kp", "--aggregate", "worst", "--trials", "2"], "--robust"),
    (["experiment", "blocked-force", "demo", "--step", "1e-15", "--out", "m.csv"], "--step"),
    (["identify", "motion", "dup.csv"], "appears twice"),
    (["identify", "cogging", "dup.csv", "--harmonics", "100000"], "from 1 to 100"),
])
def test_command_options_that_are_refused_at_once(tmp_path, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "dup.csv").write_text("t,x,x,u\n0,0,0,0\n1,1,1,1\n")
    rc, out, err = cli(*args)
    assert rc == 2 and needle in err and err.count("\n") == 1, err
    assert not (tmp_path / "m.csv").exists()


def test_ctrl_c_wrapped_by_python_in_another_error_is_still_an_interruption(monkeypatch):
    """Ctrl-C while a class is created (its fields' ``__set_name__``, e.g. a controller's dataclass
    being imported) reaches the command as a RuntimeError caused by the KeyboardInterrupt."""
    from linmotor import cli as command_line
    from linmotor.commands import list as list_command

    class Interrupted:
        def __set_name__(self, owner, name):
            raise KeyboardInterrupt

    def interrupted(args):
        type("Law", (), {"field": Interrupted()})

    monkeypatch.setattr(list_command, "cmd_list", interrupted)
    build = command_line.build_parser

    def parser(argv):
        p = build(argv)
        p._subparsers._group_actions[0].choices["list"].set_defaults(func=interrupted)
        return p

    monkeypatch.setattr(command_line, "build_parser", parser)
    rc, out, err = cli("list")
    assert rc == 130 and err == "linmotor: error: interrupted; nothing half-written was left\n", (rc, err)
