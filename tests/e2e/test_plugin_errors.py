"""A user's controller, force law or reference that is wrong says so in one line naming it: at
registration, when a scenario is validated, or (for what only a run can find) as a failed run;
never a silently wrong run, an "unexpected error" or a traceback."""

from __future__ import annotations

import importlib
import subprocess
import sys
import textwrap
from dataclasses import dataclass, field

import numpy as np
import pytest

from helpers import ROOT, cli_process

from linmotor.components import register, spec
from linmotor.control import PIDFF
from linmotor.control.base import CompiledController, Controller
from linmotor.control.registry import preset
from linmotor.layout import Layout
from linmotor.plant import Motor, Plant
from linmotor.plant.forces import ForceLaw
from linmotor.plant.stage import Stage
from linmotor.reference import InitializationFilter, Sinusoid
from linmotor.reference.base import Reference, as_times
from linmotor.sim import SimOptions
from linmotor.sim.diagnosis import SimulationDiverged, StepFailed
from linmotor.sim.engine import check, simulate


LAWS = '''
from dataclasses import dataclass, field

from linmotor.components import register, spec
from linmotor.layout import Layout
from linmotor.plant.forces import ForceLaw

LAY = Layout("{tag}Params", "fc")
P = LAY.at


@register("force", "{tag}_raiser")
@dataclass(frozen=True)
class Raiser(ForceLaw):
    """Raises beyond 1 mm."""
    fc: float = field(default=0.1, metadata=spec("N", ge=0.0, force=True))
    layout = LAY

    @staticmethod
    def law(x, v, p):
        if x > 0.001:
            raise ValueError("x beyond the modelled range")
        return p[P.fc] * x


@register("force", "{tag}_divv")
@dataclass(frozen=True)
class DivV(ForceLaw):
    """Coulomb friction written as fc v / |v|: 0/0 at rest."""
    fc: float = field(default=0.1, metadata=spec("N", ge=0.0, force=True))
    layout = LAY

    @staticmethod
    def law(x, v, p):
        return p[P.fc] * v / abs(v)


@register("force", "{tag}_lenp")
@dataclass(frozen=True)
class LenP(ForceLaw):
    """Takes len of the raw pointer: does not compile."""
    fc: float = field(default=0.1, metadata=spec("N", ge=0.0, force=True))
    layout = LAY

    @staticmethod
    def law(x, v, p):
        acc = 0.0
        for i in range(len(p)):
            acc += p[i]
        return acc * x
'''

STAGE_KW = dict(Ts=2e-4, substeps=2)


def stage_with(*forces) -> Stage:
    return Stage(plant=Plant(motor=Motor.from_normalized(0.1, 0.2, kf=69.0), forces=forces))


@pytest.fixture(scope="module")
def laws(tmp_path_factory):
    d = tmp_path_factory.mktemp("laws")
    (d / "err_laws.py").write_text(LAWS.replace("{tag}", "errlaw"))
    sys.path.insert(0, str(d))
    try:
        yield importlib.import_module("err_laws")
    finally:
        sys.path.remove(str(d))


def test_a_force_law_that_raises_stops_the_run_as_diverged_naming_the_law(laws):
    ref = Sinusoid(0.01, 5.0)
    with pytest.raises(SimulationDiverged) as info:
        simulate(stage_with(laws.Raiser()), PIDFF(kp=16000.0, kd=50.0, ki=3e5), ref, 0.2, **STAGE_KW)
    msg = str(info.value)
    assert info.value.signal == "state"
    assert "force law forces[0] 'errlaw_raiser' (Raiser) returned F = nan at x = 0.001" in msg, msg
    assert "(a law that raises returns nan)" in msg


def test_a_force_law_that_divides_by_zero_gives_nan_not_an_exception(laws):
    with pytest.raises(SimulationDiverged) as info:
        simulate(stage_with(laws.DivV()), PIDFF(kp=16000.0, kd=50.0), Sinusoid(0.01, 5.0), 0.01, **STAGE_KW)
    assert info.value.sample == 0
    assert "force law forces[0] 'errlaw_divv' (DivV) returned F = nan at x = 0 m, v = 0 m/s" in str(info.value)


def test_the_cli_run_of_a_raising_law_is_a_failed_run_without_tracebacks(tmp_path):
    (tmp_path / "cli_laws.py").write_text(LAWS.replace("{tag}", "cli"))
    (tmp_path / "s.toml").write_text('plugins = ["cli_laws"]\nextends = "demo"\nname = "raiser"\nduration = 0.1\n'
                                     '[plant]\nforces = [{ type = "cli_raiser" }]\n')
    p = cli_process("run", "s.toml", "--quiet", cwd=tmp_path)
    assert p.returncode == 1, p.stderr
    assert "Exception ignored" not in p.stderr and "Traceback" not in p.stderr, p.stderr
    assert p.stderr.count("\n") == 1 and "force law forces[0] 'cli_raiser' (Raiser) returned F = nan" in p.stderr


def test_a_force_law_that_does_not_compile_is_an_error_of_its_table_with_numba_s_reason(tmp_path):
    (tmp_path / "lenp_laws.py").write_text(LAWS.replace("{tag}", "lenp"))
    (tmp_path / "s.toml").write_text('plugins = ["lenp_laws"]\nextends = "demo"\nname = "lenp"\n'
                                     '[plant]\nforces = [{ type = "lenp_lenp" }]\n')
    p = cli_process("validate", "s.toml", cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert "s.toml: plant.forces[0] (lenp_lenp): force law lenp_laws.LenP.law does not compile" in p.stderr
    assert "len(float64*)" in p.stderr and "lenp_laws.py, line" in p.stderr and "controllers" not in p.stderr


# ---- registration --------------------------------------------------------------------------------


def test_a_force_law_slot_that_is_not_a_field_is_refused_at_registration():
    lay = Layout("MisParams", "stiffness")

    @dataclass(frozen=True)
    class Mis(ForceLaw):
        k: float = field(default=1.0, metadata=spec("N/m", ge=0.0, force=True))
        layout = lay

        @staticmethod
        def law(x, v, p):
            return x

    with pytest.raises(ValueError, match=r"^Mis.layout slot 'stiffness' is not a field of Mis: accepted are slots "
                                         r"named as its fields \(k\), or a params\(\) method"):
        register("force", "t_mismatch")(Mis)

    @dataclass(frozen=True)
    class Given(ForceLaw):  # a params() method gives the slot: accepted
        k: float = field(default=1.0, metadata=spec("N/m", ge=0.0, force=True))
        layout = lay

        def params(self):
            return {"stiffness": self.k}

        @staticmethod
        def law(x, v, p):
            return x

    assert register("force", "t_mismatch_given")(Given) is Given


@pytest.mark.parametrize("kind, name", [("force", "type"), ("reference", "type"), ("reference", "init_filter")])
def test_a_field_named_as_a_key_of_every_table_is_refused_at_registration(kind, name):
    base = ForceLaw if kind == "force" else Reference
    ns = {"__annotations__": {name: float}, name: field(default=1.0, metadata=spec()),
          "layout": Layout("TypedParams"), "law": staticmethod(lambda x, v, p: 0.0),
          "evaluate": lambda self, t: np.zeros((as_times(t).size, 4))}
    cls = dataclass(frozen=True)(type("Clash", (base,), ns))
    with pytest.raises(ValueError, match=rf"^Clash.{name} is invalid: '{name}' is a key of every {kind} table"):
        register(kind, f"t_clash_{kind}_{name}")(cls)


def test_a_preset_of_a_class_that_is_not_a_controller_is_refused():
    with pytest.raises(ValueError, match=r"^preset 'NotCtl': dict is invalid: accepted is a subclass of "
                                         r"linmotor.control.base.Controller"):
        preset("NotCtl", dict, "not a controller class")


# ---- controllers -----------------------------------------------------------------------------------

STEPS = '''
from dataclasses import dataclass

from linmotor.control.base import CompiledController, Controller
from linmotor.control.registry import preset
from linmotor.jit import njit
from linmotor.layout import Layout

PARAMS = Layout("{name}P", "kp", "kd")
STATE = Layout("{name}S", "i")
SIGNALS = Layout("{name}G", "u_p", header=False)
P, S, G = PARAMS.at, STATE.at, SIGNALS.at

{step}

@dataclass(frozen=True)
class C(Controller):
    kp: float = 16000.0
    kd: float = 50.0
    name: str = "{name}"

    def compile(self, ctx):
        return {compiled}


preset("{name}", C, "a broken law")
'''
COMPILED = ("CompiledController(step, PARAMS.pack(kp=self.kp, kd=self.kd), STATE.pack(i=0.0), params_layout=PARAMS, "
            "state_layout=STATE, signals_layout=SIGNALS)")

BROKEN = {
    "undeclared": ("@njit(cache=False)\ndef step(k, t, y, v, ref, u_prev, p, s, sig):\n"
                   "    return p[P.ki] * (ref[0] - y)\n", COMPILED,
                   r"its step t_undeclared\.step does not compile as step\(k, t, y, v, ref, u_prev, p, s, sig\) -> "
                   r"float: Unknown attribute 'ki' of type undeclaredP"),
    "retnone": ("@njit(cache=False)\ndef step(k, t, y, v, ref, u_prev, p, s, sig):\n    sig[0] = 1.0\n", COMPILED,
                r"its step t_retnone\.step does not compile as .*No conversion from none to float64"),
    "fourargs": ("@njit(cache=False)\ndef step(k, t, y, v):\n    return 0.0\n", COMPILED,
                 r"its step t_fourargs\.step does not take the step's arguments, step\(k, t, y, v, ref, u_prev, p, "
                 r"s, sig\) -> float: too many positional arguments"),
    "compnone": ("@njit(cache=False)\ndef step(k, t, y, v, ref, u_prev, p, s, sig):\n    return 0.0\n",
                 "(step, PARAMS.pack(kp=self.kp, kd=self.kd))",
                 r"compile\(\) returned tuple \(.*\): accepted is a linmotor.control.base.CompiledController"),
}


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_a_broken_plugin_controller_is_found_by_validate_naming_it(tmp_path, name):
    step, compiled, expected = BROKEN[name]
    (tmp_path / f"t_{name}.py").write_text(STEPS.format(name=name, step=step, compiled=compiled))
    (tmp_path / "s.toml").write_text(f'plugins = ["t_{name}"]\nextends = "demo"\nname = "s"\nduration = 0.1\n'
                                     f'[[controllers]]\nname = "{name}"\n')
    p = cli_process("validate", "s.toml", cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert f"s.toml: controllers[0] ({name}): controller '{name}': " in p.stderr, p.stderr
    import re

    assert re.search(expected, p.stderr), p.stderr


def test_a_step_that_raises_in_compiled_code_is_a_failed_run_naming_the_controller(tmp_path):
    step = ("@njit(cache=False)\ndef step(k, t, y, v, ref, u_prev, p, s, sig):\n"
            "    return p[P.kp] * (ref[0] - y) + 1e-9 / v\n")
    (tmp_path / "t_div.py").write_text(STEPS.format(name="Div", step=step, compiled=COMPILED))
    (tmp_path / "s.toml").write_text('plugins = ["t_div"]\nextends = "demo"\nname = "s"\nduration = 0.1\n'
                                     '[[controllers]]\nname = "Div"\n')
    p = cli_process("validate", "s.toml", cwd=tmp_path)
    assert p.returncode == 0, p.stderr  # it compiles: only a run finds v = 0
    p = cli_process("run", "s.toml", "--quiet", cwd=tmp_path)
    assert p.returncode == 1, p.stderr
    assert p.stderr == "linmotor: error: controller 'Div': its step raised ZeroDivisionError: division by zero\n"


class PyDiv(Controller):
    """A plain Python step that divides by the measured velocity (0 at the first sample)."""

    name = "pydiv"

    def compile(self, ctx):
        return CompiledController(lambda k, t, y, v, ref, u_prev, p, s, sig: 1.0 / v, np.zeros(1), np.zeros(1))


def test_a_python_step_that_raises_is_a_step_failure_naming_the_controller():
    with pytest.raises(StepFailed, match=r"^controller 'pydiv': its step raised ZeroDivisionError: float division"):
        simulate(stage_with(), PyDiv(), Sinusoid(0.01, 5.0), 0.01, **STAGE_KW)


class Returns(Controller):
    name = "returns"

    def __init__(self, what):
        self.what = what

    def compile(self, ctx):
        return self.what


def test_check_refuses_a_compile_that_does_not_return_a_compiled_controller():
    with pytest.raises(ValueError, match=r"^controller 'returns': compile\(\) returned NoneType None: accepted is a "
                                         r"linmotor.control.base.CompiledController"):
        check(stage_with(), Returns(None), Sinusoid(0.01, 5.0), 0.1, SimOptions(**STAGE_KW))


def test_linmotor_s_own_steps_are_not_compiled_by_a_check():
    code = ("import sys\nfrom linmotor.control import PIDFF\nfrom linmotor.plant import Motor, Plant\n"
            "from linmotor.plant.stage import Stage\nfrom linmotor.reference import Sinusoid\n"
            "from linmotor.sim import SimOptions\nfrom linmotor.sim.engine import check\n"
            "check(Stage(plant=Plant(motor=Motor(mass=1.0))), PIDFF(kp=1.0, kd=1.0), Sinusoid(0.01, 5.0), 0.1,\n"
            "      SimOptions(Ts=2e-4))\n"
            "print('numba' in sys.modules)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert p.returncode == 0 and p.stdout.strip() == "False", p.stderr


# ---- references ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TwoColumns(Reference):
    def evaluate(self, t):
        t = as_times(t)
        return np.column_stack((0.01 * t, np.full_like(t, 0.01)))


@dataclass(frozen=True)
class Transposed(Reference):
    def evaluate(self, t):
        t = as_times(t)
        return np.vstack((0.01 * t, np.full_like(t, 0.01), 0 * t, 0 * t))


@dataclass(frozen=True)
class NanLate(Reference):
    def evaluate(self, t):
        t = as_times(t)
        r = np.column_stack((0.01 * t, np.full_like(t, 0.01), 0 * t, 0 * t))
        r[t > 0.1, 1] = np.nan
        return r


SHAPE = r"evaluate\(t\) of {} returned an array of shape {}"


@pytest.mark.parametrize("ref, expected", [
    (TwoColumns(), SHAPE.format("TwoColumns", r"\(1000, 2\) for 1000 times: accepted is \(1000, 4\), the columns "
                                              "position, velocity, acceleration, jerk")),
    (Transposed(), SHAPE.format("Transposed", r"\(4, 1000\)")),
    (InitializationFilter(TwoColumns()), SHAPE.format("TwoColumns", r"\(1000, 2\)")),
    (InitializationFilter(Transposed()), SHAPE.format("Transposed", r"\(4, 1000\)")),
    (NanLate(), r"the trajectory of NanLate has velocity = nan at t = 0.1002 s: accepted is a finite trajectory"),
    (InitializationFilter(NanLate()), r"the trajectory of NanLate has velocity = nan at t = 0.1002 s"),
])
def test_a_reference_of_the_wrong_shape_or_not_finite_is_refused_by_the_check(ref, expected):
    with pytest.raises(ValueError, match="^" + expected):
        check(stage_with(), PIDFF(kp=16000.0, kd=50.0), ref, 0.2, SimOptions(**STAGE_KW))


@pytest.mark.parametrize("ref, expected", [
    (InitializationFilter(TwoColumns()), SHAPE.format("TwoColumns", r"\(1, 2\) for 1 time: accepted is \(1, 4\)")),
    (InitializationFilter(NanLate()),
     r"the trajectory of NanLate through its init filter has velocity = nan at t = 0.1002 s"),
    (Transposed(), SHAPE.format("Transposed", r"\(4, 1000\)")),
])
def test_a_run_checks_the_reference_grid_too(ref, expected):
    with pytest.raises(ValueError, match="^" + expected):
        simulate(stage_with(), PIDFF(kp=16000.0, kd=50.0), ref, 0.2, **STAGE_KW)


def test_a_long_check_names_the_first_bad_time_exactly():
    """A check evaluates at most CHECK_TIMES times, spread over the run, then finds the first bad one."""
    from linmotor.sim import checks

    n = 10 * checks.CHECK_TIMES
    with pytest.raises(ValueError, match=r"velocity = nan at t = 0.1002 s"):
        check(stage_with(), PIDFF(kp=16000.0, kd=50.0), NanLate(), n * 2e-4, SimOptions(Ts=2e-4, substeps=1))


def test_a_scenario_s_bad_reference_is_an_error_of_its_reference_table(tmp_path):
    (tmp_path / "t_refs.py").write_text(textwrap.dedent('''
        from dataclasses import dataclass, field
        import numpy as np
        from linmotor.components import register, spec
        from linmotor.reference.base import Reference, as_times

        @register("reference", "t_badshape")
        @dataclass(frozen=True)
        class BadShape(Reference):
            speed: float = field(default=0.01, metadata=spec("m/s"))
            def evaluate(self, t):
                t = as_times(t)
                return np.column_stack((self.speed * t, np.full_like(t, self.speed)))
        '''))
    (tmp_path / "s.toml").write_text('plugins = ["t_refs"]\nname = "s"\nduration = 0.2\n[plant]\nunits = "V"\n'
                                     'motor = { mass = 0.1, viscous = 0.2, kf = 69.0 }\n'
                                     '[reference]\ntype = "t_badshape"\n[[controllers]]\nname = "PID"\n')
    p = cli_process("validate", "s.toml", cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert "s.toml: reference: evaluate(t) of 't_badshape' (BadShape) returned an array of shape" in p.stderr
