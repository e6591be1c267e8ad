"""The C module is generated from the controller's own layouts: struct members in the arrays'
order, the scenario's values in NAME_params_default, the signal names; bad exports are one
ValueError naming what is wrong. (Nothing is compiled here: tests/e2e/test_c_backend.py does.)"""

from __future__ import annotations

import re

import numpy as np
import pytest

from linmotor import scenarios
from linmotor.codegen import CBody, c_identifier, generate
from linmotor.control import registry
from linmotor.control.base import CompiledController, ControlContext, Controller
from linmotor.control.dob import increment_numerator
from linmotor.layout import Block, Layout
from linmotor.reference import Sinusoid

CTX = ControlContext(Ts=2e-4, n_samples=100, reference=Sinusoid(0.01, 5.0), y0=0.0)


def _members(header: str, struct: str) -> list:
    body = re.search(r"typedef struct \{\n([^}]*?)\n\} " + struct + ";", header).group(1)
    return [re.match(r"\s+\w+ (\w+)", ln).group(1) for ln in body.splitlines()]


def test_the_structs_are_the_layouts_slot_for_slot():
    c = registry.make("DCARC1")
    cc = c.compile(CTX)
    m = generate(c, cc)
    lay = cc.params_layout
    want = list(lay.scalars) + [f"{b}_{x}" for b in lay.blocks for x in ("start", "len")] + list(lay.blocks)
    assert _members(m.header, "DCARC1_params") == want
    assert _members(m.header, "DCARC1_state")[-1] == "sig"
    assert "double gamma[10];" in m.header and "#define DCARC1_N_SIGNALS 15" in m.header
    assert f"#define DCARC1_SIG_theta {cc.signals_layout.fixed}" in m.header
    assert m.n_params == cc.params.size and m.n_state == cc.state.size and m.n_signals == len(cc.signal_names)
    names = re.search(r"DCARC1_signal_names\[DCARC1_N_SIGNALS\] = \{(.*?)\};", m.source).group(1)
    assert tuple(s.strip('" ') for s in names.split(",")) == cc.signal_names


def test_the_defaults_are_the_compiled_values_and_round_trip():
    s = scenarios.load("dcarc-case1-set1", {"controllers[0].params.kp": "12345.678"})
    c = s.controller("PID")
    cc = c.compile(CTX)
    m = generate(c, cc)
    init = m.source.split("PID_params PID_params_default = {")[1].split("};")[0]
    vals = {k: float(v) for k, v in re.findall(r"\.(\w+) = ([-0-9.e+]+)", init)}
    assert vals == cc.params_layout.unpack(cc.params)
    assert vals["kp"] == c.kp == 12345.678 and vals["Ts"] == 2e-4


def test_float32_uses_float_and_the_single_precision_functions():
    c = registry.make("ARC")
    m = generate(c, c.compile(CTX), precision="float32")
    assert "typedef float ARC_real;" in m.header and "#define LM_ATAN atanf" in m.source
    assert "float ARC_step(const ARC_params *p, ARC_state *s, long k, float t, double y, float v," in m.header
    d = generate(c, c.compile(CTX))
    assert "#define LM_ATAN atan\n" in d.source and "#define LM_FLOAT32 0" in d.source


def test_names_are_c_identifiers():
    assert c_identifier("DCARC1-fast") == "DCARC1_fast" and c_identifier("PI-DOB") == "PI_DOB"
    assert c_identifier("1x") == "c_1x"


P = Layout("MyParams", "g")
S = Layout("MyState", Block("z"))


def _step(k, t, y, v, ref, u_prev, p, s, sig):
    return 0.0


class Mine(Controller):
    name = "Mine"

    def __init__(self, n=1, layouts=True):
        self.n, self.layouts = n, layouts

    def compile(self, ctx):
        kw = dict(params_layout=P, state_layout=S) if self.layouts else {}
        return CompiledController(_step, P.pack(g=1.0), S.pack(z=np.zeros(self.n)), ("u",), **kw)


def test_a_step_without_c_an_empty_block_or_no_layout_is_one_error():
    with pytest.raises(ValueError, match=r"controller 'Mine': its step .*_step has no C body: accepted is a "
                                         r"built-in controller or a class with a c_body attribute"):
        generate(Mine(), Mine().compile(CTX))

    class WithC(Mine):
        c_body = CBody(text="LM_STEP_SIGNATURE { return 0; }")

    assert "LM_STEP_SIGNATURE { return 0; }" in generate(WithC(), WithC().compile(CTX)).source
    with pytest.raises(ValueError, match=r"block z of MyState is empty: accepted for a C export is a block of at "
                                         r"least one entry"):
        generate(WithC(0), WithC(0).compile(CTX))
    with pytest.raises(ValueError, match=r"its params array has no layout"):
        generate(WithC(1, False), WithC(1, False).compile(CTX))
    with pytest.raises(ValueError, match=r"precision = 'half' is invalid: accepted is one of float64, float32"):
        generate(WithC(), WithC().compile(CTX), precision="half")

    class BadBody(Mine):
        c_body = "return 0;"

    with pytest.raises(ValueError, match=r"c_body = 'return 0;' is invalid: accepted is a linmotor.codegen.CBody"):
        generate(BadBody(), BadBody().compile(CTX))


def test_the_increment_numerator_times_one_minus_z_is_the_x_path():
    c = registry.make("DOB")
    from linmotor.control.dob import design_dob_filters

    f = design_dob_filters(c.qfilter, c.Mn, c.Bn, 2e-4)
    bxd = increment_numerator(f["bx"])
    assert bxd[-1] == 0.0
    back = np.convolve([1.0, -1.0], bxd[:-1])
    np.testing.assert_allclose(back, f["bx"], rtol=0, atol=1e-9 * np.max(np.abs(f["bx"])))
