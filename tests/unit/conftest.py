"""Set-up of tests/unit.

numba's on-disk cache: linmotor points numba at a directory named by a digest of its compiled code
(``linmotor.jit.cache_dir``) when it imports numba itself, so that a change to any module the kernels
depend on starts a fresh cache. numba reads ``NUMBA_CACHE_DIR`` when it is imported, and the test
helpers import numba before linmotor loads it: without the lines below, the kernels of a test run
(the package's and the tests' own) would be cached beside their source files, keyed on that file
alone, and a later run could execute machine code compiled against an older version of a module
they call or read constants from.
"""

from __future__ import annotations

import os

from linmotor import jit

if "NUMBA_CACHE_DIR" not in os.environ:
    _dir = jit.cache_dir()
    if _dir is not None:
        os.environ["NUMBA_CACHE_DIR"] = str(_dir)
        from numba.core import config

        config.reload_config()


import numpy as np  # noqa: E402
import pytest  # noqa: E402


def _read_only(result):
    for a in (result.t, result.ref, result.state, result.y, result.v_meas, result.u_cmd, result.u,
              *result.signals.values()):
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
    return result


@pytest.fixture(scope="session")
def builtin_run():
    """``builtin_run(scenario, controller, duration)``: the Result of a run of a built-in scenario as
    shipped, made once per test process for the tests that read the same run (its arrays are read-only).

    A longer run of the same scenario and controller starts with the samples of a shorter one once the
    run covers the first period of the reference (``substeps = 'auto'`` chooses from that period), so
    tests ask for the same duration and read the part they check."""
    from linmotor import scenarios

    runs = {}

    def run(scenario: str, controller: str, duration: float):
        key = (scenario, controller, float(duration))
        if key not in runs:
            runs[key] = _read_only(scenarios.load(scenario).run(controller, duration=float(duration)))
        return runs[key]

    return run
