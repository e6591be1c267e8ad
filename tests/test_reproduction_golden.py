"""`linmotor reproduce all` at a short duration: the numbers stay those of a stored copy, and the
figure files follow one naming style.

The stored copy (tests/data/reproduce_all_2s_metrics.json) is metrics.json of
``linmotor reproduce all --duration 2`` without the wall times. A change that is meant to move the
reproduced numbers rewrites it (the command below) and says why in its commit; any other change
must leave every number bit-identical:

    linmotor reproduce all --duration 2 --out /tmp/rep2 -q && python - <<'PY'
    import json; r = json.load(open("/tmp/rep2/metrics.json"))
    [x.pop("sim_wall_s", None) for x in r]
    json.dump(r, open("tests/data/reproduce_all_2s_metrics.json", "w"), indent=1, sort_keys=True)
    PY
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import ROOT

STORED = Path(__file__).parent / "data" / "reproduce_all_2s_metrics.json"


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("golden") / "results"
    p = subprocess.run([sys.executable, "-m", "linmotor", "reproduce", "all", "--duration", "2", "--out", str(out),
                        "-q"], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert p.returncode == 0, p.stderr
    return out


def test_reproduced_numbers_are_bit_identical_to_the_stored_copy(reproduced):
    got = json.loads((reproduced / "metrics.json").read_text())
    want = json.loads(STORED.read_text())
    for r in got:
        r.pop("sim_wall_s", None)
    assert [(r["scenario"], r["controller"]) for r in got] == [(r["scenario"], r["controller"]) for r in want]
    for g, w in zip(got, want):
        assert g == w, (g["scenario"], g["controller"], {k: (g.get(k), w.get(k)) for k in set(g) | set(w)
                                                         if g.get(k) != w.get(k)})


def test_figure_files_follow_one_style(reproduced):
    pngs = list(reproduced.rglob("*.png"))
    assert len(pngs) > 10
    for p in pngs:
        assert p.stem == p.stem.lower() and "-" not in p.stem, p.name
        assert p.with_suffix(".svg").is_file(), p.name
