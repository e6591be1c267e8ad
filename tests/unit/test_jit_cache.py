"""numba's cache directory is keyed on the compiled code (jit.COMPILED_MODULES): a change to one of
those modules starts a fresh cache instead of running machine code compiled against the old one
(tests/unit/test_compiled_key.py checks that the key covers every kernel's imports)."""

from __future__ import annotations

import os
import subprocess
import sys

from linmotor import jit


def test_cache_dir_is_writable_and_replaces_older_digests(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "kern.py").write_text("@njit\ndef f(x):\n    return x\n")
    monkeypatch.setattr(jit, "_PACKAGE", pkg)
    old = pkg / "__pycache__" / "numba-0123456789abcdef"
    old.mkdir(parents=True)
    d = jit.cache_dir()
    assert d.parent == pkg / "__pycache__" and d.name == f"numba-{jit._digest()}" and d.is_dir()
    assert not old.exists()


def test_a_run_sets_numba_cache_dir_unless_the_user_did(tmp_path):
    code = ("import os, linmotor.jit as j; j.load(); print(os.environ['NUMBA_CACHE_DIR'])")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    assert f"numba-{jit._digest()}" in p.stdout
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert p.stdout.strip() == str(tmp_path / "mine")
