"""Gantry scenario files: two ``[[axes]]`` (X, then Y), their arrangement, a 2-D ``[path]`` and the
gantry's ``[[controllers]]`` (each axis's controller by name, and a contour loop or none).

Each axis table has the one-axis scenario's ``plant``, ``encoder``, ``actuator`` and ``controllers``
tables (validated by the same generated models and built by the same builders), and ``stator_mass``
[kg]: the mass of the axis's stator and base, carried by the axis below it. ``arrangement``:

* ``"stacked"`` (the DCARC paper's gantry, X on top of Y): Y carries the whole X axis, so Y's
  moving mass gains X's mover, payload and stator (:func:`carried_mass`); X's force reacts on Y's
  carriage at right angles to Y's motion and enters neither axis's equation;
* ``"split"``: each axis carries only itself (X moves the tool, Y the work).

A gantry controller entry ``{ name, axes = "PID", contour = { kp, ki, kd, mass_x, mass_y } }`` runs
the axis controller named ``axes`` (default: the entry's name) on both axes, with the cross-coupled
contour loop of :mod:`linmotor.gantry.contour_law` when ``contour`` is given.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

from pydantic import Field, ValidationError, create_model

from .. import validate as V
from ..errors import ScenarioError
from ..scenarios import schema as S
from ..scenarios.build import at, build_controllers, build_stage
from ..scenarios.overrides import parse_value, set_key
from ..scenarios.validation import first_error
from ..sim import SimOptions
from ..sim.engine import check as check_run
from .builtin import builtin_dir, builtin_names, description, is_gantry
from .path import Blended, Circle, Ellipse, Figure8, Path as GPath, Polyline, TablePath
from .sim import ContourLoop, GantryResult, HFrame, Sync, axis_references, simulate_gantry, simulate_hframe

ARRANGEMENTS = ("stacked", "split", "dual-drive")
#: the axes of each arrangement, in file order
AXIS_NAMES = {"stacked": ("X", "Y"), "split": ("X", "Y"), "dual-drive": ("X", "Y1", "Y2")}
PATH_TYPES = ("circle", "line", "ellipse", "figure8", "table")


def _read(spec: str) -> tuple[dict, str]:
    """(TOML data, source label) of a gantry built-in name or a file path."""
    from ..files import read_text
    from ..scenarios.source import MAX_BYTES, parse

    p = Path(spec)
    if spec in builtin_names() and not p.exists():
        return parse((builtin_dir() / f"{spec}.toml").read_text(encoding="utf-8"), spec), f"{spec} (built-in)"
    try:
        text = read_text(spec, "a TOML scenario file", MAX_BYTES)
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    return parse(text, str(p)), str(p)


def _models():
    ns = S.models()
    strict = ns.ControllerCfg.__base__  # the schema's strict base model (no unknown keys, strict types)
    Pos = Annotated[float, Field(gt=0.0)]
    init = (Optional[ns.InitFilterCfg], None)
    circle = create_model("CirclePathCfg", __base__=strict, type=(Literal["circle"], ...), radius=(Pos, ...),
                          speed=(Pos, ...), center=(list[float], [0.0, 0.0]), start_angle=(float, 0.0),
                          direction=(Literal["ccw", "cw"], "ccw"), accel=(Optional[Pos], None), init_filter=init)
    line = create_model("LinePathCfg", __base__=strict, type=(Literal["line"], ...), points=(list[list[float]], ...),
                        speed=(Pos, ...), accel=(Pos, ...), corners=(Literal["sharp", "blended"], "sharp"),
                        radius=(Optional[Pos], None),
                        laps=(Annotated[int, Field(ge=1)], 1), init_filter=init)
    smooth = dict(speed=(Pos, ...), center=(list[float], [0.0, 0.0]), start_angle=(float, 0.0),
                  direction=(Literal["ccw", "cw"], "ccw"), accel=(Optional[Pos], None), init_filter=init)
    ellipse = create_model("EllipsePathCfg", __base__=strict, type=(Literal["ellipse"], ...), a=(Pos, ...),
                           b=(Pos, ...), **smooth)
    figure8 = create_model("Figure8PathCfg", __base__=strict, type=(Literal["figure8"], ...), a=(Pos, ...), **smooth)
    table = create_model("TablePathCfg", __base__=strict, type=(Literal["table"], ...), file=(str, ...),
                         init_filter=init)
    path = Annotated[Union[circle, line, ellipse, figure8, table], Field(discriminator="type")]
    contour = create_model("ContourCfg", __base__=strict, kp=(float, 0.0), ki=(float, 0.0), kd=(float, 0.0),
                           mass_x=(float, 1.0), mass_y=(float, 1.0))
    sync = create_model("SyncCfg", __base__=strict, kp=(float, 0.0), kd=(float, 0.0), mass=(float, 1.0))
    frame = create_model("FrameCfg", __base__=strict, beam_mass=(float, ...), yaw_inertia=(float, ...),
                         rail_spacing=(float, ...), yaw_stiffness=(float, ...), x_mid=(float, 0.0))
    axis = create_model("AxisCfg", __base__=strict, name=(Literal["X", "Y", "Y1", "Y2"], ...),
                        stator_mass=(Annotated[float, Field(ge=0.0)], 0.0), plant=(ns.PlantCfg, ...),
                        encoder=(ns.EncoderCfg, ns.EncoderCfg()), actuator=(ns.ActuatorCfg, ns.ActuatorCfg()),
                        controllers=(Annotated[list[ns.ControllerCfg], Field(min_length=1)], ...))
    ctl = create_model("GantryControllerCfg", __base__=strict,
                       name=(Annotated[str, Field(min_length=1, max_length=100, pattern=S.NAME)], ...),
                       axes=(Optional[str], None), contour=(Optional[contour], None), sync=(Optional[sync], None))
    return create_model(
        "GantryCfg", __base__=strict,
        name=(Annotated[str, Field(min_length=1, max_length=200, pattern=S.NAME)], ...), description=(str, ""),
        paper=(Optional[Literal["dcarc", "padob"]], None), duration=(float, ...),
        arrangement=(Literal[ARRANGEMENTS], "stacked"), sim=(ns.SimCfg, ns.SimCfg()), path=(path, ...),
        axes=(Annotated[list[axis], Field(min_length=2, max_length=3)], ...), frame=(Optional[frame], None),
        controllers=(Annotated[list[ctl], Field(min_length=1)], ...))


def _validate(data: dict, source: str):
    try:
        return _models().model_validate(data)
    except ValidationError as exc:
        err = first_error(exc, source)
        text = str(err)
        for tag in PATH_TYPES:  # the union's tag is no key of the file
            text = text.replace(f"path.{tag}.", "path.").replace(f"path.{tag}:", "path:")
        raise ScenarioError(text) from None


def carried_mass(axis_cfg) -> float:
    """The mass [kg] an axis puts on the axis below it: its mover, payload and stator."""
    m = axis_cfg.plant.motor
    scale = m.kf if axis_cfg.plant.units == "V" else 1.0
    return m.mass * scale + m.payload + axis_cfg.stator_mass


def _carrying(axis_cfg, extra: float):
    """``axis_cfg`` with ``extra`` kg added to its payload (the axes it carries)."""
    m = axis_cfg.plant.motor
    motor = m.model_copy(update={"payload": m.payload + extra})
    return axis_cfg.model_copy(update={"plant": axis_cfg.plant.model_copy(update={"motor": motor})})


def build_path(cfg, source: str) -> tuple[GPath, tuple | None]:
    """The path of a validated ``[path]`` table and its init filter's beta (None: no filter)."""
    with at(source, f"path ({cfg.type})"):
        if cfg.type == "circle":
            p = Circle(radius=cfg.radius, speed=cfg.speed, center=tuple(cfg.center), start_angle=cfg.start_angle,
                       direction=cfg.direction, accel=cfg.accel)
        elif cfg.type == "table":
            here = Path(source.split(" with --set")[0]).parent if "(built-in)" not in source else Path(".")
            f = Path(cfg.file)
            p = TablePath(file=str(f if f.is_absolute() else here / f))
        elif cfg.type in ("ellipse", "figure8"):
            kw = dict(speed=cfg.speed, center=tuple(cfg.center), start_angle=cfg.start_angle, direction=cfg.direction,
                      accel=cfg.accel)
            p = Ellipse(a=cfg.a, b=cfg.b, **kw) if cfg.type == "ellipse" else Figure8(a=cfg.a, **kw)
        elif cfg.corners == "blended":
            if cfg.radius is None or cfg.laps != 1:
                raise ValueError(f"corners = 'blended' with radius = {cfg.radius!r}, laps = {cfg.laps!r} is invalid: "
                                 "accepted is a blend radius [m] and one lap")
            p = Blended(points=tuple(tuple(x) for x in cfg.points), speed=cfg.speed, accel=cfg.accel,
                        radius=cfg.radius)
        else:
            if cfg.radius is not None:
                raise ValueError(f"radius = {cfg.radius!r} is invalid with corners = 'sharp': accepted is no radius "
                                 "(or corners = 'blended')")
            p = Polyline(points=tuple(tuple(x) for x in cfg.points), speed=cfg.speed, accel=cfg.accel,
                         corners=cfg.corners, laps=cfg.laps)
    return p, (None if cfg.init_filter is None else tuple(cfg.init_filter.beta))


@dataclass(frozen=True)
class GantryController:
    """A gantry controller: the axis controller it runs on each axis and its contour loop (or None)."""

    name: str
    axes: str
    contour: ContourLoop | None
    sync: Sync | None = None


@dataclass(frozen=True)
class GantryScenario:
    """A runnable gantry scenario (:func:`load`)."""

    name: str
    description: str
    arrangement: str
    stages: dict            # "X", "Y" (dual-drive: "X", "Y1", "Y2") -> Stage
    axis_controllers: dict  # "X", "Y" -> {name: Controller}
    controllers: tuple      # GantryController
    path: GPath
    references: tuple       # each axis's Reference (X, Y)
    duration: float
    options: SimOptions
    config: object
    frame: HFrame | None = None   # the beam of a dual-drive gantry

    @property
    def axis_names(self) -> tuple:
        return AXIS_NAMES[self.arrangement]

    def controller(self, name: str) -> GantryController:
        for c in self.controllers:
            if c.name == name:
                return c
        raise ScenarioError(f"controller = {name!r} is invalid for scenario {self.name!r}: accepted is one of "
                            + ", ".join(c.name for c in self.controllers))

    def check(self, duration: float | None = None, source: str | None = None) -> None:
        """Raise the ScenarioError a run of any controller would raise before its first sample."""
        src = source or self.name
        d = self.duration if duration is None else duration
        for gc in self.controllers:
            for i, a in enumerate(self.axis_names):
                with at(src, f"controllers[{gc.name}] on axes[{i}] ({a})"):
                    check_run(self.stages[a], self.axis_controllers[a][gc.axes], self.references[i], d, self.options)

    def run(self, controller: str, duration: float | None = None) -> GantryResult:
        gc = self.controller(controller)
        ctl = tuple(self.axis_controllers[a][gc.axes] for a in self.axis_names)
        stages = tuple(self.stages[a] for a in self.axis_names)
        if self.arrangement == "dual-drive":
            return simulate_hframe(stages, ctl, self.path, duration or self.duration, self.options, self.frame,
                                   references=self.references, contour=gc.contour, sync=gc.sync, scenario=self.name,
                                   name=gc.name)
        return simulate_gantry(stages, ctl, self.path, duration or self.duration, self.options,
                               references=self.references, contour=gc.contour, scenario=self.name, name=gc.name)


def load_config(spec: str, overrides: dict | None = None):
    data, source = _read(spec)
    if "extends" in data:
        raise ScenarioError(f"{source}: extends: is invalid in a gantry scenario: accepted is a file with every "
                            "table written out")
    if overrides:
        for path, value in overrides.items():
            resolved = _validate(data, source).model_dump(mode="python")
            set_key(data, resolved, path, parse_value(value) if isinstance(value, str) else value, source)
        source = f"{source} with --set"
    return _validate(data, source), source


def load(spec: str, overrides: dict | None = None) -> GantryScenario:
    """Load, validate, build and check a gantry scenario (built-in name or file path)."""
    cfg, source = load_config(spec, overrides)
    with at(source, "duration"):
        V.positive("duration", cfg.duration)
    names = [a.name for a in cfg.axes]
    want = AXIS_NAMES[cfg.arrangement]
    if names != list(want):
        raise ScenarioError(f"{source}: axes: names {names!r} are invalid for arrangement = {cfg.arrangement!r}: "
                            f"accepted is {', '.join(want)}, in that order")
    frame = None
    if cfg.arrangement == "dual-drive":
        if cfg.frame is None:
            raise ScenarioError(f"{source}: frame: required key is missing (arrangement = 'dual-drive': beam_mass, "
                                "yaw_inertia, rail_spacing, yaw_stiffness, x_mid)")
        with at(source, "frame"):
            frame = HFrame(**cfg.frame.model_dump())
    elif cfg.frame is not None:
        raise ScenarioError(f"{source}: frame: is invalid for arrangement = {cfg.arrangement!r}: accepted only with "
                            "arrangement = 'dual-drive'")
    axes = list(cfg.axes)
    if cfg.arrangement == "stacked":  # Y carries the whole X axis
        axes[1] = _carrying(axes[1], carried_mass(axes[0]))
    stages, actl = {}, {}
    for i, a in enumerate(axes):
        src = f"{source}: axes[{i}] ({a.name})"
        stages[a.name] = build_stage(a, src)
        actl[a.name] = {c.name: c for c in build_controllers(a, src)}
    options = _options(cfg, source)
    path, beta = build_path(cfg.path, source)
    with at(source, "path.init_filter"):
        refs = axis_references(path, beta)
    if cfg.arrangement == "dual-drive":  # both Y drives follow the path's Y
        refs = (refs[0], refs[1], refs[1])
    gcs, seen = [], set()
    for i, c in enumerate(cfg.controllers):
        if c.name in seen:
            raise ScenarioError(f"{source}: controllers[{i}].name: {c.name!r} appears twice")
        seen.add(c.name)
        axis_name = c.axes or c.name
        for j, a in enumerate(want):
            if axis_name not in actl[a]:
                raise ScenarioError(f"{source}: controllers[{i}] ({c.name}).axes: {axis_name!r} is invalid: axes[{j}] "
                                    f"({a}) has no controller of that name; accepted is one of "
                                    + ", ".join(actl[a]))
        contour = None
        if c.contour is not None:
            with at(source, f"controllers[{i}] ({c.name}).contour"):
                contour = ContourLoop(**c.contour.model_dump())
        sync = None
        if c.sync is not None:
            if cfg.arrangement != "dual-drive":
                raise ScenarioError(f"{source}: controllers[{i}] ({c.name}).sync: is invalid for arrangement = "
                                    f"{cfg.arrangement!r}: accepted only with arrangement = 'dual-drive'")
            with at(source, f"controllers[{i}] ({c.name}).sync"):
                sync = Sync(**c.sync.model_dump())
        gcs.append(GantryController(c.name, axis_name, contour, sync))
    sc = GantryScenario(name=cfg.name, description=cfg.description, arrangement=cfg.arrangement, stages=stages,
                        axis_controllers=actl, controllers=tuple(gcs), path=path, references=refs,
                        duration=cfg.duration, options=options, config=cfg, frame=frame)
    sc.check(source=source)
    return sc


def _options(cfg, source: str) -> SimOptions:
    from .. import components as C
    from ..scenarios.build import build_component

    with at(source, "sim"):
        return build_component(C.entry("sim"), cfg.sim)


def to_toml(cfg) -> str:
    """The resolved gantry configuration (defaults filled in) as TOML text (``load`` reads it back)."""
    import tomli_w

    d = cfg.model_dump(mode="python", exclude_none=True)
    return (f"# Gantry scenario {cfg.name!r}, resolved (every default filled in; keys whose default is none are\n"
            "# left out). The layout of every key: docs/gantry.md\n" + tomli_w.dumps(d))


__all__ = ["ARRANGEMENTS", "GantryController", "GantryScenario", "builtin_names", "carried_mass", "description",
           "is_gantry", "load", "load_config", "to_toml"]
