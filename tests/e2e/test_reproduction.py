"""`linmotor reproduce all` at a short duration (run once per test run, the ``reproduction``
fixture of conftest.py): the numbers stay those of a stored copy, the figure files follow one
naming style, and the report holds every section, table and figure of both papers.

The stored copy (tests/data/reproduce_all_2s_metrics.json) is metrics.json of
``linmotor reproduce all --duration 2`` without the wall times. A change that is meant to move the
reproduced numbers rewrites it (the command below) and says why in its commit; any other change
must leave every number bit-identical. The test asserts the records' ``warnings`` are empty for
every run of the papers and compares the rest. The numbers are those of OpenBLAS's Haswell kernels
and numpy's AVX2 loops (pinned by tests/conftest.py and the Makefile): on a CPU that takes other
kernels the PADOB cases' stick-slip amplifies last-bit differences to ~1e-4 relative.

    linmotor reproduce all --duration 2 --out /tmp/rep2 -q && python - <<'PY'
    import json; r = json.load(open("/tmp/rep2/metrics.json"))
    [x.pop("sim_wall_s", None) for x in r]
    json.dump(r, open("tests/data/reproduce_all_2s_metrics.json", "w"), indent=1, sort_keys=True)
    PY
"""

from __future__ import annotations

import json

import pytest

from helpers import DATA, check_reproduction

STORED = DATA / "reproduce_all_2s_metrics.json"
FIELDS = ("scenario", "controller", "e_max_um", "e_rms_um", "e_final_um", "e_rms_final_um",
          "e_max_per_period_um", "u_rms", "u_peak", "saturated_fraction", "duration_s", "sim_wall_s",
          "e_meas_max_um", "e_meas_rms_um", "e_meas_final_um", "e_meas_rms_final_um", "u_unit")


@pytest.fixture(scope="module")
def reproduced(reproduction):
    assert reproduction.returncode == 0, reproduction.stderr[-3000:]
    return reproduction.results


def test_reproduced_numbers_are_bit_identical_to_the_stored_copy(reproduced):
    got = json.loads((reproduced / "metrics.json").read_text())
    want = json.loads(STORED.read_text())
    for r in got:
        r.pop("sim_wall_s", None)
        # a field the stored copy predates: none of the papers' runs saturates or mismatches a period
        assert r.pop("warnings") == [], (r["scenario"], r["controller"])
    assert [(r["scenario"], r["controller"]) for r in got] == [(r["scenario"], r["controller"]) for r in want]
    for g, w in zip(got, want):
        w.pop("warnings", None)
        assert g == w, (g["scenario"], g["controller"], {k: (g.get(k), w.get(k)) for k in set(g) | set(w)
                                                         if g.get(k) != w.get(k)})


def test_figure_files_follow_one_style(reproduced):
    pngs = list(reproduced.rglob("*.png"))
    assert len(pngs) > 10
    for p in pngs:
        assert p.stem == p.stem.lower() and "-" not in p.stem, p.name
        assert p.with_suffix(".svg").is_file(), p.name


def test_reproduce_all_writes_the_report_metrics_and_every_figure(reproduction, reproduced):
    check_reproduction(reproduced, reproduction.stdout)
    recs = reproduction.records()
    assert {r["paper"] for r in recs} == {"dcarc", "padob"}
    for k in FIELDS:
        assert k in recs[0], k
    assert "e_max_um" in reproduction.stdout


def test_the_dcarc_reproduction_has_the_identification_step(reproduction, reproduced):
    html = (reproduced / "report.html").read_text(encoding="utf-8")
    assert "Identification (Section V.A, Fig. 2, eq (38))" in html
    for stem in ("dcarc_identify_cogging", "dcarc_identify_dcarc1"):
        assert (reproduced / "dcarc" / f"{stem}.png").is_file() and (reproduced / "dcarc" / f"{stem}.svg").is_file()
    recs = {r["scenario"]: r for r in reproduction.records()}
    ident, paper = recs["dcarc-case1-set1-identified"], recs["dcarc-case1-set1-paper-theta0"]
    assert ident["duration_s"] == pytest.approx(paper["duration_s"]) and ident["duration_s"] > 1.9
    assert ident["e_max_um"] < paper["e_max_um"]  # the identified start removes the initial transient


def test_the_report_has_the_loop_analysis(reproduced):
    html = (reproduced / "report.html").read_text(encoding="utf-8")
    assert "Loop analysis: Case 1 PID and DCARC1" in html and "Loop analysis: PI-DOB and DOB" in html
    assert "DOB loop margins beside its last-period max" in html
    for f in ("dcarc/dcarc_loop_set1.png", "dcarc/dcarc_loop_set2.svg", "padob/padob_loop_case1.png",
              "padob/padob_loop_q_study.png"):
        assert (reproduced / f).stat().st_size > 10_000, f


def test_the_dcarc_tables_stand_beside_the_papers_numbers(reproduced):
    """Tables I and II of the DCARC paper beside ours: the paper's own values (4 digits in the report)."""
    from linmotor.papers.dcarc import PAPER_TABLES

    html = (reproduced / "report.html").read_text(encoding="utf-8")
    values = [v for rows in PAPER_TABLES.values() for pair in rows.values() for v in pair]
    assert len(values) == 12
    for v in values:  # e_M and L2[e] of PID, DCARC1 and DCARC2 in sets 1 and 2
        assert f">{v:.4g}</td>" in html, v
