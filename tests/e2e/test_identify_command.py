"""The identify and experiment commands: simulated experiments identified back into a scenario
that runs, and bad input (exit 2, one line, nothing written)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from helpers import cli, cli_process


def test_experiments_identify_and_the_written_scenario_runs(tmp_path):
    mp, exc, npz = tmp_path / "map.csv", tmp_path / "exc.csv", tmp_path / "exc.npz"
    for args in (("experiment", "blocked-force", "dcarc-case1-set1", "--out", mp, "--seed", "2"),
                 ("experiment", "excitation", "dcarc-case1-set1", "--out", exc, "--npz", npz, "--stroke", "0.1",
                  "--speeds", "0.1,0.2,0.4")):
        rc, _, err = cli(*args)
        assert rc == 0, err
    cj, ct = tmp_path / "cog.json", tmp_path / "cog.toml"
    mj, mt = tmp_path / "mot.json", tmp_path / "mot.toml"
    for args in (("identify", "cogging", mp, "--json", cj, "--scenario-out", ct, "--base", "dcarc-case1-set1"),
                 ("identify", "motion", exc, "--pitch", "0.05", "--harmonics", "3", "--units", "V", "--kf", "69",
                  "--controller", "DCARC1", "--u-max", "10", "--json", mj, "--scenario-out", mt,
                  "--base", "dcarc-case1-set1"),
                 ("identify", "motion", npz, "--pitch", "0.05", "--units", "N", "--kf", "69", "--json", "-")):
        rc, out, err = cli(*args)
        assert rc == 0, err
    npz_rec = json.loads(out)
    c = json.loads(cj.read_text())
    assert set(c) >= {"cogging", "ci95", "residual_rms", "condition_number"}
    assert c["cogging"]["pitch"] == pytest.approx(0.05, rel=0.005)
    assert c["cogging"]["amplitudes"][1] == pytest.approx(0.04 * 69, rel=0.05)
    m = json.loads(mj.read_text())
    assert set(m) >= {"mass", "viscous", "coulomb", "bias", "cogging", "ci95", "residual_rms", "condition_number"}
    assert m["mass"] == pytest.approx(0.1, rel=0.02) and m["coulomb"] == pytest.approx(0.1, rel=0.05)
    assert set(m["cogging"]) == {"pitch", "harmonics", "amplitudes", "phases"}
    assert m["dcarc"]["theta0"][:3] == pytest.approx([m["mass"], m["viscous"], m["coulomb"]])
    assert npz_rec["mass"] == pytest.approx(0.1 * 69, rel=0.02)  # the same run read from the .npz, SI
    rc, _, err = cli("run", ct, "--controller", "PID", "--duration", "0.3")
    assert rc == 0, err
    rc, out, err = cli("run", mt, "--duration", "0.3", "--json", "-")
    assert rc == 0, err
    recs = json.loads(out)
    assert [r["controller"] for r in recs] == ["PID", "DCARC1", "DCARC2", "DCARC1-fast", "ARC"]  # the base's
    assert all(r["status"] == "ok" for r in recs)


def test_bad_input_exit_2_one_line_nothing_written(tmp_path):
    t = np.arange(200) * 1e-3
    x = 0.01 * np.sin(5 * t)
    u = np.cos(7 * t)

    def csv(name, text):
        (tmp_path / name).write_text(text)
        return tmp_path / name

    rows = "\n".join(f"{a},{b},{c}" for a, b, c in zip(t, x, u))
    good_head = "t,x,u\n"
    files = {
        "missing column": csv("m.csv", "t,pos,u\n" + rows),
        "no header": csv("h.csv", rows),
        "time backwards": csv("b.csv", good_head + rows.replace("0.005,", "0.0001,", 1)),
        "repeated time": csv("r.csv", good_head + "\n".join(f"{a},{b},{c}" for a, b, c in
                                                           zip(np.repeat(t[:100], 2), x, u))),
        "NaN row": csv("n.csv", good_head + rows.replace(f"\n{t[50]},{x[50]},{u[50]}", f"\n{t[50]},nan,{u[50]}")),
        "empty field": csv("e.csv", good_head + rows.replace(f"\n{t[60]},{x[60]},", f"\n{t[60]},,")),
        "constant input": csv("c.csv", good_head + "\n".join(f"{a},{b},0.5" for a, b in zip(t, x))),
        "too few rows": csv("f.csv", good_head + "\n".join(rows.splitlines()[:5])),
        "short map": csv("s.csv", "position,force\n" + "\n".join(f"{p},{np.sin(p / 0.05 * 6.283)}"
                                                                 for p in np.arange(0, 0.03, 1e-3))),
    }
    js, sc = tmp_path / "out.json", tmp_path / "out.toml"
    expect = {
        "missing column": "column 'x' (position) is missing",
        "no header": "not column names",
        "time backwards": "not strictly increasing",
        "repeated time": "not strictly increasing",
        "NaN row": "is not a number",
        "empty field": "is not a number",
        "constant input": "input is constant",
        "too few rows": "rows",
        "short map": "shorter than one pitch",
    }
    cases = {k: (["identify", "motion", f, "--pitch", "0.05", "--json", js, "--scenario-out", sc, "--base", "demo"]
                 if k != "short map" else ["identify", "cogging", f, "--pitch", "0.05", "--json", js,
                                           "--scenario-out", sc, "--base", "demo"]) for k, f in files.items()}
    cases["bad pitch"] = (["identify", "cogging", files["short map"], "--pitch", "-1", "--json", js], )
    expect["bad pitch"] = "--pitch"
    cases["bad controller"] = (["identify", "motion", files["missing column"], "--controller", "LQR"], )
    expect["bad controller"] = "--controller 'LQR'"
    cases["missing file"] = (["identify", "motion", tmp_path / "nope.csv", "--json", js], )
    expect["missing file"] = "no such file"
    cases = {k: (v if isinstance(v, tuple) else (v,))[0] for k, v in cases.items()}
    results = {k: cli(*args) for k, args in cases.items()}
    results["missing column"] = cli_process(*cases["missing column"])  # once as a user runs it
    for k, (rc, so, se) in results.items():
        assert rc == 2, (k, rc, se)
        assert "Traceback" not in se, (k, se)
        lines = se.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("linmotor: error: "), (k, se)
        assert expect[k] in lines[0], (k, se)
        assert so == "", (k, so)
    assert not js.exists() and not sc.exists()
