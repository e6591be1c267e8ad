"""End-to-end tests of the `linmotor` command: list, show, validate, run and reproduce, their
outputs and their errors. In-process (the same ``main`` the console script calls); as a
subprocess where a shell pipe or the installed script is the point.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import types
from pathlib import Path

import pytest

from linmotor import cli as command_line
from linmotor.commands import reproduce
from linmotor.scenarios import builtin_names

from helpers import check_reproduction, cli, command

FIELDS = ("scenario", "controller", "e_max_um", "e_rms_um", "e_final_um", "e_rms_final_um",
          "e_max_per_period_um", "u_rms", "u_peak", "saturated_fraction", "duration_s", "sim_wall_s",
          "e_meas_max_um", "e_meas_rms_um", "e_meas_final_um", "e_meas_rms_final_um", "u_unit")


def start(*args, cwd=None, stdin=None):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen(command(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.PIPE if stdin is not None else subprocess.DEVNULL,
                            cwd=cwd, text=True, env=env)


def finish(p, stdin=None, timeout=240):
    out, err = p.communicate(stdin, timeout=timeout)
    return p.returncode, out, err


# ---- list, show | validate -------------------------------------------------------------------

def test_list_show_validate(tmp_path):
    shell = f"{' '.join(command('show', 'demo'))} | {' '.join(command('validate', '-'))}"
    p_shell = subprocess.Popen(shell, shell=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rc, out, err = cli("list")
    assert rc == 0, err
    lines = out.splitlines()
    for name in builtin_names():
        assert any(line.split()[:1] == [name] for line in lines), name
    assert any(line.split()[:1] == ["PID"] for line in lines)

    rc, toml_text, err = cli("show", "demo")
    assert rc == 0, err
    assert 'name = "demo"' in toml_text
    rc, out2, _ = cli("show", "demo", "--set", "plant.motor.payload=3")
    assert rc == 0 and "payload = 3" in out2

    # show piped into validate (standard input), and via a file
    f = tmp_path / "mine.toml"
    f.write_text(toml_text, encoding="utf-8")
    rc, out, err = cli("validate", "-", stdin=toml_text)
    assert rc == 0, err
    assert "OK" in out and "demo" in out
    rc, out, err = cli("validate", f)
    assert rc == 0 and "OK" in out and str(f) in out, err
    rc, out, err = finish(p_shell)  # show | validate - in a shell
    assert rc == 0 and "OK" in out, err


# ---- run ------------------------------------------------------------------------------------

def test_run_with_set_json_stdout_and_out(tmp_path):
    out_dir = tmp_path / "out"
    p_json = start("run", "demo", "--set", "plant.motor.payload=2", "--set", "controllers[PID].params.kp=20000",
                   "--controller", "PID", "--duration", "0.2", "--json", "-", "--out", out_dir)
    rc, out, err = finish(p_json)
    assert rc == 0, err
    records = json.loads(out)  # stdout holds only JSON
    assert isinstance(records, list) and len(records) == 1
    rec = records[0]
    for k in FIELDS:
        assert k in rec, k
    assert rec["scenario"] == "demo" and rec["controller"] == "PID"
    assert rec["duration_s"] == pytest.approx(0.2)
    assert isinstance(rec["e_max_per_period_um"], list)
    assert 0 < rec["e_rms_um"] <= rec["e_max_um"]
    assert "e_max_um" in err  # the table goes to stderr when stdout carries JSON
    for name in ("demo_error.png", "demo_error.svg", "demo_pid.npz", "metrics.json", "metrics.csv", "report.html"):
        assert (out_dir / name).is_file(), name
    assert json.loads((out_dir / "metrics.json").read_text())[0]["controller"] == "PID"
    assert not [p for p in out_dir.iterdir() if p.name.endswith(".part")]
    assert f"wrote {out_dir}/: demo_error.png/.svg, demo_<controller>.npz, metrics.json, metrics.csv, report.html" in err
    from linmotor.sim import Result

    r = Result.load(out_dir / "demo_pid.npz")
    assert r.duration == pytest.approx(0.2)

    rc, out, err = cli("run", "demo", "--duration", "0.1", "--quiet", "--json", tmp_path / "m.json")
    assert rc == 0, err
    assert "e_max_um" in out  # the metrics table on stdout
    assert json.loads((tmp_path / "m.json").read_text())[0]["duration_s"] == pytest.approx(0.1)
    assert err == ""  # --quiet


def test_run_that_diverges_exits_1(tmp_path):
    rc, out, err = cli("run", "demo", "--duration", "0.1", "--set", "sim.travel=1e-7", "--json", tmp_path / "d.json")
    assert rc == 1
    assert "Traceback" not in err
    assert "diverged" in err
    rec = json.loads((tmp_path / "d.json").read_text())[0]
    assert rec["status"].startswith("simulation of 'PID' diverged")


def test_run_c_checks_and_runs_only_the_chosen_controllers(tmp_path):
    """Another controller's bad entry is not the chosen one's error; an unknown name still is."""
    bad = ("--set", "controllers[DOB].params.K0=-1")
    rc, out, err = cli("run", "padob-case1", *bad, "--duration", "0.05", "--quiet")
    assert rc == 2 and "controllers[1] (DOB): K0 = -1.0 is invalid" in err
    rc, out, err = cli("run", "padob-case1", *bad, "-c", "PI-DOB", "--duration", "0.05", "--quiet",
                       "--json", tmp_path / "m.json")
    assert rc == 0, err
    assert [r["controller"] for r in json.loads((tmp_path / "m.json").read_text())] == ["PI-DOB"]
    rc, out, err = cli("run", "padob-case1", "-c", "PADOB-X", "--duration", "0.05")
    assert rc == 2 and "controller = 'PADOB-X' is invalid" in err and "PADOB-paper" in err


# ---- bad input ------------------------------------------------------------------------------

DEMO = (Path(command_line.__file__).parent / "scenarios" / "demo.toml").read_text(encoding="utf-8")


def test_bad_input_gives_exit_2_and_one_line(tmp_path):
    (tmp_path / "notoml.toml").write_text("[plant\nmass = \n", encoding="utf-8")
    (tmp_path / "unknown.toml").write_text(DEMO.replace("substeps = 10", "substeps = 10\nsubstepz = 3"))
    (tmp_path / "type.toml").write_text(DEMO.replace("substeps = 10", 'substeps = "ten"'))
    (tmp_path / "range.toml").write_text(DEMO.replace("Ts = 2e-4", "Ts = -2e-4"))
    (tmp_path / "ctrl.toml").write_text(DEMO.replace('name = "PID"', 'name = "PIDD"'))
    out = tmp_path / "out"
    js = tmp_path / "m.json"
    cases = {
        "missing file": (["validate", tmp_path / "missing.toml"], "no such file"),
        "missing file run": (["run", tmp_path / "missing.toml", "--out", out, "--json", js], "no such file"),
        "not TOML": (["validate", tmp_path / "notoml.toml"], "not valid TOML"),
        "unknown key": (["run", tmp_path / "unknown.toml", "--out", out], "sim.substepz: unknown key"),
        "wrong type": (["validate", tmp_path / "type.toml"], "sim.substeps"),
        "out of range": (["run", tmp_path / "range.toml", "--json", js], "Ts = -0.0002 is invalid"),
        "unknown scenario": (["run", "no-such-scenario", "--out", out], "no-such-scenario"),
        "unknown show": (["show", "no-such-scenario"], "no-such-scenario"),
        "unknown controller": (["run", "demo", "--controller", "LQR", "--out", out, "--json", js], "'LQR'"),
        "unknown preset in file": (["validate", tmp_path / "ctrl.toml"], "PIDD"),
        "set on a missing path": (["run", "demo", "--set", "sim.Tss=1", "--out", out], "sim.Tss does not exist"),
        "set without =": (["run", "demo", "--set", "sim.Ts"], "key.path=value"),
        "set wrong type": (["validate", "demo", "--set", "sim.substeps=ten"], "sim.substeps"),
        "bad duration": (["run", "demo", "--duration", "abc"], "--duration"),
        "negative duration": (["run", "demo", "--duration", "-1", "--out", out], "--duration"),
        "unknown command": (["frobnicate"], "frobnicate"),
        "unknown option": (["run", "demo", "--bogus"], "--bogus"),
        "unknown paper": (["reproduce", "nopaper"], "nopaper"),
        "json into a directory": (["run", "demo", "--json", tmp_path], "is a directory"),
    }
    # one as the installed script runs it, the rest in-process (the same main)
    proc = start(*cases["unknown key"][0])
    results = {k: cli(*args) for k, (args, _) in cases.items() if k != "unknown key"}
    results["unknown key"] = finish(proc)
    for k, (rc, so, se) in results.items():
        expect = cases[k][1]
        assert rc == 2, (k, rc, se)
        assert "Traceback" not in se, (k, se)
        lines = se.strip().splitlines()
        assert len(lines) == 1, (k, se)
        assert lines[0].startswith("linmotor: error: "), (k, se)
        assert expect in lines[0], (k, se)
        assert so == "", (k, so)
    assert not out.exists() and not js.exists()  # nothing half-written


def test_no_command_is_one_line_naming_the_commands_exit_2():
    rc, out, err = cli()
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "a command is missing" in err and "run" in err and "--help" in err


# ---- reproduce ------------------------------------------------------------------------------

def test_reproduce_says_clearly_when_a_paper_module_is_missing(tmp_path, monkeypatch):
    # one paper module present (a stand-in), the other missing: nothing runs, exit 2
    m = stand_in_paper("dcarc")
    monkeypatch.setitem(sys.modules, m.__name__, m)
    monkeypatch.setattr(reproduce, "PAPERS", {"dcarc": m.__name__, "padob": "linmotor.papers.no_such_paper_module"})
    rc, out, err = cli("reproduce", "all", "--out", tmp_path / "r")
    assert rc == 2 and out == ""
    assert "linmotor.papers.no_such_paper_module is not installed" in err and "nothing was run" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "r").exists()


# An in-process reproduction with stand-in paper modules built from the demo scenario: it
# checks the report writer, metrics.json/csv and progress plumbing while the real modules are
# being written (the real ones are tested above when present).

def stand_in_paper(paper: str, payloads=(0.0, 2.0)):
    from linmotor import scenarios
    from linmotor.report import base, figures, records

    def reproduce(out_dir, duration=None, progress=None):
        import pandas as pd

        out_dir = Path(out_dir)
        rep = base.PaperReport(paper=paper, title=f"Stand-in for {paper} (demo scenario)")
        for m in payloads:
            s = scenarios.load("demo", {"plant.motor.payload": m})
            if progress:
                progress(f"demo payload {m}")
            r = s.run("PID", duration)
            rec = records.record(r, f"demo-payload{m:g}")
            rep.records.append(rec)
            frame = pd.DataFrame({"controller": ["PID"], "e_M paper [µm]": [float("nan")],
                                  "e_M ours [µm]": [rec["e_max_um"]]})
            fig = figures.error_panels([r], f"demo, payload {m:g} kg")
            png = figures.save(fig, out_dir, f"demo-payload{m:g}")
            rep.sections.append(base.Section(
                title=f"Payload {m:g} kg", text="Some *text* with a list:\n\n- one\n- two\n",
                tables=[base.Table(caption="Table I (stand-in)", frame=frame)],
                figures=[base.Figure(caption=f"Tracking error, payload {m:g} kg", png=png)]))
        return rep

    mod = types.ModuleType(f"standin_{paper}")
    mod.reproduce = reproduce
    return mod


@pytest.fixture
def stand_ins(monkeypatch):
    mods = {p: stand_in_paper(p) for p in reproduce.PAPERS}
    for p, m in mods.items():
        monkeypatch.setitem(sys.modules, m.__name__, m)
    monkeypatch.setattr(reproduce, "PAPERS", {p: m.__name__ for p, m in mods.items()})
    return mods


def test_reproduce_pipeline_with_stand_in_papers(tmp_path, stand_ins, capsys):
    out = tmp_path / "results"
    rc = command_line.main(["reproduce", "all", "--out", str(out), "--duration", "0.05", "--json", str(tmp_path / "r.json")])
    so, se = capsys.readouterr()
    assert rc == 0, se
    check_reproduction(out, so)
    recs = json.loads((tmp_path / "r.json").read_text())
    assert [r["paper"] for r in recs] == ["dcarc", "dcarc", "padob", "padob"]
    assert (out / "dcarc" / "demo_payload2.svg").is_file()
