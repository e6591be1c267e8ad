"""Scenario files: schema, loader, --set overrides and every bad input a new user might try."""

from __future__ import annotations

import tomllib

import pytest

from linmotor import scenarios
from linmotor.scenarios import ScenarioError, builtin_names, load, load_config, to_toml

DEMO = (scenarios.builtin.builtin_dir() / "demo.toml").read_text(encoding="utf-8")


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def error_of(spec, overrides=None) -> str:
    with pytest.raises(ScenarioError) as exc:
        load(str(spec), overrides)
    msg = str(exc.value)
    assert "\n" not in msg, msg  # one line
    assert isinstance(exc.value, ValueError)
    return msg


# ---- the built-in scenarios -----------------------------------------------------------------

def test_builtin_names_include_demo_and_are_sorted():
    names = builtin_names()
    assert "demo" in names
    assert names == sorted(names)


@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_loads_and_round_trips_through_to_toml(tmp_path, name):
    s = load(name)
    assert s.name and s.controllers and s.duration > 0
    text = to_toml(s.config)
    tomllib.loads(text)  # valid TOML
    p = write(tmp_path, text)
    cfg, _ = load_config(str(p))
    # show -> file -> load gives the same scenario: the same configuration but for the
    # controllers, whose every parameter show writes out, and the same controllers
    assert cfg.model_dump(exclude={"controllers"}) == s.config.model_dump(exclude={"controllers"})
    assert load(str(p)).controllers == s.controllers


def test_paper_scenarios_ship_under_their_issue_names():
    names = set(builtin_names())
    expected = {"dcarc-case1-set1", "dcarc-case1-set2", "dcarc-case2", "dcarc-case2-payload",
                "padob-case1", "padob-case2"} | {
        f"dcarc-case3-{v}{p}" for v in ("v0.02", "v0.002", "v0.0002") for p in ("", "-payload")}
    assert expected <= names, sorted(expected - names)


def test_file_and_builtin_give_the_same_scenario(tmp_path):
    assert load_config(str(write(tmp_path, DEMO)))[0] == load_config("demo")[0]


# ---- --set overrides ------------------------------------------------------------------------

def test_set_values_are_parsed_as_toml():
    s = load("demo", {"sim.Ts": "1e-4", "plant.motor.payload": "2", "duration": "0.5",
                      "reference.amplitude": "0.1", "encoder.seed": "3"})
    assert s.options.Ts == 1e-4
    assert s.config.plant.motor.payload == 2.0
    assert s.duration == 0.5 and s.config.encoder.seed == 3


def test_set_list_entries_by_index_and_by_name_and_controller_params():
    s = load("demo", {"controllers[0].params.kp": "20000", "plant.forces[1].fc": "0.2"})
    assert s.config.controllers[0].params == {"kp": 20000}
    assert s.config.plant.forces[1].fc == 0.2
    assert s.controllers[0].kp == 20000
    s = load("demo", {"controllers[PID].params.kd": "60"})
    assert s.controllers[0].kd == 60


def test_set_does_not_change_the_file(tmp_path):
    p = write(tmp_path, DEMO)
    load(str(p), {"sim.Ts": "1e-4"})
    assert p.read_text(encoding="utf-8") == DEMO


@pytest.mark.parametrize("path, expect", [
    ("sim.Tss", "sim.Tss does not exist"),
    ("nosuch", "nosuch does not exist"),
    ("plant.motor.mass.x", "does not exist"),
    ("controllers[5].name", "controllers[5] does not exist"),
    ("controllers[LQR].params.kp", "controllers[LQR] does not exist"),
    ("plant.forces[x].fc", "does not exist"),
])
def test_set_on_a_path_that_does_not_exist(path, expect):
    msg = error_of("demo", {path: "1"})
    assert expect in msg and f"--set {path}" in msg


def test_set_with_a_wrong_type_or_range_names_the_path():
    msg = error_of("demo", {"sim.substeps": "ten"})
    assert "sim.substeps" in msg and "'ten'" in msg and "with --set" in msg
    msg = error_of("demo", {"sim.Ts": "-1"})
    assert "Ts" in msg and "-1" in msg and "accepted" in msg


def test_set_an_unknown_controller_parameter():
    msg = error_of("demo", {"controllers[0].params.kpp": "1"})
    assert "kpp" in msg and "controllers[0]" in msg


def test_set_a_key_of_an_optional_table_the_scenario_leaves_out():
    """plant.flexible and plant.amplifier are made by their keys (the others at their defaults), in any
    order, so that a sweep may vary them on a scenario without them."""
    s = load("demo", {"plant.flexible.damping": 0.03, "plant.flexible.frequency": 500.0,
                      "plant.amplifier.bandwidth": 2000.0})
    f = s.config.plant.flexible
    assert (f.frequency, f.damping) == (500.0, 0.03) and s.config.plant.amplifier.bandwidth == 2000.0
    assert load("demo").config.plant.flexible is None
    msg = error_of("demo", {"plant.flexible.damping": "0.03"})
    assert "plant.flexible.frequency" in msg and "missing" in msg
    msg = error_of("demo", {"plant.flexible.frequency": "500", "plant.flexible.freq": "1"})
    assert "plant.flexible.freq" in msg


# ---- bad files --------------------------------------------------------------------------------

def test_missing_file(tmp_path):
    msg = error_of(tmp_path / "nope.toml")
    assert "nope.toml" in msg and "no such file" in msg


def test_a_directory(tmp_path):
    msg = error_of(str(tmp_path) + "/")
    assert "directory" in msg


def test_not_toml(tmp_path):
    p = write(tmp_path, "this is not toml = = [\n")
    msg = error_of(p)
    assert str(p) in msg and "not valid TOML" in msg


def test_binary_file_is_not_toml(tmp_path):
    p = tmp_path / "b.toml"
    p.write_bytes(bytes(range(256)))
    assert "is not UTF-8 text" in error_of(p)


@pytest.mark.parametrize("old, new, path", [
    ("duration = 2.0", "duration = 2.0\ndurration = 3.0", "durration"),
    ("substeps = 10", "substeps = 10\nsubstep = 3", "sim.substep"),
    ("mass = 0.1,", "mas = 0.1, mass = 0.1,", "plant.motor.mas"),
    ('{ type = "friction", fc = 0.1 }', '{ type = "friction", fc = 0.1, fv = 1 }', "plant.forces[1].fv"),
    ('name = "PID"', 'name = "PID"\nparms = {}', "controllers[0].parms"),
])
def test_unknown_key_is_an_error(tmp_path, old, new, path):
    p = write(tmp_path, DEMO.replace(old, new, 1))
    msg = error_of(p)
    assert str(p) in msg and path in msg and "unknown key" in msg


@pytest.mark.parametrize("old, new, path, value", [
    ("substeps = 10", 'substeps = "10"', "sim.substeps", "'10'"),
    ("substeps = 10", "substeps = 10.5", "sim.substeps", "10.5"),
    ("duration = 2.0", 'duration = "2 s"', "duration", "'2 s'"),
    ("amplitude = 0.15", "amplitude = true", "reference.amplitude", "True"),
    ("u_max = 10.0", "u_max = [10.0]", "actuator.u_max", "[10.0]"),
    ('type = "sinusoid"', 'type = "sine"', "reference", "'sine'"),
])
def test_wrong_type_is_an_error(tmp_path, old, new, path, value):
    p = write(tmp_path, DEMO.replace(old, new, 1))
    msg = error_of(p)
    assert str(p) in msg and path in msg and value in msg


def test_missing_required_key(tmp_path):
    p = write(tmp_path, DEMO.replace("duration = 2.0\n", "", 1))
    msg = error_of(p)
    assert "duration" in msg and "missing" in msg


@pytest.mark.parametrize("old, new, where, value", [
    ("Ts = 2e-4", "Ts = -2e-4", "sim", "-0.0002"),
    ("substeps = 10", "substeps = 0", "sim", "0"),
    ("mass = 0.1,", "mass = 0.0,", "plant.motor", "0.0"),
    ("kf = 69.0", "kf = -69.0", "plant.motor.kf", "-69.0"),
    ("resolution = 0.5e-6", "resolution = -1.0", "encoder", "-1.0"),
    ("duration = 2.0", "duration = -1.0", "duration", "-1.0"),
    ("u_max = 10.0", "u_max = -1.0", "actuator", "-1.0"),
])
def test_out_of_range_value_is_an_error(tmp_path, old, new, where, value):
    p = write(tmp_path, DEMO.replace(old, new, 1))
    msg = error_of(p)
    assert str(p) in msg and where in msg and value in msg and "accepted" in msg


def test_window_outside_the_run(tmp_path):
    p = write(tmp_path, DEMO + '\n[[windows]]\nname = "w"\nt0 = 1.0\nt1 = 5.0\n')
    msg = error_of(p)
    assert "windows[0]" in msg and "accepted" in msg


def test_unknown_scenario_name():
    msg = error_of("no-such-scenario")
    assert "no-such-scenario" in msg and "demo" in msg and "accepted" in msg


def test_unknown_controller_preset(tmp_path):
    p = write(tmp_path, DEMO.replace('name = "PID"', 'name = "PIDX"', 1))
    msg = error_of(p)
    assert "PIDX" in msg and "PID" in msg and "accepted" in msg


def test_duplicate_controller_name(tmp_path):
    p = write(tmp_path, DEMO + '\n[[controllers]]\nname = "PID"\n')
    assert "appears twice" in error_of(p)


def test_unknown_controller_in_a_scenario():
    s = load("demo")
    with pytest.raises(ScenarioError, match="accepted is one of PID"):
        s.controller("DCARC9")


# ---- the documented examples stay valid ---------------------------------------------------------

from helpers import ROOT


@pytest.mark.parametrize("doc", ["docs/scenarios.md", "README.md"])
def test_toml_examples_in_the_docs_are_valid_scenarios(tmp_path, doc):
    import re

    path = ROOT / doc
    blocks = re.findall(r"```toml\n(.*?)```", path.read_text(encoding="utf-8"), flags=re.S)
    assert blocks, f"no TOML example in {doc}"
    for i, text in enumerate(blocks):
        s = load(str(write(tmp_path, text, f"example{i}.toml")))
        assert s.controllers and s.config.plant.motor.payload > 0


def test_unknown_controller_parameter_names_the_accepted_ones():
    with pytest.raises(ScenarioError, match=r"parameter 'kpp' is invalid for PID: accepted are kp, kd, ki"):
        load("demo", {"controllers[0].params.kpp": "1"})
