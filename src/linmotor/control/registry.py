"""Named controller presets: the names used in scenario files and on the command line.

A preset is a factory ``f(**params) -> Controller`` with default parameters; a scenario's
``[[controllers]]`` entry names a preset and may override its parameters. Modules that
define controllers register their presets with :func:`preset` (a class and its default
parameters) or :func:`register` (any factory) when imported; every module of the package
:mod:`linmotor.control` is imported on first use (the built-in controllers are the modules
found there), then the installed plugins (:data:`ENTRY_POINTS`).
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

from .base import Controller

_PRESETS: dict[str, "Preset"] = {}
_loaded = False
_version = 0


@dataclass(frozen=True)
class Preset:
    """A registered preset: its factory and, for a class registered with :func:`preset`, the class
    and the parameter values the preset gives it (the class's field specs declare the parameters)."""

    name: str
    factory: Callable[..., Controller]
    description: str
    cls: type | None = None
    defaults: dict = field(default_factory=dict)

    def parameters(self) -> list:
        """The scenario parameters of the preset's class: its dataclass fields but ``name`` (a
        factory's preset has none it declares)."""
        if self.cls is None or not dataclasses.is_dataclass(self.cls):
            return []
        return [f for f in dataclasses.fields(self.cls) if f.init and f.name != "name"]


def register(name: str, factory: Callable[..., Controller], description: str, *, cls: type | None = None,
             defaults: dict | None = None) -> None:
    """Register a preset under ``name`` (names are unique)."""
    global _version
    if name in _PRESETS and _PRESETS[name].description != description:
        raise ValueError(f"controller preset {name!r} is registered twice")
    _PRESETS[name] = Preset(name, factory, description, cls, dict(defaults or {}))
    _version += 1


def version() -> int:
    """Increases with every registration (the scenario schema is generated again when it changes)."""
    return _version


def preset(name: str, cls: type, description: str, **defaults) -> None:
    """Register ``cls`` under ``name`` with default parameters: the factory builds
    ``cls(name=name, **defaults, **overrides)``; ``cls`` is a :class:`Controller` subclass."""
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise ValueError(f"preset {name!r}: {getattr(cls, '__qualname__', repr(cls))} is invalid: accepted is a "
                         "subclass of linmotor.control.base.Controller")
    accepted = [f.name for f in dataclasses.fields(cls)] if dataclasses.is_dataclass(cls) else None

    def factory(**params):
        unknown = sorted(set(params) - set(accepted)) if accepted is not None else []
        if unknown:
            raise ValueError(f"parameter {unknown[0]!r} is invalid for {name}: accepted are "
                             + ", ".join(a for a in accepted if a != "name"))  # name is the entry's
        return cls(**{"name": name, **defaults, **params})

    factory.__doc__ = f"{name}: {description}"
    register(name, factory, description, cls=cls, defaults=defaults)


#: the entry-point group of installed controller plugins: each entry names a module whose import
#: registers presets (with :func:`preset` or :func:`register`), or a function that does
ENTRY_POINTS = "linmotor.controllers"


def builtin_modules() -> list[str]:
    """The modules of the package :mod:`linmotor.control` (a listing of its directory)."""
    import pkgutil
    from pathlib import Path

    package = __name__.rpartition(".")[0]
    return [f"{package}.{m.name}" for m in pkgutil.iter_modules([str(Path(__file__).parent)])]


def _load() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        for mod in builtin_modules():
            importlib.import_module(mod)
        from ..components import load_group

        load_group(ENTRY_POINTS, "controller")


def load_plugin(module: str, search=None) -> None:
    """Import a module that registers presets (a scenario's ``plugins`` entry); ``search`` is a
    directory, or a list of them, looked in first (the scenario file's), for this import only:
    ``sys.path`` is as before afterwards. ValueError naming the module if it fails."""
    import sys

    _load()
    dirs = [search] if isinstance(search, str) else list(search or ())
    added = [d for d in dirs if d not in sys.path]
    sys.path[:0] = added
    try:
        importlib.import_module(module)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - any failure of the user's module is one line
        raise ValueError(f"{module!r} cannot be imported: {type(exc).__name__}: {exc}") from None
    finally:
        for d in added:
            if d in sys.path:
                sys.path.remove(d)


def presets() -> dict[str, Preset]:
    """All registered presets by name."""
    _load()
    return dict(_PRESETS)


def make(preset: str, **params) -> Controller:
    """Build the preset ``preset`` with parameter overrides (``name=`` renames it).

    Raises ValueError naming the preset and the accepted names, or the bad parameter.
    """
    _load()
    if preset not in _PRESETS:
        raise ValueError(
            f"controller = {preset!r} is invalid: accepted is one of " + ", ".join(sorted(_PRESETS))
        )
    try:
        return _PRESETS[preset].factory(**params)
    except TypeError as exc:  # unknown keyword
        raise ValueError(f"controller {preset!r}: {exc}") from None


def parameters(controller: Controller) -> dict:
    """Every parameter of a built controller (its dataclass fields but ``name``), TOML-ready.

    Tuples become lists; a field left at None is omitted (None is its default: TOML has no null).
    """
    if not dataclasses.is_dataclass(controller):
        return {}
    out = {}
    for f in dataclasses.fields(controller):
        if f.name == "name" or not f.init:
            continue
        v = getattr(controller, f.name)
        if v is None:
            continue
        if dataclasses.is_dataclass(v):
            continue  # a nested description is rebuilt from the flat parameters
        out[f.name] = list(v) if isinstance(v, tuple) else v
    return out
