"""The scenario file schema (TOML), validated with pydantic, generated from the registered components.

Every table forbids unknown keys (a typo is an error) and every field is typed strictly
(a string where a number belongs is an error). The force terms (``[[plant.forces]]``), the
references (``[reference]``) and the fixed tables (``[encoder]``, ``[actuator]``, ``[sim]``,
``[plant.flexible]``, ``[plant.amplifier]``, ``[plant.external]``, ``[reference.init_filter]``)
are generated from the components' field declarations (:mod:`linmotor.components`): the keys are
the fields, the defaults theirs, ``choices`` become the accepted strings and each field's ``limit``
the bounds a file may not exceed. A ``[[controllers]]`` entry's ``params`` are typed the same
way by the fields of its preset's class, once the entry has named its preset (:func:`params_model`).
Values are range-checked when the objects are built (:mod:`linmotor.scenarios.build`), by the
components themselves. The models are generated again when a plugin registers a component
(:func:`models`), a preset's ``params`` when a plugin registers presets; ``ScenarioCfg``,
``PlantCfg``, ``ForceCfg`` and ``ReferenceCfg`` are the current ones. See docs/scenarios.md for the full layout.
"""

# no `from __future__ import annotations`: the generated models' annotations are evaluated here
import dataclasses
import re
import types as _types
from typing import Annotated, Any, Literal, Optional, Union

from pydantic import (BaseModel, BeforeValidator, ConfigDict, WrapValidator, Field, TypeAdapter, ValidationInfo, create_model,
                      field_validator)
from pydantic_core import InitErrorDetails, PydanticCustomError, ValidationError
from typing_extensions import TypedDict

from .. import components as C
from ..bounds import LENGTH, SPEED
from ..control import registry
from ..plant import Motor


class _Strict(BaseModel):
    # strict: a string is not a number, a boolean is not a number; NaN and inf are no values
    # (but where a field says so: actuator.u_max = inf means no saturation)
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


#: the window names the references make themselves
BUILTIN_WINDOWS = ("constant_speed",)

Length = Annotated[float, Field(ge=-LENGTH, le=LENGTH)]
#: a scenario or controller name: printable (no control characters), not only blanks
NAME = r"^[^\x00-\x1f\x7f]*[^\s\x00-\x1f\x7f][^\x00-\x1f\x7f]*$"
PosLength = Annotated[float, Field(gt=0.0, le=LENGTH)]
#: a reference's angular frequency [rad/s]: 1e6 rad/s is 160 kHz, far above any sample rate here
Omega = Annotated[float, Field(le=1e6)]
#: a module name of the scenario's ``plugins`` key
PLUGIN = r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$"

_BASE = {"float": float, "int": int, "str": str, "bool": bool, "tuple": list, "list": list}


def _count_or_choice(s: C.Spec):
    """An integer within the spec's bounds or one of its strings (``substeps``: 1, 2, ... or 'auto'),
    with one message for both."""
    lo = {k: v for k, v in (("ge", s.ge), ("le", s.le)) if v is not None}
    accepted = " or ".join(repr(c) for c in s.choices) + " or an integer" + (
        f" >= {int(s.ge)}" if s.ge is not None else "") + (f" <= {int(s.le)}" if s.le is not None else "")

    def one_message(value, handler):
        try:
            return handler(value)
        except ValidationError:
            raise PydanticCustomError("count_or_choice", "is invalid: accepted is " + accepted) from None

    return Annotated[Union[Literal[tuple(s.choices)], Annotated[int, Field(**lo)]], WrapValidator(one_message)]


def _annotation(cls, f: dataclasses.Field, s: C.Spec):
    """The pydantic type of a dataclass field from its annotation (a string) and its spec."""
    ann = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    parts = [p.strip() for p in ann.split("|")]
    optional = "None" in parts
    base = [p for p in parts if p != "None"]
    if base == ["int", "str"] and s.integer and s.choices is not None:  # a count or a named choice
        t = _count_or_choice(s)
        return Optional[t] if optional else t
    if len(base) != 1 or base[0] not in _BASE:
        raise ValueError(f"{cls.__qualname__}.{f.name}: annotation {ann!r} is not a scenario type; accepted are "
                         "float, int, str, bool, tuple (with spec(item=...)) and X | None")
    kind = base[0]
    extra = {"allow_inf_nan": True} if s.inf else {}
    if s.choices is not None:
        t = Literal[tuple(s.choices)]
    elif kind in ("tuple", "list"):
        item = s.item or float
        t = list[Annotated[item, Field(**s.item_limit)]] if s.item_limit else list[item]
    elif s.integer or kind == "int":
        t = int
    else:
        t = _BASE[kind]
    lim = dict(s.limit or {}, **extra)
    if lim and s.choices is None and kind not in ("tuple", "list"):
        t = Annotated[t, Field(**lim)]
    return Optional[t] if optional else t


def table(cls, name: str, tag: str | None = None, extra: dict | None = None) -> type:
    """The strict pydantic model of a registered dataclass's scenario fields (``type`` first with a tag)."""
    fields: dict[str, Any] = {}
    if tag is not None:
        fields["type"] = (Literal[tag], ...)
    for f, s in C.field_specs(cls):
        if not s.scenario:
            continue
        if f.default is not dataclasses.MISSING:
            d = list(f.default) if isinstance(f.default, tuple) else f.default
        elif f.default_factory is not dataclasses.MISSING:
            d = f.default_factory()
        else:
            d = ...
        fields[f.name] = (_annotation(cls, f, s), d)
    fields.update(extra or {})
    return _named(create_model(name, __base__=_Strict, __doc__=cls.__doc__, __module__=__name__, **fields))


def _named(model: type) -> type:
    # a top-level name of this module (module __getattr__ finds it): configurations pickle
    model.__qualname__ = model.__name__
    model.__module__ = __name__
    return model


def _camel(tag: str) -> str:
    return "".join(p.capitalize() for p in tag.split("_"))


class MotorCfg(_Strict):
    """Mover: ``mass`` and ``viscous`` in the plant's units (see PlantCfg.units)."""

    mass: float
    viscous: float = Motor.viscous
    payload: float = Motor.payload  # kg, always SI
    kf: float = Motor.kf            # N/V
    ke: Optional[float] = None       # V/(m/s): with R, adds B = kf*ke/R
    R: Optional[float] = None        # ohm


def _ident(name: str) -> str:
    return "".join(p[:1].upper() + p[1:] for p in re.split(r"[^A-Za-z0-9]+", name) if p)


def _unknown_keys(preset: str, accepted: list):
    """A before-validator of a preset's ``params``: an unknown key is an error at its own key that
    names the accepted ones (the message of :func:`linmotor.control.registry.make`)."""
    def check(value):
        if isinstance(value, dict):  # name: the loader says that the entry's name names the controller
            bad = [k for k in value if k not in accepted and k != "name"]
            if bad:
                raise ValidationError.from_exception_data("params", [InitErrorDetails(
                    type=PydanticCustomError("unknown_parameter", f"parameter {k!r} is invalid for {preset}: "
                                                                  f"accepted are {', '.join(accepted)}"),
                    loc=(k,), input=value[k]) for k in bad])
        return value

    return check


def params_model(p: "registry.Preset"):
    """The typed ``params`` table of a preset (None: a factory's preset, which declares no fields).

    A dict of the keys as written (a TypedDict: no defaults filled in), each typed by its field's
    annotation and spec as a world-side table's fields are (a field without a spec: any value, the
    class checks it); an unknown key is an error naming the accepted ones."""
    fields = p.parameters()
    if not fields:
        return None
    types = {}
    for f in fields:
        s = f.metadata.get("linmotor")
        if s is not None and not s.scenario:
            continue
        types[f.name] = _annotation(p.cls, f, s) if s is not None else Any
    td = TypedDict(f"{_ident(p.name)}Params", {**types, "name": Any}, total=False)
    td.__pydantic_config__ = _Strict.model_config
    return Annotated[td, BeforeValidator(_unknown_keys(p.name, list(types)))]


_ADAPTERS: dict = {}


def params_adapter(preset: str) -> TypeAdapter | None:
    """The validator of the preset's ``params`` (None: an unknown preset, which the builder names, or
    one that declares no fields), made when a file first names the preset."""
    key = (preset, registry.version())
    if key not in _ADAPTERS:
        p = registry.presets().get(preset)
        model = params_model(p) if p is not None else None
        _ADAPTERS[key] = TypeAdapter(model) if model is not None else None
    return _ADAPTERS[key]


class ControllerCfg(_Strict):
    """One controller: a preset name (see ``linmotor list``) and parameter overrides.

    The ``params`` of a preset whose class declares its fields are typed by those fields
    (:func:`params_model`); those of any other preset are checked by its factory. They stay the
    keys as written (the preset's defaults are the class's business)."""

    name: Annotated[str, Field(min_length=1, max_length=100, pattern=NAME)]
    preset: Optional[str] = None     # defaults to name
    params: dict[str, Any] = {}

    @field_validator("params")
    @classmethod
    def _typed(cls, v: dict, info: ValidationInfo) -> dict:
        preset = info.data.get("preset") or info.data.get("name")
        adapter = params_adapter(preset) if isinstance(preset, str) else None
        return v if adapter is None else adapter.validate_python(v)


class WindowCfg(_Strict):
    name: Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=64)]
    t0: float
    t1: float

    @field_validator("name")
    @classmethod
    def _not_builtin(cls, v: str) -> str:
        if v in BUILTIN_WINDOWS:
            raise ValueError(f"{v!r} is the name of a window the reference makes itself; accepted is another name")
        return v


def _union(models: list):
    if len(models) == 1:
        return models[0]
    return Annotated[Union[tuple(models)], Field(discriminator="type")]


def _generate() -> _types.SimpleNamespace:
    """Every model of the scenario file, from the components registered now."""
    ns = _types.SimpleNamespace(MotorCfg=MotorCfg, ControllerCfg=ControllerCfg, WindowCfg=WindowCfg)
    fixed = {k: C.entry(k) for k in C.FIXED_KINDS}
    for k, e in fixed.items():
        if k != "init_filter":
            setattr(ns, _camel(k) + "Cfg", table(e.cls, _camel(k) + "Cfg"))
    ns.InitFilterCfg = table(fixed["init_filter"].cls, "InitFilterCfg")
    ns.forces = {}
    for tag, e in C.entries("force").items():
        ns.forces[tag] = table(e.cls, _camel(tag) + "Cfg", tag)
    ns.references = {}
    for tag, e in C.entries("reference").items():
        ns.references[tag] = table(e.cls, _camel(tag) + "Cfg", tag,
                                   {"init_filter": (Optional[ns.InitFilterCfg], None)})
    ns.ForceCfg = _union(list(ns.forces.values()))
    ns.ReferenceCfg = _union(list(ns.references.values()))
    ns.tags = frozenset(ns.forces) | frozenset(ns.references)

    PlantCfg = create_model(
        "PlantCfg", __base__=_Strict,
        __doc__="""``units = "N"``: forces in N, mass in kg, viscous in N/(m/s). ``units = "V"``: the
    DCARC paper's normalized units (forces in V, mass in V/(m/s^2), viscous in V/(m/s)),
    converted to SI with ``motor.kf``.""",
        units=(Literal["N", "V"], "N"),
        motor=(MotorCfg, ...),
        forces=(list[ns.ForceCfg], []),
        external=(ns.ExternalCfg, ns.ExternalCfg()),
        x0=(Length, 0.0),
        v0=(Annotated[float, Field(ge=-SPEED, le=SPEED)], 0.0),
        flexible=(Optional[ns.FlexibleCfg], None),
        amplifier=(Optional[ns.AmplifierCfg], None),
    )
    ns.PlantCfg = _named(PlantCfg)

    class ScenarioCfg(_Strict):
        # modules that register controller presets or components (code that is not installed as a plugin)
        plugins: list[Annotated[str, Field(pattern=PLUGIN)]] = []
        name: Annotated[str, Field(min_length=1, max_length=200, pattern=NAME)]
        description: str = ""
        paper: Optional[Literal["dcarc", "padob"]] = None
        duration: float
        sim: ns.SimCfg = ns.SimCfg()
        plant: PlantCfg
        encoder: ns.EncoderCfg = ns.EncoderCfg()
        actuator: ns.ActuatorCfg = ns.ActuatorCfg()
        reference: ns.ReferenceCfg
        controllers: list[ControllerCfg] = Field(min_length=1)
        windows: list[WindowCfg] = []

        @field_validator("windows")
        @classmethod
        def _unique_windows(cls, v: list) -> list:
            names = [w.name for w in v]
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise ValueError(f"window name {dup[0]!r} appears twice; accepted are distinct names")
            return v

    ns.ScenarioCfg = _named(ScenarioCfg)
    ns.by_name = {m.__name__: m for m in vars(ns).values() if isinstance(m, type) and issubclass(m, BaseModel)}
    ns.by_name.update({m.__name__: m for m in [*ns.forces.values(), *ns.references.values()]})
    return ns


_current: tuple[int, _types.SimpleNamespace] | None = None


def models() -> _types.SimpleNamespace:
    """The scenario models of the components registered now (generated again after a registration)."""
    global _current
    C.load_entry_points()
    if _current is None or _current[0] != C.version():
        _current = (C.version(), _generate())
    return _current[1]


def union_tags() -> frozenset:
    """The type tags of the force terms and references (pydantic puts them in an error's location)."""
    return models().tags


_GENERATED = ("ScenarioCfg", "PlantCfg", "ForceCfg", "ReferenceCfg", "EncoderCfg", "ActuatorCfg", "SimCfg",
              "FlexibleCfg", "AmplifierCfg", "ExternalCfg", "InitFilterCfg")


def __getattr__(name: str):
    if name in _GENERATED:
        return getattr(models(), name)
    if name.endswith("Cfg") and not name.startswith("_"):
        m = models().by_name.get(name)
        if m is not None:
            return m
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
