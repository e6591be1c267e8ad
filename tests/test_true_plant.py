"""The papers' reproductions read the true plant from their scenarios, bit for bit the values the
scenario files give (in the DCARC paper's normalized units)."""

from __future__ import annotations

import math

import pytest

from linmotor import scenarios
from linmotor.papers import dcarc_truth


def _former_true_theta(payload_kg: float) -> dict:
    """theta as the reproduction wrote it before reading the scenario: the plant's values retyped."""
    out = {"M": 0.1 + payload_kg / 69.0, "B": 0.2, "Af": 0.1}
    for i, (a, ph) in enumerate(zip((0.02, 0.04, 0.03), (0.3, 1.0, 2.0))):
        out[f"Ar{i + 1}s"] = a * math.cos(ph)
        out[f"Ar{i + 1}c"] = a * math.sin(ph)
    out["dn"] = 0.02
    return out


@pytest.mark.parametrize("name, payload", [("dcarc-case1-set1", 0.0), ("dcarc-case1-set2", 5.0)])
def test_true_theta_is_bit_identical_to_the_former_values(name, payload):
    got = dcarc_truth.true_theta(scenarios.load(name))
    want = _former_true_theta(payload)
    assert list(got) == list(want)
    for k in want:
        assert got[k] == want[k], (k, got[k], want[k])  # ==, not approx: the report's numbers stay
    assert dcarc_truth.true_theta(name) == got


@pytest.mark.parametrize("name", [n for n in scenarios.builtin_names() if n.startswith("dcarc-")])
def test_true_plant_is_the_files_normalized_values(name):
    cfg = scenarios.load_config(name)[0].plant
    assert cfg.units == "V"
    t = dcarc_truth.true_plant(name)
    m = cfg.motor
    assert t["M"] == m.mass + m.payload / m.kf and t["B"] == m.viscous
    assert t["Af"] == cfg.forces[1].fc and t["d"] == cfg.external.bias
    cog = cfg.forces[0]
    assert t["pitch"] == cog.pitch and t["harmonics"] == (1, 2, 3, 4, 5)
    assert t["amplitudes"] == tuple(cog.amplitudes) and t["phases"] == tuple(cog.phases)


def test_a_plant_change_reaches_the_reproduction():
    sc = scenarios.load("dcarc-case1-set1", {"plant.motor.payload": 2.0, "plant.forces[0].amplitudes": [0.05],
                                                 "plant.forces[0].phases": [0.3]})
    t = dcarc_truth.true_theta(sc)
    assert t["M"] == 0.1 + 2.0 / 69.0
    assert t["Ar1s"] == 0.05 * math.cos(0.3) and t["Ar2s"] == t["Ar2c"] == t["Ar3s"] == 0.0
