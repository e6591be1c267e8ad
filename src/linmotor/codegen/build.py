"""Compile an exported C module with the system's C compiler into a cache keyed on its source.

The flags are :data:`CFLAGS`: strict C99, every warning an error, ``-O2`` and
``-ffp-contract=off`` (no fused multiply-add: each product is rounded as numba rounds it) and no
``-ffast-math``, so the compiled step computes what the numba step computes, bit for bit. The
library (the module and :file:`c/harness.c`) is built once per source text, flags and compiler
in ``$LINMOTOR_C_CACHE`` (default ``$XDG_CACHE_HOME/linmotor/c``, ``~/.cache``) and loaded with
ctypes.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import RunFailed
from .cmodule import CModule

__all__ = ["CFLAGS", "CompilerMissing", "Library", "build", "compiler", "harness_source"]

#: the flags every exported module compiles cleanly with (and the software-in-the-loop build uses)
CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-ffp-contract=off")


class CompilerMissing(RunFailed):
    """No C compiler on this machine (one line saying what to install)."""


def compiler(name: str = "gcc") -> str:
    """The path of the C compiler ``name``; CompilerMissing saying what to install."""
    path = shutil.which(os.environ.get("CC", name) if name == "gcc" else name)
    if path is None:
        raise CompilerMissing(f"C compiler {name!r} not found: the C backend and the C export's checks need one; "
                              "install it (Debian/Ubuntu: apt-get install gcc)")
    return path


def _version(cc: str) -> str:
    try:
        return subprocess.run([cc, "--version"], capture_output=True, text=True, check=False).stdout
    except OSError:
        return ""


def cache_root() -> Path:
    env = os.environ.get("LINMOTOR_C_CACHE")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "linmotor" / "c"


def harness_source(module: CModule) -> str:
    """:file:`c/harness.c` for ``module`` (the loop's call and the runtime)."""
    text = resources.files(__package__).joinpath("c", "harness.c").read_text(encoding="utf-8")
    return text.replace("@N@", module.name)


def compile_check(module: CModule, directory: Path, flags=CFLAGS, cc: str | None = None,
                  obj_dir: Path | None = None) -> Path:
    """Compile ``module``'s files (already written in ``directory``) to an object file (in ``obj_dir``,
    default ``directory``) with ``flags``; RunFailed with the compiler's first error line when it does
    not compile cleanly."""
    cc = cc or compiler()
    obj = (obj_dir or directory) / f"{module.name}.o"
    r = subprocess.run([cc, *flags, "-c", str(directory / f"{module.name}.c"), "-o", str(obj)],
                       capture_output=True, text=True, check=False)
    if r.returncode != 0:
        first = next((ln for ln in r.stderr.splitlines() if "error" in ln), r.stderr.strip()[:300])
        raise RunFailed(f"{module.name}.c does not compile with {cc} {' '.join(flags)}: {first}")
    return obj


@dataclass
class Library:
    """A built module: the shared library loaded by ctypes and the module it was built from."""

    module: CModule
    path: Path
    lib: ctypes.CDLL

    def function(self, suffix: str, restype, argtypes):
        fn = getattr(self.lib, f"{self.module.name}_{suffix}")
        fn.restype = restype
        fn.argtypes = argtypes
        return fn


def build(module: CModule) -> Library:
    """The module and its harness compiled into a shared library (cached on their source)."""
    cc = compiler()
    harness = harness_source(module)
    flags = (*CFLAGS, "-fPIC", "-shared")
    key = hashlib.sha256("\0".join([module.header, module.source, harness, " ".join(flags),
                                    _version(cc)]).encode()).hexdigest()[:20]
    d = cache_root() / f"{module.name}-{key}"
    so = d / f"lib{module.name}.so"
    if not so.is_file():
        d.parent.mkdir(parents=True, exist_ok=True)
        t = Path(tempfile.mkdtemp(dir=d.parent))
        try:
            for name, text in module.files.items():
                (t / name).write_text(text, encoding="utf-8")
            (t / "harness.c").write_text(harness, encoding="utf-8")
            r = subprocess.run([cc, *flags, "-o", str(t / so.name), str(t / f"{module.name}.c"), str(t / "harness.c"),
                                "-lm"], capture_output=True, text=True, check=False)
            if r.returncode != 0:
                first = next((ln for ln in r.stderr.splitlines() if "error" in ln), r.stderr.strip()[:300])
                raise RunFailed(f"{module.name}.c does not compile with {cc} {' '.join(flags)}: {first}")
            try:
                os.replace(t, d)
            except OSError:  # another process built it meanwhile
                if not so.is_file():
                    raise
        finally:
            shutil.rmtree(t, ignore_errors=True)
    lib = ctypes.CDLL(str(so))
    out = Library(module, so, lib)
    size = out.function("sizeof", ctypes.c_long, [ctypes.c_int])
    item = 4 if module.precision == "float32" else 8
    if size(0) != item * module.n_params or size(1) != item * (module.n_state + module.n_signals):
        raise RunFailed(f"{module.name}: the C structs ({size(0)}, {size(1)} bytes) differ from the arrays "
                        f"({module.n_params}, {module.n_state} + {module.n_signals} entries of {item} bytes)")
    return out
