"""``lm.Sweep(...)``: a sweep built in Python is the sweep its file would give, checked with the same
messages (a file is built through the constructor)."""

from __future__ import annotations

import inspect
import math
import re

import pytest
import tomli_w

import linmotor as lm
from linmotor import sweeps
from linmotor.sweeps.schema import SweepCfg

from helpers import ROOT

GRID = {"base": "demo", "controllers": ["PID"], "set": {"duration": 0.2},
        "vary": [{"path": "plant.motor.payload", "values": [0.0, 1.5]},
                 {"path": "controllers[PID].params.kp", "uniform": [0.8, 1.2], "points": 3, "relative": True}]}


def test_the_constructor_takes_exactly_the_keys_of_a_sweep_file():
    params = inspect.signature(sweeps.Sweep).parameters
    assert set(params) - {"source", "sweep_dir", "max_cases"} == set(SweepCfg.model_fields)
    assert lm.Sweep is sweeps.Sweep


def _studies_lhs():
    """The keys of the papers' own latin-hypercube study (imported here: it imports pandas and matplotlib)."""
    from linmotor.papers.dcarc_studies import payload_friction

    return payload_friction(["PID", "DCARC1"], 8, fixed={"duration": 0.3})


@pytest.mark.parametrize("make", [lambda: GRID, _studies_lhs], ids=["grid", "lhs"])
def test_the_constructor_gives_the_sweep_of_the_file(make):
    keys = make()
    built = sweeps.Sweep(**keys, source="s.toml")
    read = sweeps.load_text(tomli_w.dumps(keys), "s.toml")
    assert built.cases == read.cases and len(built.cases) == (6 if keys is GRID else 8)
    assert (built.name, built.base, built.base_text, built.controllers, built.paths, built.fixed, built.metrics) == \
           (read.name, read.base, read.base_text, read.controllers, read.paths, read.fixed, read.metrics)
    assert built.config == read.config


BAD = [
    ({"vary": [{"path": "plant.motor.payload", "uniform": [1.0, 0.0]}]}, "is an empty or invalid range"),
    ({"vary": [{"path": "plant.motor.payload", "unifrm": [0.0, 1.0]}]}, "vary[0].unifrm: unknown key"),
    ({"vary": [{"path": "plant.motor.payload", "uniform": [0.0, 1.0]}]}, "needs points = N"),
    ({"vary": [{"path": "plant.motor.payload", "uniform": [0.0, 1.0]}], "design": "sobol", "samples": 6},
     "is a power of 2"),
    ({"vary": [{"path": "plant.motor.payload", "values": [1.0]}], "samples": "4"}, "samples: Input should be"),
    ({"vary": [{"path": "plant.motor.nope", "values": [1.0]}]}, "vary[0].path"),
    ({"vary": [{"path": "plant.motor.payload", "values": [-1.0]}]}, "case 0 (plant.motor.payload=-1.0)"),
    ({"vary": [{"path": "plant.motor.payload", "values": [1.0]}], "controllers": ["DCARC9"]}, "controllers:"),
    ({"vary": [], "controllers": ["PID"]}, "vary: List should have at least 1 item"),
]


@pytest.mark.parametrize("keys, expect", BAD, ids=[e for _, e in BAD])
def test_the_constructor_refuses_what_a_file_refuses_with_the_same_message(keys, expect):
    keys = {"base": "demo", **keys}
    with pytest.raises(sweeps.SweepError) as from_file:
        sweeps.load_text(tomli_w.dumps(keys), "bad.toml")
    with pytest.raises(sweeps.SweepError) as built:
        sweeps.Sweep(**keys, source="bad.toml")
    assert str(built.value) == str(from_file.value)
    assert str(built.value).startswith("bad.toml: ") and expect in str(built.value)
    assert "\n" not in str(built.value)


def test_the_documented_constructor_example_runs():
    text = (ROOT / "docs" / "sweeps.md").read_text(encoding="utf-8")
    blocks = [b for b in re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M) if "lm.Sweep(" in b]
    assert len(blocks) == 1
    ns: dict = {}
    exec(compile(blocks[0], "docs/sweeps.md", "exec"), ns)  # noqa: S102 - the documented example
    sweep, df = ns["sweep"], ns["df"]
    assert len(sweep.cases) == 4 and sweep.controllers == ("PID", "DCARC1")
    assert len(df) == 8 and set(df["status"]) == {"ok"}
    assert all(math.isfinite(v) and v > 0 for v in df["e_rms_um"])
    assert sorted({round(c.params["plant.motor.payload"], 9) for c in sweep.cases}) == \
           sorted(round(v, 9) for v in df["plant.motor.payload"].unique())
