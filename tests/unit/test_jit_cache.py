"""numba's cache directory is keyed on the compiled code (jit.COMPILED_MODULES): a change to one of
those modules starts a fresh cache instead of running machine code compiled against the old one
(tests/unit/test_compiled_key.py checks that the key covers every kernel's imports)."""

from __future__ import annotations

import os
from pathlib import Path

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


def test_a_run_sets_numba_cache_dir_unless_the_user_did(tmp_path, monkeypatch):
    """What load() does where numba is not loaded yet (as at the start of a run), in this process: numba
    is told the digest's directory, or keeps the user's own."""
    monkeypatch.setattr(jit, "_numba", None)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    jit.load()
    assert os.environ["NUMBA_CACHE_DIR"] == str(jit.cache_dir()) and jit.loaded()
    assert Path(os.environ["NUMBA_CACHE_DIR"]).name == f"numba-{jit._digest()}"
    monkeypatch.setattr(jit, "_numba", None)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    jit.load()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine") and jit.loaded()


def test_numba_imported_first_still_caches_under_the_digest():
    """A program (or a test runner) that imports numba before linmotor loads its kernels: numba read
    its configuration at that import, and load() makes it read it again, so the kernels still go to
    the digest's directory and not beside their source files (keyed on one file only)."""
    import subprocess
    import sys

    code = ("import os; os.environ.pop('NUMBA_CACHE_DIR', None)\n"
            "import numba\nfrom numba.core import config\nfrom linmotor import jit\n"
            "before = config.CACHE_DIR\njit.load()\n"
            "print(repr(before)); print(config.CACHE_DIR); print(jit.cache_dir())")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    before, after, expected = p.stdout.strip().splitlines()[-3:]
    assert before == "''" and after == expected and "numba-" in after
