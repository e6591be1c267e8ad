"""Every controller's compiled arrays are the ones its Layouts declare, and read back by name."""

from __future__ import annotations

import math

import numpy as np
import pytest

from linmotor import jit
from linmotor.control import registry
from linmotor.control.arc import theta_names
from linmotor.control.base import CompiledController, ControlContext, Controller
from linmotor.control.dob import FILTER, FILTER_STATE, design_dob_filters
from linmotor.control.pid import PARAMS as PID_PARAMS
from linmotor.control.pid import SIGNALS as PID_SIGNALS
from linmotor.control.pid import STATE as PID_STATE
from linmotor.reference import Sinusoid

TS = 2e-4
# periodic (2 s = 10000 samples), as PADOB needs
REF = Sinusoid.cosine(0.1, math.pi, 0.1)
BUILTIN = ("PID", "ARC", "DCARC1", "DCARC2", "DCARC1-fast", "DOB", "PI-DOB", "PADOB", "PADOB-paper")


def _compiled(name: str, **params) -> CompiledController:
    return registry.make(name, **params).compile(ControlContext(Ts=TS, n_samples=100, reference=REF, y0=0.01))


@pytest.mark.parametrize("name", sorted(registry.presets()))
def test_every_preset_packs_its_arrays_with_its_layouts(name):
    cc = _compiled(name)
    for arr, lay in ((cc.params, cc.params_layout), (cc.state, cc.state_layout)):
        assert lay is not None, f"{name}: an array without a layout"
        values = lay.unpack(arr)
        assert list(values) == list(lay.scalars + lay.blocks)
        np.testing.assert_array_equal(lay.pack(**values), arr)  # exactly the array the layout packs
    sig = cc.signals_layout
    assert sig is not None and not sig.header
    assert cc.signal_names[:len(sig.scalars)] == sig.scalars
    assert len(cc.signal_names) == len(set(cc.signal_names)) >= sig.fixed
    got = cc.parameters()
    assert list(got) == list(cc.params_layout.scalars + cc.params_layout.blocks)
    for k, v in cc.params_layout.unpack(cc.params).items():
        np.testing.assert_array_equal(got[k], v)


def test_all_builtin_presets_are_covered():
    assert set(BUILTIN) <= set(registry.presets())


def test_pid_parameters_by_name():
    got = _compiled("PID").parameters()
    assert got["kp"] == 16000.0 and got["kd"] == 50.0 and got["ki"] == 300000.0 and got["Ts"] == TS
    assert (got["mass_ff"], got["viscous_ff"], got["coulomb_ff"]) == (0.1, 0.2, 0.1)
    assert got["friction_on_desired"] == 0.0
    assert _compiled("PID", friction_on_desired=True).parameters()["friction_on_desired"] == 1.0


def test_arc_blocks_and_signal_names():
    c = registry.make("DCARC1", harmonics=1, gamma=[1, 2, 3, 4, 5, 6], theta0=[0.1, 0.2, 0.1, 0, 0, 0],
                      theta_min=[0, 0, 0, -1, -1, -1], theta_max=[1, 1, 1, 1, 1, 1])
    cc = c.compile(ControlContext(Ts=TS, n_samples=10, reference=REF, y0=0.0))
    got = cc.parameters()
    np.testing.assert_array_equal(got["gamma"], [1, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(got["theta_max"], [1] * 6)
    assert got["harmonics"] == 1.0 and got["omega"] == 2 * math.pi / c.pitch
    st = cc.state_layout.unpack(cc.state)
    np.testing.assert_array_equal(st["theta"], c.theta0)
    assert all(st[b].size == 6 for b in cc.state_layout.blocks)
    assert cc.signal_names == cc.signals_layout.names(theta=theta_names(1))
    assert cc.signal_names[cc.signals_layout.at.theta:] == ("M", "B", "Af", "Ar1s", "Ar1c", "dn")


def test_padob_holds_the_dob_filters_as_a_block():
    c = registry.make("PADOB")
    cc = _compiled("PADOB")
    got = cc.parameters()
    f = design_dob_filters(c.qfilter, c.Mn, c.Bn, TS)
    dob = FILTER.unpack(got["dob"])
    for k in ("bu", "au", "bx", "ax"):
        np.testing.assert_array_equal(dob[k], f[k])
    assert got["N"] == 10000 and got["q"].size == 2 * got["m"] + 1 and got["L"] == got["N"] + got["m"] + got["lead"] + 1
    assert got["lead"] == c.lead > 0
    st = cc.state_layout.unpack(cc.state)
    assert st["tau"].size == 10000 and st["a_M"].size == st["b_B"].size == got["L"]
    assert st["y_prev"] == 0.01 and st["k_switch"] == -1.0
    zs = FILTER_STATE.unpack(st["dob"])
    assert zs["zu"].size == zs["zx"].size == f["n"]


def test_pack_names_a_missing_value():
    values = dict(Ts=TS, kp=1.0, ki=0.0, mass_ff=0.0, viscous_ff=0.0, coulomb_ff=0.0, sf_gain=1.0,
                  friction_on_desired=0.0, disturbance_ff=0.0)
    with pytest.raises(ValueError, match=r"PIDParams\.pack: missing kd"):
        PID_PARAMS.pack(**values)
    with pytest.raises(ValueError, match="not declared: kq"):
        PID_PARAMS.pack(**values, kd=1.0, kq=2.0)


def test_an_array_not_packed_by_its_layout_is_rejected():
    p = PID_PARAMS.pack(Ts=TS, kp=1.0, ki=0.0, kd=0.0, mass_ff=0.0, viscous_ff=0.0, coulomb_ff=0.0, sf_gain=1.0,
                        friction_on_desired=0.0, disturbance_ff=0.0)
    with pytest.raises(ValueError, match=r"params \(an array of 9\) is invalid for Layout\(PIDParams"):
        CompiledController(None, p[:-1], np.zeros(1), params_layout=PID_PARAMS)
    cc = _compiled("ARC")
    bad = cc.params.copy()
    bad[cc.params_layout.at.theta0] += 1.0  # a block header moved
    with pytest.raises(ValueError, match="ARCParams"):
        CompiledController(None, bad, cc.state, cc.signal_names, params_layout=cc.params_layout)
    with pytest.raises(ValueError, match=r"signal_names = \('integral', 'u_ff'\) is invalid"):
        CompiledController(None, p, np.zeros(1), ("integral", "u_ff"), signals_layout=PID_SIGNALS)
    with pytest.raises(ValueError, match="params_layout = None is invalid for parameters()"):
        CompiledController(None, p, np.zeros(1)).parameters()


# a step reading a slot its layout does not declare (PIDParams has no kq)
_P = PID_PARAMS.at


def _bad_step(k, t, y, v, ref, u_prev, p, s, sig):
    return -p[_P.kq] * (y - ref[0])


class _Bad(Controller):
    name = "bad"

    def compile(self, ctx):
        import numba

        p = PID_PARAMS.pack(Ts=ctx.Ts, kp=1.0, ki=0.0, kd=0.0, mass_ff=0.0, viscous_ff=0.0, coulomb_ff=0.0,
                            sf_gain=1.0, friction_on_desired=0.0, disturbance_ff=0.0)
        return CompiledController(numba.njit(_bad_step), p, PID_STATE.pack(integral=0.0), params_layout=PID_PARAMS,
                                  state_layout=PID_STATE, signals_layout=PID_SIGNALS)


def test_a_step_reading_an_undeclared_name_fails_naming_it():
    jit.load()

    from linmotor.plant import Motor, Plant
    from linmotor.plant.stage import Stage
    from linmotor.sim import simulate

    # the check before the run compiles the step for the loop's signature: numba's reason, naming the controller
    with pytest.raises(ValueError, match=r"^controller 'bad': its step test_controller_layouts._bad_step does not "
                                         r"compile as .*: Unknown attribute 'kq' of type PIDParams"):
        simulate(Stage(Plant(Motor(1.0))), _Bad(), Sinusoid(0.01, 5.0), 0.01)
