"""Warnings where a result may mislead although the run finished: in the run table, in --json (a
``warnings`` list per record) and in the report; and a sweep's percentiles from too few runs."""

from __future__ import annotations

import json

import pytest

from helpers import cli
from linmotor.sweeps import report as sweep_report


def test_a_run_saturating_more_than_one_percent_says_so(tmp_path):
    rc, out, err = cli("run", "demo", "--duration", "0.3", "--set", "actuator.u_max=0.3", "--quiet",
                       "--json", tmp_path / "m.json", "--out", tmp_path / "out")
    assert rc == 0, err
    rec = json.loads((tmp_path / "m.json").read_text())[0]
    assert rec["saturated_fraction"] > 0.5
    assert len(rec["warnings"]) == 1 and rec["warnings"][0].startswith(
        "saturation: the commanded input exceeded u_max = 0.3 V in ")
    head, row = out.splitlines()[:2]
    assert head.split()[-1] == "warnings" and row.split()[-1] == "saturation"
    assert f"warning: demo PID: {rec['warnings'][0]}" in out
    html = (tmp_path / "out" / "report.html").read_text(encoding="utf-8")
    assert "<td>saturation</td>" in html and "of the samples (more than 1 %)" in html
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())[0]["warnings"] == rec["warnings"]


def test_a_run_within_its_limits_has_no_warning(tmp_path):
    rc, out, err = cli("run", "demo", "--duration", "0.1", "--quiet", "--json", tmp_path / "m.json")
    assert rc == 0, err
    assert json.loads((tmp_path / "m.json").read_text())[0]["warnings"] == []
    assert "warning" not in out


@pytest.mark.parametrize("period, warned", [(1.5, True), (2.0, False), (2.0002, False)])
def test_a_padob_period_off_the_references_by_more_than_a_sample_says_so(tmp_path, period, warned):
    rc, out, err = cli("run", "padob-case1", "-c", "PADOB", "--set", f"controllers[PADOB].params.period={period}",
                       "--duration", "0.05", "--quiet", "--json", tmp_path / "m.json")
    assert rc == 0, err
    w = json.loads((tmp_path / "m.json").read_text())[0]["warnings"]
    if warned:
        assert w == ["period: PADOB's period = 1.5 s differs from the reference's period 2 s by 2500 samples (more "
                     "than one): its memory compares each sample with another phase of the motion (leave period out "
                     "to use the reference's)"]
    else:
        assert w == []


def _records(n: int) -> list:
    return [{"controller": "PID", "e_max_um": float(i), "status": "ok"} for i in range(n)]


def test_sweep_percentiles_from_too_few_runs_say_so():
    assert [sweep_report.runs_needed(p) for p in (50, 90, 99)] == [2, 10, 100]
    few = sweep_report.percentiles(_records(2), ["e_max_um"])
    assert few.loc[("PID", "e_max_um"), "warnings"] == "from 2 runs: p90 needs >= 10, p99 >= 100"
    some = sweep_report.percentiles(_records(12), ["e_max_um"])
    assert some.loc[("PID", "e_max_um"), "warnings"] == "from 12 runs: p99 needs >= 100"
    assert sweep_report.percentiles(_records(100), ["e_max_um"]).loc[("PID", "e_max_um"), "warnings"] == ""
    # diverged runs are counted, not included: 99 finished runs of 150 are too few for p99
    mixed = _records(99) + [{"controller": "PID", "status": "diverged"}] * 51
    assert sweep_report.percentiles(mixed, ["e_max_um"]).loc[("PID", "e_max_um"), "warnings"] == \
        "from 99 runs: p99 needs >= 100"


def test_the_sweep_command_prints_the_percentile_warning(tmp_path, capsys):
    from linmotor import cli as command_line

    f = tmp_path / "s.toml"
    f.write_text('base = "demo"\ncontrollers = ["PID"]\n[set]\nduration = 0.05\n'
                 '[[vary]]\npath = "plant.motor.payload"\nvalues = [0.0, 0.5]\n')
    assert command_line.main(["sweep", str(f), "--workers", "1", "-q"]) == 0
    out = capsys.readouterr().out
    assert "warning: PID e_max_um: percentiles from 2 runs: p90 needs >= 10, p99 >= 100 runs" in out
