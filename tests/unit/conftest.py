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
