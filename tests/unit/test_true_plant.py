"""The papers' reproductions read the true plant from their scenarios, bit for bit the values the
scenario files give (in the DCARC paper's normalized units)."""

from __future__ import annotations

import math

import pytest

from linmotor import scenarios
from linmotor.papers import dcarc


@pytest.mark.parametrize("name", [n for n in scenarios.builtin_names() if n.startswith("dcarc-")])
def test_true_plant_is_the_files_normalized_values(name):
    cfg = scenarios.load_config(name)[0].plant
    assert cfg.units == "V"
    t = dcarc.true_plant(name)
    m = cfg.motor
    assert t["M"] == m.mass + m.payload / m.kf and t["B"] == m.viscous
    assert t["Af"] == cfg.forces[1].fc and t["d"] == cfg.external.bias
    cog = cfg.forces[0]
    assert t["pitch"] == cog.pitch and t["harmonics"] == (1, 2, 3, 4, 5)
    assert t["amplitudes"] == tuple(cog.amplitudes) and t["phases"] == tuple(cog.phases)


def test_a_plant_change_reaches_the_reproduction():
    sc = scenarios.load("dcarc-case1-set1", {"plant.motor.payload": 2.0, "plant.forces[0].amplitudes": [0.05],
                                                 "plant.forces[0].phases": [0.3]})
    t = dcarc.true_theta(sc)
    assert t["M"] == 0.1 + 2.0 / 69.0
    assert t["Ar1s"] == 0.05 * math.cos(0.3) and t["Ar2s"] == t["Ar2c"] == t["Ar3s"] == 0.0
