"""Deferred numba compilation: kernels are declared at import, numba is imported on first use.

Modules that define compiled kernels write ``from ..jit import njit`` and decorate as with
numba (``@njit(cache=True)``). Until :func:`load` runs, a decorated function is a
:class:`Deferred` placeholder: importing the package, reading a scenario or checking a
controller therefore never imports numba (a ~0.5 s import), so ``linmotor list``,
``show`` and ``validate`` start quickly. :func:`load` (called by the simulation engine before
it runs anything, or on the first call of a placeholder) imports numba, makes every
placeholder a real dispatcher and puts the dispatcher in place of the placeholder in every
linmotor module that holds it, so that numba sees only dispatchers when it compiles one
kernel that calls another. After :func:`load`, ``njit`` is numba's own decorator.

numba's on-disk cache keys a kernel on its own source file only, yet a cached kernel holds the
code of every kernel it calls and the constants it folded (layout indices, kernel codes, status
codes). :func:`load` therefore points numba's cache (``NUMBA_CACHE_DIR``, unless the user set it)
at a directory named by a digest of the modules listed in :data:`COMPILED_MODULES`
(:func:`cache_dir`): a change to any of them starts a fresh cache instead of running stale
machine code.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
from pathlib import Path

__all__ = ["COMPILED_MODULES", "Deferred", "cache_dir", "load", "loaded", "module_file", "njit", "resolve"]

_PACKAGE = Path(__file__).resolve().parent

#: the modules the cached compiled code depends on, the key of its cache: every module that declares
#: a kernel (a function decorated with njit or cfunc) and every module of the package those import,
#: directly or through another (their layouts, codes and kernels are compiled into the machine code).
#: tests/unit/test_compiled_key.py walks the imports and fails when one is missing.
COMPILED_MODULES = (
    "linmotor.bounds", "linmotor.components", "linmotor.jit", "linmotor.kernels", "linmotor.layout",
    "linmotor.validate",
    "linmotor.control.arc", "linmotor.control.base", "linmotor.control.dob", "linmotor.control.friction_shape",
    "linmotor.control.linear", "linmotor.control.padob", "linmotor.control.pid", "linmotor.control.projection",
    "linmotor.control.registry",
    "linmotor.gantry.contour_law", "linmotor.gantry.hframe", "linmotor.gantry.loop",
    "linmotor.plant.codes", "linmotor.plant.dynamics", "linmotor.plant.forces", "linmotor.plant.kernel",
    "linmotor.plant.law_call", "linmotor.plant.rigid_kernel",
    "linmotor.reference.base",
    "linmotor.sim.loop", "linmotor.sim.status",
)

_pending: list["Deferred"] = []
_numba = None


class Deferred:
    """A kernel waiting for numba: calling it (or reading an attribute) loads numba first."""

    def __init__(self, fn, args, kw):
        self.py_func = fn
        self._args, self._kw = args, kw
        self._dispatcher = None
        self.__name__, self.__qualname__ = fn.__name__, fn.__qualname__
        self.__module__, self.__doc__ = fn.__module__, fn.__doc__

    def _make(self):
        if self._dispatcher is None:
            self._dispatcher = _numba.njit(*self._args, **self._kw)(self.py_func)
        return self._dispatcher

    @property
    def dispatcher(self):
        load()
        return self._dispatcher

    def __call__(self, *args, **kw):
        return self.dispatcher(*args, **kw)

    def __getattr__(self, name):
        return getattr(self.dispatcher, name)

    def __repr__(self):
        state = "compiled" if self._dispatcher is not None else "deferred"
        return f"<{state} kernel {self.__module__}.{self.__qualname__}>"


def njit(*args, **kw):
    """``numba.njit`` with the same arguments, deferred until :func:`load` (see the module doc)."""
    if _numba is not None:
        return _numba.njit(*args, **kw)
    if len(args) == 1 and callable(args[0]) and not kw:  # bare @njit
        d = Deferred(args[0], (), {})
        _pending.append(d)
        return d

    def deco(fn):
        d = Deferred(fn, args, kw)
        _pending.append(d)
        return d

    return deco


def module_file(module: str) -> Path:
    """The source file of a module of the package (``linmotor.plant.kernel``: ``plant/kernel.py``)."""
    parts = module.split(".")[1:]
    f = _PACKAGE.joinpath(*parts).with_suffix(".py") if parts else _PACKAGE / "__init__.py"
    return f if f.is_file() else _PACKAGE.joinpath(*parts, "__init__.py")


def _digest(modules=COMPILED_MODULES) -> str:
    """A digest of the names and bytes of ``modules`` (a missing file counts as such)."""
    h = hashlib.sha256()
    for m in sorted(modules):
        f = module_file(m)
        h.update(m.encode() + b"\0" + (f.read_bytes() if f.is_file() else b"(missing)") + b"\0")
    return h.hexdigest()[:16]


def _writable(d: Path) -> bool:
    try:
        d.mkdir(parents=True, exist_ok=True)
        probe = d / f".probe-{os.getpid()}"
        probe.touch()
        probe.unlink()
        return True
    except OSError:
        return False


def cache_dir() -> Path | None:
    """The numba cache directory of this version of the compiled code (None: numba's default).

    ``<package>/__pycache__/numba-<digest>`` when the package directory is writable, else
    ``$XDG_CACHE_HOME/linmotor/numba-<digest>`` (``~/.cache``); the caches of other digests
    beside it are removed.
    """
    name = f"numba-{_digest()}"
    home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "linmotor"
    for parent in (_PACKAGE / "__pycache__", home):
        d = parent / name
        if _writable(d):
            for old in parent.glob("numba-*"):
                if old.name != name and old.is_dir():
                    shutil.rmtree(old, ignore_errors=True)
            return d
    return None


def loaded() -> bool:
    """Whether numba has been imported by :func:`load`."""
    return _numba is not None


def load() -> None:
    """Import numba and swap every pending placeholder for its dispatcher (idempotent)."""
    global _numba
    if _numba is not None and not _pending:
        return
    if _numba is None:
        if "NUMBA_CACHE_DIR" not in os.environ:
            d = cache_dir()
            if d is not None:
                os.environ["NUMBA_CACHE_DIR"] = str(d)
        import numba

        _numba = numba
    made = {id(d): d._make() for d in _pending}
    _pending.clear()
    for name, mod in list(sys.modules.items()):
        if mod is None or not (name == "linmotor" or name.startswith("linmotor.")):
            continue
        ns = getattr(mod, "__dict__", {})
        for key, val in list(ns.items()):
            if type(val) is Deferred and id(val) in made:
                ns[key] = made[id(val)]
            elif type(val) is Deferred:
                ns[key] = val._make()


def resolve(fn):
    """The dispatcher of a placeholder (loading numba), or ``fn`` itself."""
    return fn.dispatcher if type(fn) is Deferred else fn
