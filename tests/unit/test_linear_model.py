"""Loop analysis asks the components: a controller for its linear part (linear_model), a force term
for its slope; a plugin's controller is analysed and a plugin's force law is not left out silently."""

from __future__ import annotations

import ast
from dataclasses import dataclass, field

import numpy as np
import pytest

from helpers import ROOT
from linmotor.analysis import NoLinearPart, loop_model, margins
from linmotor.analysis.model import forces_left_out, friction_slope
from linmotor.components import spec
from linmotor.control import registry
from linmotor.control.base import Controller
from linmotor.control.linear import LinearPart, gain
from linmotor.layout import Layout
from linmotor.plant import Friction, Motor, Plant
from linmotor.plant.forces import ForceLaw
from linmotor.plant.sensors import Encoder
from linmotor.plant.stage import Stage
from linmotor.sim import SimOptions

STAGE = Stage(Plant(Motor(mass=0.1 * 69.0, kf=69.0, viscous=0.2 * 69.0), (Friction(fc=0.1 * 69.0),)), Encoder(1e-7))
OPTIONS = SimOptions(Ts=2e-4)


@dataclass(frozen=True)
class PD(Controller):
    """A plugin's PD: u = -kp e - kd e'."""

    kp: float = 16000.0
    kd: float = 50.0
    name: str = "PD"

    def linear_model(self, Ts, velocity):
        return LinearPart([gain(["y", "r0", "v", "r1"], [-self.kp, self.kp, -self.kd, self.kd], "u", Ts)],
                          {"kp": self.kp, "kd": self.kd})


def test_a_controller_of_a_plugin_is_analysed_through_its_linear_model():
    pd = loop_model(STAGE, PD(), OPTIONS)
    pid = loop_model(STAGE, registry.make("PID", ki=0.0, mass_ff=0.0, viscous_ff=0.0, coulomb_ff=0.0), OPTIONS)
    f = np.logspace(0, 3, 20)
    assert np.allclose(pd.response(pd.L, f), pid.response(pid.L, f), rtol=1e-9)  # the same PD law
    assert pd.info["kp"] == 16000.0 and margins(pd)["closed_loop_stable"]


def test_a_controller_without_a_linear_part_says_so():
    @dataclass(frozen=True)
    class Bang(Controller):
        name: str = "bang"

    with pytest.raises(NoLinearPart, match=r"'bang' \(Bang\) is invalid for the loop analysis: it has no linear part"):
        loop_model(STAGE, Bang(), OPTIONS)


SLOPE = Layout("DamperParams", "c")


@dataclass(frozen=True)
class Damper(ForceLaw):
    """F = c v: a plugin's viscous law."""

    c: float = field(default=5.0, metadata=spec("N/(m/s)", ge=0.0, force=True))
    layout = SLOPE

    @staticmethod
    def law(x, v, p):
        return p[0] * v


@dataclass(frozen=True)
class Opaque(Damper):
    """A law that says it has no slope."""

    def slope(self, velocity):
        return None


def test_a_force_law_enters_the_linear_plant_by_the_slope_of_its_law():
    base = Plant(Motor(mass=1.0))
    assert friction_slope(Plant(Motor(mass=1.0), (Damper(c=5.0),)), 0.05) == pytest.approx(5.0, rel=1e-9)
    assert friction_slope(Plant(Motor(mass=1.0), (Damper(c=5.0), Friction(fc=1.0, b=2.0))), 0.0) == \
        pytest.approx(7.0, rel=1e-9)
    assert friction_slope(base, 0.05) == 0.0 and forces_left_out(base, 0.05) == []


def test_a_force_term_without_a_slope_is_named_as_left_out():
    stage = Stage(Plant(Motor(mass=1.0), (Friction(fc=1.0), Opaque())), Encoder(1e-7))
    info = loop_model(stage, PD(kp=1e5, kd=1e3), OPTIONS).info["plant"]
    assert info["forces_left_out"] == ["forces[1] Opaque"]
    assert "forces_left_out" not in loop_model(STAGE, PD(), OPTIONS).info["plant"]


def test_no_isinstance_on_a_controller_or_force_class_in_the_analysis():
    """The analysis asks the components (linear_model, slope, position_harmonics): it knows no class of
    the control or plant rooms by name."""
    for f in sorted((ROOT / "src" / "linmotor" / "analysis").glob("*.py")):
        tree = ast.parse(f.read_text())
        imported = {a.asname or a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
                    and n.module.lstrip(".").split(".")[0] in ("control", "plant") for a in n.names}
        for n in ast.walk(tree):
            if isinstance(n, ast.Call) and getattr(n.func, "id", None) == "isinstance":
                names = {x.id for x in ast.walk(n.args[1]) if isinstance(x, ast.Name)}
                assert not names & (imported - {"Stage", "LinearPart"}), f"{f.name}: isinstance on {names}"


def test_the_controller_example_of_the_architecture_page_is_analysed(tmp_path, monkeypatch):
    import importlib
    import re

    text = (ROOT / "docs" / "architecture.md").read_text()
    section = text[text.index("## How to add a controller"):]
    (tmp_path / "pdv_doc_example.py").write_text(re.search(r"```python\n(.*?)```", section, re.S).group(1))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_PRESETS", dict(registry.presets()))  # the example's preset: this test's only
    mod = importlib.import_module("pdv_doc_example")
    model = loop_model(STAGE, mod.PDV(), OPTIONS)
    assert margins(model)["closed_loop_stable"] and model.info["kv"] == 0.2
    with pytest.raises(ValueError, match=r"^kp = -1.0 is invalid: accepted is a finite number >= 0$"):
        mod.PDV(kp=-1.0)
