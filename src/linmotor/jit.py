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
"""

from __future__ import annotations

import sys

__all__ = ["Deferred", "load", "loaded", "njit", "resolve"]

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


def loaded() -> bool:
    """Whether numba has been imported by :func:`load`."""
    return _numba is not None


def load() -> None:
    """Import numba and swap every pending placeholder for its dispatcher (idempotent)."""
    global _numba
    if _numba is not None and not _pending:
        return
    if _numba is None:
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
