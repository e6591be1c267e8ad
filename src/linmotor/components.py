"""One declaration per component: the field specs, their checks, and the registry of world-side
components the scenario schema and builders read.

A component is a frozen dataclass whose fields carry their description in the field's
metadata, written once with :func:`spec` (a controller declares its parameters the same way:
:mod:`linmotor.control.parameters`)::

    @register("force", "friction")
    @dataclass(frozen=True)
    class Friction(ForceTerm):
        fc: float = field(metadata=spec("N", ge=0.0, force=True))
        vs: float = field(default=0.1, metadata=spec("m/s", gt=0.0))

From that one declaration:

* :func:`check_fields` (called by the dataclass's ``__post_init__``) checks every declared range
  with :mod:`linmotor.validate`, so a library user gets the same ValueError as a scenario file;
* :mod:`linmotor.scenarios.schema` generates the scenario table of the component (pydantic,
  strict, unknown keys forbidden), with ``choices`` as accepted strings and ``limit`` as the
  bounds a scenario file may not exceed (the sanity bounds such as 1 km for a length);
* :mod:`linmotor.scenarios.build` builds it generically, ``cls(**values)``, first with the values
  as written (so an error quotes the file) and then, for a scenario in ``units = "V"``, with every
  field declared ``force=True`` multiplied by the motor's ``kf``.

Kinds: ``"force"`` and ``"reference"`` are open (any number of type tags, the scenario's
``type = "..."`` picks one; plugins add more, see :data:`ENTRY_POINTS`); the others are the fixed
tables of a scenario (``"encoder"``, ``"actuator"``, ``"sim"``, ``"flexible"``, ``"amplifier"``,
``"external"``, ``"init_filter"``), one class each. A kind's base class declares itself
(:func:`base_of`) with the hooks the registry calls; the registry knows no component class.

This module imports nothing of the package but :mod:`linmotor.validate`, and neither numba nor
pydantic: plant modules import it at start-up.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from . import validate as V

__all__ = ["BUILTIN_MODULES", "ENTRY_POINTS", "Entry", "Spec", "base_of", "check_fields", "describe", "entries",
           "entry", "field_specs", "is_boolean", "is_optional", "load_builtins", "load_entry_points", "load_group",
           "register", "spec", "tag_of", "version"]

#: entry-point groups of installed plugins: each entry names a module whose import registers
#: components (with :func:`register`), or a function that does
ENTRY_POINTS = {"force": "linmotor.forces", "reference": "linmotor.references"}

#: the kinds with many type tags (a scenario's ``type`` key) and the fixed tables
OPEN_KINDS = ("force", "reference")
FIXED_KINDS = ("encoder", "actuator", "sim", "flexible", "amplifier", "external", "init_filter")


@dataclass(frozen=True)
class Spec:
    """What one field is: unit, accepted range, whether it is a force, how a scenario writes it."""

    unit: str | None = None
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    #: a force [N] (or a force per unit: N/m, N/(m/s)): multiplied by kf in a scenario in volts.
    #: A controller's parameter with ``force=True`` is in units of the plant input it commands (V,
    #: V/m, ...: a design in newtons divided by kf); a controller is never rescaled, since its input
    #: is in volts whatever the scenario's units
    force: bool = False
    #: accepted strings
    choices: tuple | None = None
    #: an integer (checked with validate.integer, minimum ``ge``)
    integer: bool = False
    #: element type of a sequence field (float or int)
    item: type | None = None
    #: bounds of the scenario schema only (pydantic Field keywords: ge, le, gt, lt)
    limit: dict | None = None
    #: bounds of each element of a sequence in the scenario schema
    item_limit: dict | None = None
    #: inf (and the schema's inf) accepted
    inf: bool = False
    #: a key of the scenario table (False: a library-only field)
    scenario: bool = True
    #: checked by check_fields (False: the class checks it itself)
    check: bool = True
    #: what the field is, in a few words (the generated parameter tables print it)
    doc: str = ""


def spec(unit: str | None = None, **kw) -> dict:
    """Field metadata: ``field(default=..., metadata=spec("N", ge=0.0, force=True))``."""
    return {"linmotor": Spec(unit=unit, **kw)}


def field_specs(cls) -> list[tuple[dataclasses.Field, Spec]]:
    """The init fields of a dataclass with their :class:`Spec` (a field without metadata: a plain Spec)."""
    return [(f, f.metadata.get("linmotor", Spec())) for f in dataclasses.fields(cls) if f.init]


def _accepted(s: Spec) -> str:
    parts = []
    if s.ge is not None:
        parts.append(f">= {s.ge:g}")
    if s.gt is not None:
        parts.append(f"> {s.gt:g}")
    if s.le is not None:
        parts.append(f"<= {s.le:g}")
    if s.lt is not None:
        parts.append(f"< {s.lt:g}")
    return " and ".join(parts)


def check_value(name: str, value, s: Spec):
    """``value`` of field ``name`` checked against its spec: the checked value, or ValueError."""
    if s.choices is not None and not (s.integer and not isinstance(value, str)):
        return V.choice(name, value, s.choices)
    if s.integer:
        lo = int(s.ge) if s.ge is not None else 0
        v = V.integer(name, value, minimum=lo)
        if s.le is not None and v > s.le:
            raise ValueError(f"{name} = {v!r} is invalid: accepted is an integer from {lo} to {int(s.le)}")
        return v
    if s.item is not None:
        a = V.finite_array(name, value)
        if s.item is int and not all(float(x).is_integer() for x in a):
            raise ValueError(f"{name} = {value!r} is invalid: accepted is a list of integers")
        return tuple(s.item(x) for x in a)
    if s.inf:
        if isinstance(value, (bool, str, bytes)) or not isinstance(value, (int, float)) or math.isnan(value):
            V.finite(name, value)  # the standard message for a non-number
        v = float(value)
        if not _in_bounds(v, s):
            raise ValueError(f"{name} = {value!r} is invalid: accepted is a number {_accepted(s)} (inf included)")
        return v
    v = V.finite(name, value)
    lo = s.gt if s.gt is not None else s.ge
    hi = s.lt if s.lt is not None else s.le
    if lo is not None and hi is not None:
        return V.in_range(name, value, lo, hi, lo_open=s.gt is not None, hi_open=s.lt is not None)
    if s.gt == 0.0 and hi is None:
        return V.positive(name, value)
    if s.ge == 0.0 and hi is None:
        return V.nonnegative(name, value)
    if not _in_bounds(v, s):
        raise ValueError(f"{name} = {value!r} is invalid: accepted is a finite number {_accepted(s)}")
    return v


def _in_bounds(v: float, s) -> bool:
    """Whether ``v`` meets every bound (ge, gt, le, lt) the spec ``s`` declares."""
    return ((s.ge is None or v >= s.ge) and (s.gt is None or v > s.gt) and (s.le is None or v <= s.le)
            and (s.lt is None or v < s.lt))


def _annotation(f: dataclasses.Field) -> list[str]:
    """The parts of a field's annotation (``float | None``: ``["float", "None"]``)."""
    ann = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    return [p.strip() for p in ann.split("|")]


def is_optional(f: dataclasses.Field) -> bool:
    """Whether the field accepts None (annotated ``X | None``, or None by default)."""
    return f.default is None or "None" in _annotation(f)


def is_boolean(f: dataclasses.Field) -> bool:
    """Whether the field is annotated ``bool``."""
    return "bool" in _annotation(f)


def check_fields(obj) -> None:
    """Check every field of the frozen dataclass ``obj`` that its spec checks (in field order); a
    field annotated ``bool`` is true or false, a field annotated ``X | None`` may be None."""
    for f, s in field_specs(type(obj)):
        if not s.check or f.metadata.get("linmotor") is None:
            continue
        value = getattr(obj, f.name)
        if value is None and is_optional(f):
            continue  # an optional field left out
        if is_boolean(f):
            object.__setattr__(obj, f.name, V.boolean(f.name, value))
            continue
        out = check_value(f.name, value, s)
        if s.integer or s.item is not None:
            object.__setattr__(obj, f.name, out)


#: the keys every table of an open kind has besides its fields: a field may not take them
RESERVED = {"force": {"type": "the key that picks the term"},
            "reference": {"type": "the key that picks the reference",
                          "init_filter": "the table of the initialization filter around it"}}


def _check_reserved(kind: str, cls) -> None:
    for f, s in field_specs(cls):
        why = RESERVED.get(kind, {}).get(f.name)
        if why is not None and s.scenario:
            raise ValueError(f"{cls.__name__}.{f.name} is invalid: {f.name!r} is a key of every {kind} table "
                             f"({why}); accepted is a field of another name")


@dataclass(frozen=True)
class Entry:
    """A registered component: its kind, type tag, class and how it is built from its fields."""

    kind: str
    tag: str
    cls: type
    #: ``factory(**fields) -> object``; the class itself by default
    factory: Callable | None = None
    description: str = ""

    def make(self, **values):
        """The component of these field values, its ``built()`` hook called (a force law compiles
        its law there, so that a law that does not compile is an error of the table that names it)."""
        obj = (self.factory or self.cls)(**values)
        hook = getattr(obj, "built", None)
        if callable(hook):
            hook()
        return obj


_REGISTRY: dict[str, dict[str, Entry]] = {k: {} for k in OPEN_KINDS + FIXED_KINDS}
_version = 0
#: kind -> (the class its components subclass, what one is called in a message)
_BASES: dict[str, tuple[type, str]] = {}


def base_of(kind: str, what: str):
    """Class decorator: every component registered as ``kind`` is a subclass of this class
    (``what`` names one in the message, "a force term"). The class may give two hooks the
    registry calls: a classmethod ``check_declaration()`` when a subclass is registered (ValueError
    for a declaration it cannot run) and a method ``built()`` when a scenario builds one."""
    if kind not in _REGISTRY:
        raise ValueError(f"kind = {kind!r} is invalid: accepted is one of {', '.join(_REGISTRY)}")

    def deco(cls):
        _BASES[kind] = (cls, what)
        return cls

    return deco


def _base(kind: str, cls: type) -> tuple[type, str] | None:
    """The base class of ``kind``. The built-in modules declare the bases: for a class of another
    package they are imported first (a built-in module being imported registers its own classes
    after the base it declares, and must not start importing the others halfway)."""
    if kind not in _BASES and not cls.__module__.startswith("linmotor."):
        load_builtins()
    return _BASES.get(kind)


def register(kind: str, tag: str, *, factory: Callable | None = None, description: str = ""):
    """Class decorator: register a frozen dataclass as component ``tag`` of ``kind``.

    ``factory(**fields)`` builds the object a scenario gets (default: the class). A kind with a
    declared base (:func:`base_of`: a force term is a :class:`linmotor.plant.forces.ForceTerm`)
    takes its subclasses only, and the base's ``check_declaration()`` runs on the class here. A
    reference is a :class:`linmotor.reference.Reference` (or has a factory that returns one).
    """
    if kind not in _REGISTRY:
        raise ValueError(f"kind = {kind!r} is invalid: accepted is one of {', '.join(_REGISTRY)}")
    if not (isinstance(tag, str) and tag.isidentifier() and tag == tag.lower()):
        raise ValueError(f"type tag {tag!r} is invalid: accepted is a lower-case identifier (cogging_table)")

    def deco(cls):
        global _version
        if not dataclasses.is_dataclass(cls):
            raise ValueError(f"{cls.__name__}: accepted is a dataclass (a component is declared by its fields)")
        base = _base(kind, cls)
        if base is not None and not issubclass(cls, base[0]):
            name = f"{base[0].__module__.rsplit('.', 1)[0]}.{base[0].__qualname__}"
            raise ValueError(f"{cls.__name__}: {base[1]} is a subclass of {name}")
        check = getattr(cls, "check_declaration", None)
        if callable(check):
            check()
        _check_reserved(kind, cls)
        old = _REGISTRY[kind].get(tag)
        if old is not None and (old.cls.__module__, old.cls.__qualname__) != (cls.__module__, cls.__qualname__):
            raise ValueError(f"{kind} type {tag!r} is registered twice ({old.cls.__qualname__} and "
                             f"{cls.__qualname__})")
        if kind in FIXED_KINDS and _REGISTRY[kind] and old is None:
            raise ValueError(f"the {kind} table is registered already ({next(iter(_REGISTRY[kind]))})")
        doc = description or (cls.__doc__ or "").strip().split("\n")[0]
        _REGISTRY[kind][tag] = Entry(kind, tag, cls, factory, doc)
        _version += 1
        return cls

    return deco


def version() -> int:
    """Increases with every registration (the schema is generated again when it changes)."""
    return _version


#: the modules that register the built-in components (tests/unit/test_registries.py checks that every
#: module of the package that registers one is here)
BUILTIN_MODULES = ("linmotor.plant.forces", "linmotor.plant.dynamics", "linmotor.plant.sensors",
                   "linmotor.plant.actuator", "linmotor.sim.options", "linmotor.reference.sinusoid",
                   "linmotor.reference.point_to_point", "linmotor.reference.table", "linmotor.reference.init_filter")
_builtins_loaded = False
_entry_points_loaded = False


def load_builtins() -> None:
    """Import the modules of the built-in components (:data:`BUILTIN_MODULES`), once."""
    global _builtins_loaded
    if _builtins_loaded:
        return
    _builtins_loaded = True  # first: a built-in module registering its components comes back here
    import importlib

    for mod in BUILTIN_MODULES:
        importlib.import_module(mod)


def load_entry_points() -> None:
    """Import the built-in component modules and, once, the installed plugins (:data:`ENTRY_POINTS`)."""
    global _entry_points_loaded
    load_builtins()
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for kind, group in ENTRY_POINTS.items():
        load_group(group, kind)


_installed = None  # the installed entry points, read once (each reading scans every distribution)


def _entry_points(group: str):
    global _installed
    if _installed is None:
        from importlib.metadata import entry_points

        _installed = entry_points()
    return _installed.select(group=group)


def load_group(group: str, what: str) -> None:
    """Load every installed entry point of ``group``: import its module, or call the function it
    names. ValueError naming the plugin (``what``: controller, force, ...) if one fails."""
    for ep in _entry_points(group):
        try:
            obj = ep.load()
        except Exception as exc:  # noqa: BLE001 - a broken plugin must not hide the built-ins
            raise ValueError(f"{what} plugin {ep.name!r} ({ep.value}) cannot be loaded: "
                             f"{type(exc).__name__}: {exc}") from None
        if callable(obj) and not isinstance(obj, type):
            obj()


def entries(kind: str) -> dict[str, Entry]:
    """The registered components of ``kind`` by type tag (built-ins and loaded plugins)."""
    load_entry_points()
    return dict(_REGISTRY[kind])


def tag_of(kind: str, cls: type) -> str | None:
    """The type tag ``cls`` is registered under as a ``kind`` (None: not registered)."""
    for tag, e in _REGISTRY[kind].items():
        if e.cls is cls:
            return tag
    return None


def describe(kind: str, obj) -> str:
    """``'spring' (Spring)``: a component's type tag and class, for a message (just the class when
    it is not registered)."""
    cls = obj if isinstance(obj, type) else type(obj)
    tag = tag_of(kind, cls)
    return cls.__name__ if tag is None else f"{tag!r} ({cls.__name__})"


def entry(kind: str, tag: str | None = None) -> Entry:
    """One registered component (a fixed table: the only one of its kind)."""
    es = entries(kind)
    if tag is None:
        return next(iter(es.values()))
    if tag not in es:
        raise ValueError(f"{kind} type = {tag!r} is invalid: accepted is one of {', '.join(sorted(es))}")
    return es[tag]
