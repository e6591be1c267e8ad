"""Deferred numba compilation: kernels are declared at import, numba is imported on first use.

Modules that define compiled kernels write ``from ..jit import njit`` and decorate as with
numba (``@njit(cache=True)``). Until :func:`load` runs, a decorated function is a
:class:`Deferred` placeholder: importing the package, reading a scenario or checking a
controller therefore never imports numba (a ~0.5 s import), so ``linmotor list``,
``show`` and ``validate`` start quickly. :func:`load` (called by the simulation engine before
it runs anything, or on the first call of a placeholder) imports numba, makes every
placeholder a real dispatcher and puts the dispatcher in place of the placeholder in every
linmotor module that holds it, so that numba sees only dispatchers when it compiles one
kernel that calls another. After :func:`load`, ``njit`` makes the dispatcher at once.

Each dispatcher is numba's; its on-disk cache loads a cached kernel on the kernel's first call
(or, for a kernel declared with signatures, when the dispatcher is made) without refreshing
numba's typing and target contexts first, which numba's own loader does and which costs a run's
start-up about half a second (:func:`_cache_class`).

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
_CACHE = None  # the cache class of the kernels (_cache_class), made for the first cached kernel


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
            self._dispatcher = _dispatcher(self.py_func, self._args, self._kw)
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


def _cache_class():
    """numba's on-disk cache of a kernel, loading a cached kernel without first refreshing numba's
    typing and target contexts.

    numba's ``Cache.load_overload`` refreshes the target context before it reads the cache: it
    installs every registry of typing and lowering, importing ``numba.np.linalg``,
    ``numba.np.arraymath`` (and with it ``scipy.linalg``), the typed containers and the rest,
    about half a second on this machine, once per process. Loading machine code compiled before
    needs none of it, only numba's runtime (NRT), which this initializes; a cache miss compiles,
    and numba's compiler refreshes both contexts itself (``numba.core.compiler.CompilerBase``).
    Where numba's internals differ from these, numba's own loader runs."""
    from numba.core.caching import FunctionCache
    from numba.core.runtime import nrt

    class LoadAsCompiled(FunctionCache):
        def load_overload(self, sig, target_context):
            guard = getattr(self, "_guard_against_spurious_io_errors", None)
            load = getattr(self, "_load_overload", None)
            initialize = getattr(getattr(nrt, "rtsys", None), "initialize", None)
            if guard is None or load is None or initialize is None:
                return super().load_overload(sig, target_context)
            initialize(target_context)
            with guard():
                return load(sig, target_context)
        # None returned if the `with` block swallows an exception (as numba's own loader)

    return LoadAsCompiled


def _dispatcher(fn, args, kw):
    """``numba.njit(*args, **kw)(fn)``, its cache (``cache=True``) the one of :func:`_cache_class`.

    Signatures given (eager compilation) are compiled, or loaded from the cache, here, and further
    compilation disabled, as numba's decorator does."""
    global _CACHE
    kw = dict(kw)
    cache = kw.pop("cache", False)
    sigs = args[0] if args else kw.pop("signature_or_function", None)
    if sigs is not None and not isinstance(sigs, list):
        sigs = [sigs]
    disp = _numba.njit(**kw)(fn)
    if cache:
        if _CACHE is None:
            _CACHE = _cache_class()
        disp._cache = _CACHE(disp.py_func)
    if sigs is not None:
        from numba.core import typeinfer

        with typeinfer.register_dispatcher(disp):
            for sig in sigs:
                disp.compile(sig)
            disp.disable_compile()
    return disp


def njit(*args, **kw):
    """``numba.njit`` with the same arguments, deferred until :func:`load` (see the module doc)."""
    if _numba is not None:
        if len(args) == 1 and callable(args[0]) and not kw:  # bare @njit
            return _dispatcher(args[0], (), {})
        return lambda fn: _dispatcher(fn, args, kw)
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


#: what runs once numba is imported, before anything is compiled (see :func:`when_loaded`)
_when_loaded: list = []


def when_loaded(fn) -> None:
    """Call ``fn()`` as soon as numba is imported by :func:`load` (at once if it is already): for what
    compiled code refers to and must exist before a compilation types it (law_call's intrinsic)."""
    if _numba is not None:
        fn()
    else:
        _when_loaded.append(fn)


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
                if "numba" in sys.modules:  # imported before us: numba read its configuration then
                    from numba.core import config as _config

                    _config.reload_config()
        import numba

        _numba = numba
        while _when_loaded:
            _when_loaded.pop(0)()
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
