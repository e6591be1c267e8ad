"""Controllers declare their parameters with spec() like the world side: the scenario's params are
typed by those declarations and docs/controllers.md's tables are generated from them."""

from __future__ import annotations

import dataclasses

import pytest

from helpers import ROOT
from linmotor.control import registry
from linmotor.control.parameters import rewrite, tables
from linmotor.scenarios import ScenarioError, load


def test_the_committed_tables_are_the_generated_ones():
    text = (ROOT / "docs" / "controllers.md").read_text()
    assert rewrite(text) == text, "run: python -m linmotor.control.parameters docs/controllers.md"


def test_every_parameter_of_a_built_in_controller_is_declared_with_a_description():
    for name, p in registry.presets().items():
        if p.cls is None or not p.cls.__module__.startswith("linmotor."):
            continue
        assert p.parameters(), name
        for f in p.parameters():
            s = f.metadata.get("linmotor")
            assert s is not None and s.doc, f"{p.cls.__name__}.{f.name} has no spec(doc=...)"


def test_the_tables_give_each_preset_its_own_defaults():
    text = tables()
    row = next(line for line in text.splitlines() if line.startswith("| `KI` |"))
    assert row.split(" | ")[4:6] == ["0", "36000"]  # DOB, PI-DOB
    assert "| `kp` | V/m | >= 0 | yes | 16000 |" in text


@pytest.mark.parametrize("key, value, expect", [
    ("kp", "'abc'", "controllers[0].params.kp: Input should be a valid number; got 'abc'"),
    ("friction_on_desired", "1", "controllers[0].params.friction_on_desired: Input should be a valid boolean; got 1"),
    ("kq", "1.0", "controllers[0].params.kq: parameter 'kq' is invalid for PID: accepted are kp, kd, ki, mass_ff"),
    ("kp", "-1.0", "controllers[0] (PID): kp = -1.0 is invalid: accepted is a finite number >= 0"),
])
def test_a_bad_parameter_names_its_key_the_value_and_what_is_accepted(key, value, expect):
    with pytest.raises(ScenarioError) as e:
        load("demo", {f"controllers[0].params.{key}": value})
    assert expect in str(e.value) and str(e.value).startswith("demo (built-in) with --set: ")


def test_a_preset_of_a_class_without_specs_is_typed_by_its_annotations_or_not_at_all(tmp_path, monkeypatch):
    monkeypatch.setattr(registry, "_PRESETS", dict(registry.presets()))  # the plugin's presets: this test's only
    (tmp_path / "plain_law.py").write_text(
        "from dataclasses import dataclass\n"
        "from linmotor.control.pid import PIDFF\n"
        "from linmotor.control.registry import preset, register\n"
        "@dataclass(frozen=True)\n"
        "class Plain(PIDFF):\n"
        "    extra: object = None\n"
        "preset('PLAIN', Plain, 'a PID with a field of its own', kp=1.0, kd=1.0)\n"
        "register('FACTORY', lambda **kw: PIDFF(**{'kp': 1.0, 'kd': 1.0, **kw}), 'a factory')\n")
    body = ('plugins = ["plain_law"]\nname = "p"\nduration = 0.1\n[plant]\nmotor = { mass = 1.0 }\n'
            '[reference]\ntype = "sinusoid"\namplitude = 0.01\nomega = 5.0\n'
            '[[controllers]]\nname = "A"\npreset = "PLAIN"\nparams = { extra = "anything", kd = 2.0 }\n'
            '[[controllers]]\nname = "B"\npreset = "FACTORY"\nparams = { kp = 3.0 }\n')
    (tmp_path / "s.toml").write_text(body)
    s = load(str(tmp_path / "s.toml"))
    assert s.controller("A").extra == "anything" and s.controller("B").kp == 3.0
    (tmp_path / "s.toml").write_text(body.replace("kd = 2.0", "kd = 'x'"))
    with pytest.raises(ScenarioError, match=r"controllers\[0\]\.params\.kd: Input should be a valid number"):
        load(str(tmp_path / "s.toml"))
    (tmp_path / "s.toml").write_text(body.replace("kp = 3.0", "kp = 'x'"))
    with pytest.raises(ScenarioError, match=r"controllers\[1\] \(B\): kp = 'x' is invalid"):
        load(str(tmp_path / "s.toml"))


def test_a_library_user_gets_the_message_of_the_scenario_file():
    from linmotor.control.pid import PIDFF

    with pytest.raises(ValueError, match=r"^kp = -1.0 is invalid: accepted is a finite number >= 0$"):
        PIDFF(kp=-1.0, kd=1.0)
    assert dataclasses.asdict(PIDFF(kp=1, kd=2))["kp"] == 1
