"""Named layouts (linmotor.layout): packing, unpacking, names, and a mismatch caught by name."""

import numpy as np
import pytest

from linmotor import jit
from linmotor.layout import Block, Layout, block

P = Layout("DemoParams", "Ts", "kp", Block("a"), Block("b"))
A = P.at
SIG = Layout("DemoSignals", "u_ff", Block("theta"), header=False)


def test_pack_unpack_round_trip():
    p = P.pack(Ts=1e-3, kp=2.0, a=[1.0, 2.0, 3.0], b=[4.0, 5.0])
    back = P.unpack(p)
    assert back["Ts"] == 1e-3 and back["kp"] == 2.0
    np.testing.assert_array_equal(back["a"], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(back["b"], [4.0, 5.0])
    assert p.size == P.fixed + 5


@pytest.mark.parametrize("values, word", [
    (dict(Ts=1e-3, kp=2.0, a=[1.0]), "missing b"),
    (dict(Ts=1e-3, kp=2.0, a=[1.0], b=[2.0], kd=3.0), "not declared: kd"),
])
def test_pack_names_the_missing_or_extra_value(values, word):
    with pytest.raises(ValueError, match=word) as exc:
        P.pack(**values)
    assert "DemoParams" in str(exc.value)


def test_pack_rejects_a_non_number():
    with pytest.raises(ValueError, match="kp = 'x' is invalid"):
        P.pack(Ts=1e-3, kp="x", a=[], b=[])


def test_declaration_errors():
    with pytest.raises(ValueError, match="declared twice"):
        Layout("X", "a", "a")
    with pytest.raises(ValueError, match="follows a block"):
        Layout("X", Block("a"), "b")
    with pytest.raises(ValueError, match="one block"):
        Layout("X", Block("a"), Block("b"), header=False)


def test_signal_names():
    assert SIG.names(theta=["M", "B"]) == ("u_ff", "M", "B")
    assert SIG.at.theta == 1
    with pytest.raises(ValueError, match="missing the names of block theta"):
        SIG.names()


def _step(p):
    return p[A.kp] * block(p, A.b).sum() + block(p, A.a)[0]


def _bad_step(p):
    return p[A.nope]


def test_compiled_step_reads_named_slots_and_blocks():
    jit.load()
    import numba

    p = P.pack(Ts=1e-3, kp=2.0, a=[1.0, 2.0, 3.0], b=[4.0, 5.0])
    assert numba.njit(cache=True)(_step)(p) == _step(p) == 2.0 * 9.0 + 1.0  # cached under the package's digest


def test_a_step_reading_an_undeclared_name_fails_naming_it():
    jit.load()
    import numba

    p = P.pack(Ts=1e-3, kp=2.0, a=[1.0], b=[1.0])
    with pytest.raises(numba.core.errors.TypingError, match="Unknown attribute 'nope' of type DemoParams"):
        numba.njit(_bad_step)(p)
    with pytest.raises(AttributeError, match="nope"):
        _bad_step(p)


def test_check_accepts_what_pack_makes_and_names_the_layout_otherwise():
    p = P.pack(Ts=1e-3, kp=2.0, a=[1.0, 2.0], b=[3.0])
    P.check(p)
    with pytest.raises(ValueError, match=r"params \(an array of 8\) is invalid for Layout\(DemoParams"):
        P.check(p[:-1], "params")
    bad = p.copy()
    bad[A.b] += 1  # a block header that does not follow the previous block
    with pytest.raises(ValueError, match="DemoParams.pack"):
        P.check(bad)
