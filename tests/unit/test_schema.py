"""The scenario schema and builders derived from the registered components (linmotor.components)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from linmotor import components as C
from linmotor.plant import CoggingHarmonics, CoggingTable, ExternalForce, Friction, LuGre, SineStep
from linmotor.scenarios import ScenarioError, load
from linmotor.scenarios import schema as S

BASE = '''
name = "schema"
duration = 0.1
[plant]
units = "{units}"
motor = {{ mass = 0.1, kf = 69.0 }}
forces = [{forces}]
{extra}
[reference]
type = "sinusoid"
amplitude = 0.01
omega = 5.0
[[controllers]]
name = "PID"
'''


def scenario(tmp_path, units="V", forces="", extra=""):
    f = tmp_path / "s.toml"
    f.write_text(BASE.format(units=units, forces=forces, extra=extra))
    return f


def error_of(f) -> str:
    with pytest.raises(ScenarioError) as exc:
        load(str(f))
    return str(exc.value)


def test_forces_are_scaled_by_kf_in_volts_and_nothing_else(tmp_path):
    forces = ('{ type = "friction", fc = 0.1, fs = 0.05, vs = 0.2, b = 0.3, dv = 2e-5, tau_stick = 3e-4 }, '
              '{ type = "lugre", sigma0 = 1e5, sigma1 = 300.0, sigma2 = 0.4, fc = 0.1, fs = 0.02, vs = 0.03 }, '
              '{ type = "cogging_harmonics", pitch = 0.05, amplitudes = [0.02, 0.01], phases = [0.3, 1.0] }, '
              '{ type = "cogging_table", positions = [0.0, 0.01, 0.02, 0.03], forces = [0.0, 0.1, -0.1, 0.0] }')
    extra = ("[plant.external]\nbias = 0.1\namplitude = 0.2\nfrequency = 3.0\nphase = 0.4\nstep = 0.5\n"
             "step_time = 0.05")
    k = 69.0
    plant = load(str(scenario(tmp_path, "V", forces, extra))).stage.plant
    assert plant.forces == (
        Friction(fc=0.1 * k, fs=0.05 * k, vs=0.2, b=0.3 * k, dv=2e-5, tau_stick=3e-4),
        LuGre(sigma0=1e5 * k, sigma1=300.0 * k, sigma2=0.4 * k, fc=0.1 * k, fs=0.02 * k, vs=0.03),
        CoggingHarmonics(pitch=0.05, amplitudes=(0.02 * k, 0.01 * k), phases=(0.3, 1.0)),
        CoggingTable(positions=(0.0, 0.01, 0.02, 0.03), forces=(0.0, 0.1 * k, -0.1 * k, 0.0)),
    )
    assert plant.external == ExternalForce(bias=0.1 * k)
    assert plant.external.func == SineStep(amplitude=0.2 * k, frequency=3.0, phase=0.4, step=0.5 * k,
                                           step_time=0.05)
    # in newtons the values are taken as written
    plant = load(str(scenario(tmp_path, "N", forces, extra))).stage.plant
    assert plant.forces[0] == Friction(fc=0.1, fs=0.05, vs=0.2, b=0.3, dv=2e-5, tau_stick=3e-4)


def test_a_range_error_quotes_the_file_s_value_and_the_library_s_message(tmp_path):
    with pytest.raises(ValueError) as lib:
        Friction(fc=0.1, vs=-0.5)
    msg = error_of(scenario(tmp_path, "V", '{ type = "friction", fc = 0.1, vs = -0.5 }'))
    assert msg.endswith(f"plant.forces[0] (friction): {lib.value}")
    msg = error_of(scenario(tmp_path, "V", '{ type = "friction", fc = -0.1 }'))
    assert "plant.forces[0] (friction): fc = -0.1 is invalid: accepted is a finite number >= 0" in msg  # not -6.9
    msg = error_of(scenario(tmp_path, "N", extra="[plant.flexible]\nfrequency = 50.0\nload_fraction = 1.0"))
    assert "plant.flexible: load_fraction = 1.0 is invalid: accepted is a finite number in (0, 1)" in msg


@pytest.mark.parametrize("forces, extra, path", [
    ('{ type = "cogging_harmonics", pitch = 0.05, amplitudes = [1.0], harmonics = [1001] }', "",
     "plant.forces[0].harmonics[0]"),
    ('{ type = "cogging_harmonics", pitch = 2000.0, amplitudes = [1.0] }', "", "plant.forces[0].pitch"),
    ('{ type = "friction", fc = nan }', "", "plant.forces[0].fc"),
    ('{ type = "friction", fc = 0.1, model = "viscous" }', "", "plant.forces[0].model"),
    ("", "[sim]\ntravel = 2e6", "sim.travel"),
    ("", "[encoder]\nseed = 1.5", "encoder.seed"),
    ("", "[plant.external]\nstep_time = -1.0", "plant.external.step_time"),
    ("", "[plant.flexible]\nfrequency = 50.0\nsensor = \"middle\"", "plant.flexible.sensor"),
])
def test_the_schema_keeps_its_types_choices_and_bounds(tmp_path, forces, extra, path):
    msg = error_of(scenario(tmp_path, "N", forces, extra))
    assert f": {path}: " in msg, msg


@pytest.mark.parametrize("ref, path", [
    ('type = "sinusoid"\namplitude = 2e3\nomega = 5.0', "reference.amplitude"),
    ('type = "cosine"\namplitude = 0.1\nomega = 2e6', "reference.omega"),
    ('type = "point_to_point"\ndistance = 0.1\nv_max = 2e3\na_max = 1.0', "reference.v_max"),
    ('type = "point_to_point"\ndistance = 0.1\nv_max = 1.0\na_max = 2e6', "reference.a_max"),
    ('type = "point_to_point"\ndistance = 0.1\nv_max = 1.0\na_max = 1.0\nj_max = 2e9', "reference.j_max"),
    ('type = "point_to_point"\ndistance = 0.1\nv_max = 1.0\na_max = 1.0\nrepeats = 100001', "reference.repeats"),
    ('type = "sinusoid"\namplitude = 0.1\nomega = 5.0\ninit_filter = { beta = [1e16, 1.0, 1.0] }',
     "reference.init_filter.beta[0]"),
])
def test_the_reference_bounds_are_kept(tmp_path, ref, path):
    f = tmp_path / "s.toml"
    f.write_text(BASE.format(units="N", forces="", extra="").replace(
        'type = "sinusoid"\namplitude = 0.01\nomega = 5.0', ref))
    assert f": {path}: " in error_of(f)


def test_inf_is_accepted_only_where_a_field_says_so(tmp_path):
    s = load(str(scenario(tmp_path, "N", extra="[actuator]\nu_max = inf")))
    assert s.stage.actuator.u_max == math.inf
    assert ": sim.Ts: " in error_of(scenario(tmp_path, "N", extra="[sim]\nTs = inf"))


def test_every_registered_field_is_a_scenario_key_with_the_class_default():
    m = S.models()
    for tag, e in C.entries("force").items():
        model = m.forces[tag]
        for f, s in C.field_specs(e.cls):
            assert f.name in model.model_fields
            if f.default is not dataclasses.MISSING:
                d = model.model_fields[f.name].default
                assert (list(f.default) if isinstance(f.default, tuple) else f.default) == d
    assert set(S.SimCfg.model_fields) == {"Ts", "substeps", "tolerance", "delay", "travel"}  # not the backend's options


def test_registration_errors():
    with pytest.raises(ValueError, match="accepted is a dataclass"):
        C.register("force", "not_a_dataclass")(type("X", (), {}))

    @dataclasses.dataclass(frozen=True)
    class NotAForce:
        a: float = 1.0

    with pytest.raises(ValueError, match="subclass of linmotor.plant.ForceTerm"):
        C.register("force", "not_a_force")(NotAForce)
    with pytest.raises(ValueError, match="registered twice"):
        C.register("reference", "sinusoid")(NotAForce)
    with pytest.raises(ValueError, match="kind = 'forces' is invalid"):
        C.register("forces", "x")


def test_the_compiled_kernel_raises_on_an_unknown_code():
    from linmotor.plant import Motor, Plant
    from linmotor.plant.kernel import rk4_interval

    cp = Plant(motor=Motor(mass=1.0), forces=(Friction(fc=0.1),)).compile()
    ti = cp.ti.copy()
    ti[0, 0] = 99
    s = np.array([0.0, 0.1])
    with pytest.raises(ValueError, match="unknown force-term code"):
        rk4_interval(s, 0.0, np.zeros(1), 0, 1, 1e-4, ti, cp.pf, np.zeros((5, 2)), np.zeros((1, 3)))


def test_a_force_law_declares_a_layout_and_a_static_law():
    from linmotor.layout import Layout
    from linmotor.plant.forces import ForceLaw

    @dataclasses.dataclass(frozen=True)
    class NoLayout(ForceLaw):
        k: float = 1.0

        @staticmethod
        def law(x, v, p):
            return p[0] * x

    with pytest.raises(ValueError, match="NoLayout.layout = None is invalid"):
        C.register("force", "no_layout")(NoLayout)

    @dataclasses.dataclass(frozen=True)
    class NotStatic(ForceLaw):
        k: float = 1.0
        layout = Layout("NotStaticParams", "k")

        def law(self, x, v, p):
            return p[0] * x

    with pytest.raises(ValueError, match="NotStatic.law is invalid: accepted is a @staticmethod"):
        C.register("force", "not_static")(NotStatic)


@pytest.mark.parametrize("s, value, expect", [
    (C.Spec(gt=0.0), 0.0, "x = 0.0 is invalid: accepted is a finite number > 0"),
    (C.Spec(ge=0.0), -1, "x = -1 is invalid: accepted is a finite number >= 0"),
    (C.Spec(gt=0.0, lt=1.0), 1.0, "x = 1.0 is invalid: accepted is a finite number in (0, 1)"),
    (C.Spec(ge=2.0), 1.0, "x = 1.0 is invalid: accepted is a finite number >= 2"),
    (C.Spec(gt=0.0, inf=True), -1.0, "x = -1.0 is invalid: accepted is a number > 0 (inf included)"),
    (C.Spec(gt=0.0, inf=True), math.nan, "x = nan is invalid: accepted is a finite real number"),
    (C.Spec(integer=True, ge=1, le=8), 9, "x = 9 is invalid: accepted is an integer from 1 to 8"),
    (C.Spec(integer=True, ge=1), 1.5, "x = 1.5 is invalid: accepted is an integer >= 1"),
    (C.Spec(item=int), [1, 2.5], "x = [1, 2.5] is invalid: accepted is a list of integers"),
    (C.Spec(choices=("a", "b")), "c", "x = 'c' is invalid: accepted is one of 'a', 'b'"),
])
def test_one_check_per_spec(s, value, expect):
    with pytest.raises(ValueError) as exc:
        C.check_value("x", value, s)
    assert str(exc.value) == expect


def test_a_spec_check_returns_the_checked_value():
    assert C.check_value("x", math.inf, C.Spec(gt=0.0, inf=True)) == math.inf
    assert C.check_value("x", 3.0, C.Spec(integer=True, ge=1)) == 3
    assert C.check_value("x", [1.0, 2.0], C.Spec(item=int)) == (1, 2)
