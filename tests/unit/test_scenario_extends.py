"""Scenario inheritance: ``extends = "BASE"`` deep-merges a file over a built-in scenario or another
file, before validation; the built-in variants are written that way."""

from __future__ import annotations

import json
import tomllib

import pytest

from linmotor import scenarios, sweeps
from linmotor.scenarios import ScenarioError, builtin_names, load, load_config
from linmotor.scenarios.builtin import builtin_dir, description
from linmotor.scenarios.extends import MAX_EXTENDS, resolved

from helpers import ROOT, cli, write
from stages import BASE


# ---- the built-in variants ---------------------------------------------------------------------

def test_the_variants_are_the_documented_differences():
    set1, set2 = load_config("dcarc-case1-set1")[0], load_config("dcarc-case1-set2")[0]
    assert set1.plant.motor.payload == 0.0 and set2.plant.motor.payload == 5.0
    d1, d2 = set1.model_dump(), set2.model_dump()
    d1["plant"]["motor"].pop("payload"), d2["plant"]["motor"].pop("payload")
    for d in (d1, d2):
        d.pop("name"), d.pop("description")
    assert d1 == d2


@pytest.mark.parametrize("name", builtin_names())
def test_each_builtin_names_and_describes_itself(name):
    """`linmotor list` reads each file's own description; a variant must not inherit its base's."""
    raw = tomllib.loads((builtin_dir() / f"{name}.toml").read_text(encoding="utf-8"))
    assert raw["name"] == name == load_config(name)[0].name
    assert description(name) == raw["description"] == load_config(name)[0].description != ""


def test_show_validate_run_round_trip_of_a_variant(tmp_path):
    rc, text, err = cli("show", "dcarc-case1-set2")
    assert rc == 0, err
    data = tomllib.loads(text)
    assert "extends" not in data and data["plant"]["motor"]["payload"] == 5.0
    f = write(tmp_path / "shown.toml", text)
    rc, out, err = cli("validate", f)
    assert rc == 0 and "OK" in out, err
    a = json.loads(cli("run", "dcarc-case1-set2", "-c", "DCARC1", "--duration", "0.3", "--json", "-")[1])
    b = json.loads(cli("run", f, "-c", "DCARC1", "--duration", "0.3", "--json", "-")[1])
    assert [r["controller"] for r in a] == [r["controller"] for r in b] == ["DCARC1"]
    for k in ("e_max_um", "e_rms_um", "u_rms", "u_peak"):
        assert a[0][k] == b[0][k], k


# ---- merging -----------------------------------------------------------------------------------



def test_tables_merge_key_by_key_lists_and_scalars_replace(tmp_path):
    write(tmp_path / "base.toml", BASE)
    f = write(tmp_path / "sub" / "mine.toml", """
extends = "../base.toml"
name = "mine"
duration = 2.0
[plant]
motor = { payload = 3.0 }
forces = [{ type = "friction", fc = 0.2 }]
[encoder]
noise_std = 1e-8
[[controllers]]
name = "ARC"
""")
    cfg, source = load_config(str(f))
    assert source == str(f)
    assert cfg.name == "mine" and cfg.description == "a base" and cfg.duration == 2.0
    m = cfg.plant.motor
    assert (m.mass, m.viscous, m.kf, m.payload) == (0.1, 0.2, 69.0, 3.0)  # an inline table merges too
    assert len(cfg.plant.forces) == 1 and cfg.plant.forces[0].fc == 0.2    # a list replaces
    assert cfg.plant.external.bias == 0.02 and cfg.plant.units == "V"
    assert cfg.encoder.resolution == 0.5e-6 and cfg.encoder.noise_std == 1e-8
    assert [c.name for c in cfg.controllers] == ["ARC"]
    assert cfg.reference.amplitude == 0.1


def test_a_chain_and_a_builtin_base(tmp_path):
    write(tmp_path / "a.toml", 'extends = "dcarc-case1-set2"\nname = "a"\n[plant.motor]\nviscous = 0.3\n')
    write(tmp_path / "b.toml", 'extends = "a.toml"\nname = "b"\n[encoder]\nresolution = 1e-6\n')
    cfg, _ = load_config(str(tmp_path / "b.toml"))
    assert cfg.name == "b" and cfg.paper == "dcarc" and cfg.duration == 10.1
    assert (cfg.plant.motor.payload, cfg.plant.motor.viscous, cfg.encoder.resolution) == (5.0, 0.3, 1e-6)


def test_a_base_need_not_be_valid_on_its_own(tmp_path):
    """A base may be a fragment (here: a plant without name, duration or controllers); only the merged
    scenario is validated."""
    write(tmp_path / "gantry.toml", '[plant]\nunits = "V"\nmotor = { mass = 0.1, kf = 69.0 }\n')
    base = tomllib.loads(BASE)
    base.pop("plant")
    import tomli_w

    f = write(tmp_path / "run.toml", 'extends = "gantry.toml"\n' + tomli_w.dumps(base))
    cfg, _ = load_config(str(f))
    assert cfg.plant.motor.mass == 0.1 and cfg.plant.forces == []
    with pytest.raises(ScenarioError, match="required key is missing"):
        load_config(str(tmp_path / "gantry.toml"))


def test_set_applies_after_the_merge(tmp_path):
    cfg, source = load_config("dcarc-case1-set2", {"plant.motor.payload": "3", "controllers[PID].params.kp": 1e4})
    assert cfg.plant.motor.payload == 3 and cfg.plant.motor.mass == 0.1
    assert cfg.controllers[0].params["kp"] == 1e4 and source == "dcarc-case1-set2 (built-in) with --set"
    with pytest.raises(ScenarioError, match=r"--set extends: extends does not exist"):
        load_config("dcarc-case1-set2", {"extends": "x"})


def test_load_builds_the_merged_scenario():
    sc = load("dcarc-case1-set2")
    assert sc.name == "dcarc-case1-set2" and sc.stage.plant.motor.payload == 5.0
    assert sc.stage.plant.motor.mass == load("dcarc-case1-set1").stage.plant.motor.mass


def test_stdin_extends_relative_to_the_current_directory(tmp_path):
    write(tmp_path / "base.toml", BASE)
    rc, out, err = cli("validate", "-", stdin='extends = "base.toml"\nname = "piped"\n', cwd=tmp_path)
    assert rc == 0 and "scenario 'piped'" in out, err


# ---- errors name the file and the key ----------------------------------------------------------

def test_an_unknown_builtin_base(tmp_path):
    f = write(tmp_path / "x.toml", 'extends = "dcarc-case9"\nname = "x"\n')
    with pytest.raises(ScenarioError) as e:
        load_config(str(f))
    msg = str(e.value)
    assert msg.startswith(f"{f}: extends = 'dcarc-case9' is invalid: accepted is a built-in scenario (")
    assert "dcarc-case1-set1" in msg and "file path relative to this file" in msg


def test_a_missing_base_file(tmp_path):
    f = write(tmp_path / "x.toml", 'extends = "nothere.toml"\nname = "x"\n')
    with pytest.raises(ScenarioError, match=r"x\.toml: extends = 'nothere\.toml' is invalid: .*nothere\.toml"):
        load_config(str(f))


@pytest.mark.parametrize("value", ["3", "[\"a.toml\"]", '""', "{ a = 1 }"])
def test_extends_must_be_a_name(tmp_path, value):
    f = write(tmp_path / "x.toml", f'extends = {value}\nname = "x"\n')
    with pytest.raises(ScenarioError, match=r"x\.toml: extends = .* is invalid: accepted is the name of a built-in"):
        load_config(str(f))


def test_a_cycle(tmp_path):
    write(tmp_path / "a.toml", 'extends = "b.toml"\nname = "a"\n')
    write(tmp_path / "b.toml", 'extends = "./a.toml"\nname = "b"\n')
    with pytest.raises(ScenarioError) as e:
        load_config(str(tmp_path / "a.toml"))
    msg = str(e.value)
    assert msg.startswith(f"{tmp_path / 'b.toml'}: extends = './a.toml' is invalid: it makes a cycle (")
    assert f"{tmp_path / 'a.toml'} -> {tmp_path / 'b.toml'} -> " in msg
    write(tmp_path / "self.toml", 'extends = "self.toml"\n')
    with pytest.raises(ScenarioError, match="cycle"):
        load_config(str(tmp_path / "self.toml"))


def test_too_long_a_chain(tmp_path):
    write(tmp_path / "s0.toml", BASE)
    for i in range(1, MAX_EXTENDS + 2):
        write(tmp_path / f"s{i}.toml", f'extends = "s{i - 1}.toml"\nname = "s{i}"\n')
    assert load_config(str(tmp_path / f"s{MAX_EXTENDS}.toml"))[0].name == f"s{MAX_EXTENDS}"  # 8 links: fine
    with pytest.raises(ScenarioError, match=rf"s1\.toml: extends = 's0\.toml' is invalid: the chain .* is longer "
                                            rf"than {MAX_EXTENDS} files"):
        load_config(str(tmp_path / f"s{MAX_EXTENDS + 1}.toml"))


def test_a_bad_key_names_the_base_that_set_it(tmp_path):
    write(tmp_path / "base.toml", BASE.replace("substeps = 10", "substepz = 10"))
    f = write(tmp_path / "mine.toml", 'extends = "base.toml"\nname = "mine"\n[sim]\nTs = "fast"\n')
    with pytest.raises(ScenarioError) as e:
        load_config(str(f))
    msg = str(e.value)
    # a misspelt key is named first (it may be why another key looks wrong), then the count of the others
    assert msg.startswith(f"{f}: sim.substepz (set in {tmp_path / 'base.toml'}, which {f} extends): unknown key")
    assert "(and 1 more: sim.Ts)" in msg
    write(tmp_path / "mine.toml", 'extends = "base.toml"\nname = "mine"\n')
    with pytest.raises(ScenarioError) as e:
        load_config(str(f))
    assert str(e.value).startswith(f"{f}: sim.substepz (set in {tmp_path / 'base.toml'}, which {f} extends): "
                                   "unknown key")


def test_a_base_that_is_not_toml(tmp_path):
    write(tmp_path / "base.toml", "name = \n")
    f = write(tmp_path / "mine.toml", 'extends = "base.toml"\n')
    with pytest.raises(ScenarioError, match=r"base\.toml: not valid TOML"):
        load_config(str(f))


def test_the_command_says_it_in_one_line(tmp_path):
    f = write(tmp_path / "x.toml", 'extends = "nope"\nname = "x"\n')
    rc, out, err = cli("validate", f)
    assert rc == 2 and err.count("\n") == 1 and "extends = 'nope' is invalid" in err and "Traceback" not in err


# ---- a sweep ships a self-contained base ---------------------------------------------------------

def test_resolved_text_is_self_contained(tmp_path):
    assert resolved("dcarc-case1-set1").text == (builtin_dir() / "dcarc-case1-set1.toml").read_text(encoding="utf-8")
    write(tmp_path / "lab" / "base.toml", BASE)
    f = write(tmp_path / "lab" / "mine.toml", 'extends = "base.toml"\nname = "mine"\n[plant.motor]\npayload = 2.0\n')
    text = sweeps.scenario_text(str(f))
    assert "extends" not in tomllib.loads(text)
    elsewhere = write(tmp_path / "elsewhere" / "base.toml", text)  # e.g. a worker's temporary file
    assert load_config(str(elsewhere))[0] == load_config(str(f))[0]
    assert load_config(str(write(tmp_path / "b2.toml", sweeps.scenario_text("dcarc-case1-set2"))))[0] == \
        load_config("dcarc-case1-set2")[0]


def test_a_sweep_over_a_file_that_extends(tmp_path):
    write(tmp_path / "base.toml", BASE)
    write(tmp_path / "mine.toml", 'extends = "base.toml"\nname = "mine"\nduration = 0.05\n')
    sw = sweeps.load_text('base = "mine.toml"\ncontrollers = ["PID"]\n[[vary]]\npath = "plant.motor.payload"\n'
                          'values = [0.0, 2.0]\n', "s.toml", sweep_dir=tmp_path)
    assert [c.params["plant.motor.payload"] for c in sw.cases] == [0.0, 2.0]
    assert "extends" not in tomllib.loads(sw.base_text) and sw.cases[0].scenario == "mine"
    assert scenarios.load(str(write(tmp_path / "w" / "base.toml", sw.base_text))).config == \
        load_config(str(tmp_path / "mine.toml"))[0]


# ---- the documented examples -------------------------------------------------------------------

def _doc_blocks():
    text = (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8")
    section = text.split("## `extends`")[1].split("\n## ")[0]
    return [b.split("```")[0] for b in section.split("```toml\n")[1:]]


def test_the_documented_extends_examples(tmp_path):
    set2, heavier = _doc_blocks()
    assert tomllib.loads(set2) == tomllib.loads((builtin_dir() / "dcarc-case1-set2.toml").read_text(encoding="utf-8"))
    assert load_config(str(write(tmp_path / "set2.toml", set2)))[0] == load_config("dcarc-case1-set2")[0]
    sc = load(str(write(tmp_path / "heavier.toml", heavier)))
    assert sc.stage.plant.motor.payload == 2.0 and sc.stage.plant.motor.mass == 0.1 * 69.0
    assert [type(f).__name__ for f in sc.stage.plant.forces] == ["Friction"]
    assert [c.name for c in sc.controllers] == ["PID"] and sc.duration == 4.0
    assert sc.config.reference == load_config("dcarc-case1-set1")[0].reference


# ---- a table of another type, params.name ---------------------------------------------------------

P2P = '\n[reference]\ntype = "point_to_point"\ndistance = 0.05\nv_max = 0.2\na_max = 2.0\n'


@pytest.mark.parametrize("form", ["table", "inline"])
def test_a_table_of_another_type_replaces_the_base_s(tmp_path, form):
    write(tmp_path / "base.toml", BASE)
    ref = P2P if form == "table" else \
        '\nreference = { type = "point_to_point", distance = 0.05, v_max = 0.2, a_max = 2.0 }\n'
    f = write(tmp_path / "mine.toml", 'extends = "base.toml"\nname = "mine"\n' + ref)
    cfg = load_config(str(f))[0]
    mine = load_config(str(write(tmp_path / "whole.toml", BASE.split("[reference]")[0] + P2P
                                 + "[[controllers]]\nname = \"PID\"\n[[controllers]]\nname = \"DCARC1\"\n")))[0]
    assert cfg.reference == mine.reference and cfg.reference.type == "point_to_point"
    assert not hasattr(cfg.reference, "amplitude")  # none of the sinusoid's keys stay
    # a table of the same type (or without a type) still merges key by key
    f = write(tmp_path / "same.toml", 'extends = "base.toml"\nname = "same"\n[reference]\ntype = "sinusoid"\n'
              'omega = 7.0\n')
    r = load_config(str(f))[0].reference
    assert (r.type, r.amplitude, r.omega) == ("sinusoid", 0.1, 7.0)
    f = write(tmp_path / "untyped.toml", 'extends = "base.toml"\nname = "u"\n[reference]\nomega = 7.0\n')
    assert load_config(str(f))[0].reference == r


def test_a_bad_key_the_base_set_in_a_table_the_file_also_sets_names_the_base(tmp_path):
    write(tmp_path / "base.toml", BASE.replace("omega = 5.0", "omegaa = 5.0"))
    f = write(tmp_path / "mine.toml", 'extends = "base.toml"\nname = "mine"\n[reference]\namplitude = 0.2\n')
    with pytest.raises(ScenarioError) as e:
        load_config(str(f))
    # the misspelt key is named before the key its typo leaves missing
    assert str(e.value).startswith(f"{f}: reference.omegaa (set in {tmp_path / 'base.toml'}, which {f} extends): "
                                   "unknown key")
    assert "(and 1 more: reference.omega)" in str(e.value)
    f = write(tmp_path / "mine.toml", 'extends = "base.toml"\nname = "mine"\n[reference]\namplitude = 0.2\n'
              'omega = 5.0\n')
    with pytest.raises(ScenarioError) as e:
        load_config(str(f))
    assert str(e.value).startswith(f"{f}: reference.omegaa (set in {tmp_path / 'base.toml'}, which {f} extends): "
                                   "unknown key")
    # the file's own key in a table of another type: no note
    f = write(tmp_path / "mine.toml", 'extends = "base.toml"\nname = "mine"\n' + P2P + "amplitude = 0.1\n")
    with pytest.raises(ScenarioError) as e:
        load_config(str(f))
    assert str(e.value).startswith(f"{f}: reference.amplitude: unknown key")


def test_a_controller_is_not_renamed_through_params(tmp_path):
    f = write(tmp_path / "dup.toml", 'extends = "demo"\nname = "dup"\n[[controllers]]\nname = "A"\npreset = "PID"\n'
              '[[controllers]]\nname = "B"\npreset = "PID"\nparams = { name = "A" }\n')
    with pytest.raises(ScenarioError) as e:
        load_config(str(f))
    assert str(e.value) == (f"{f}: controllers[1].params.name: 'A' is invalid: the entry's name ('B') names the "
                            "controller; accepted is the preset's parameters without name (set the entry's name "
                            "instead)")
    with pytest.raises(ScenarioError, match=r"controllers\[0\]\.params\.name: 'X' is invalid"):
        load_config("demo", {"controllers[0].params.name": "X"})
    rc, out, err = cli("validate", f)
    assert rc == 2 and err.count("\n") == 1 and "controllers[1].params.name" in err


def test_a_preset_s_accepted_parameters_leave_out_name():
    with pytest.raises(ScenarioError) as e:
        load("demo", {"controllers[0].params.kpp": 1.0})
    assert "accepted are kp, kd, ki" in str(e.value) and "name" not in str(e.value).split("accepted are")[1]
