"""linmotor.reference.balance: LAPACK's dgebal (JOB = 'S') as scipy.linalg.matrix_balance calls it,
the same scaling factors and the same balanced matrix bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from linmotor.reference.balance import balance


def _scipy(a):
    b, (scale, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    return b, scale


def _companion(b1, b2, b3):
    return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-b3, -b2, -b1]])


COMPANIONS = [(150.0, 7500.0, 125000.0),  # DCARC paper: triple pole at -50 rad/s
              (3 * 400.0, 3 * 400.0**2, 400.0**3), (3 * 5.0, 75.0, 125.0), (30.0, 300.0, 1000.0),
              (1e3, 3e5, 1e7), (2.0, 3.0, 1.0)]


@pytest.mark.parametrize("beta", COMPANIONS, ids=[str(c) for c in COMPANIONS])
def test_companion_matrices_equal_scipy_bit_for_bit(beta):
    a = _companion(*beta)
    b, s = balance(a)
    b_ref, s_ref = _scipy(a)
    np.testing.assert_array_equal(s, s_ref)
    np.testing.assert_array_equal(b, b_ref)
    assert np.any(s != 1.0)  # the filters' matrices are balanced, not left alone


def test_random_matrices_equal_scipy_bit_for_bit():
    rng = np.random.default_rng(7)
    scaled = 0
    for n in (1, 2, 3, 4, 6):
        for _ in range(150):
            a = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-8, 8, size=(n, n))
            a[rng.random((n, n)) < 0.2] = 0.0
            b, s = balance(a)
            b_ref, s_ref = _scipy(a)
            np.testing.assert_array_equal(s, s_ref)
            np.testing.assert_array_equal(b, b_ref)
            scaled += bool(np.any(s != 1.0))
            # the definition: b = D^-1 a D
            np.testing.assert_array_equal(b, a * s[None, :] / s[:, None])
    assert scaled > 300


def test_bad_input_is_a_value_error():
    with pytest.raises(ValueError, match="square"):
        balance(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        balance(np.array([[1.0, np.nan], [0.0, 1.0]]))
