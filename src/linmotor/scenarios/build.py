"""From a validated scenario configuration to the objects the engine runs."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path



from .. import components as C
from ..control import registry
from ..plant import Motor, Plant
from ..sim import SimOptions
from ..plant.stage import Stage
from ..errors import ScenarioError
from . import schema as S


@contextmanager
def at(source: str, path: str):
    """Re-raise a builder's ValueError with the file and key path in front."""
    try:
        yield
    except ScenarioError:
        raise
    except ValueError as exc:
        raise ScenarioError(f"{source}: {path}: {exc}") from None


def _values(cfg, skip=("type",)) -> dict:
    """A validated table's values as the component's keywords (lists as tuples)."""
    out = {}
    for k in type(cfg).model_fields:
        if k in skip:
            continue
        v = getattr(cfg, k)
        out[k] = tuple(v) if isinstance(v, list) else v
    return out


def _scaled(cls, values: dict, k: float) -> dict:
    """``values`` with every field declared a force (``spec(force=True)``) multiplied by ``k``."""
    out = dict(values)
    for f, s in C.field_specs(cls):
        if s.force and out.get(f.name) is not None:
            v = out[f.name]
            out[f.name] = tuple(a * k for a in v) if isinstance(v, tuple) else v * k
    return out


def build_component(entry: C.Entry, cfg, scale: float = 1.0, skip=("type",)):
    """The component of a validated table: built with the values as written (so that an error
    quotes the file), then, with ``scale != 1`` (a scenario in volts), with its forces scaled."""
    values = _values(cfg, skip)
    obj = entry.make(**values)
    if scale != 1.0:
        obj = entry.make(**_scaled(entry.cls, values, scale))
    return obj


def build_plant(cfg, source: str) -> Plant:
    m = cfg.motor
    with at(source, "plant.motor.kf"):
        from .. import validate

        validate.positive("kf", m.kf)
    scale = m.kf if cfg.units == "V" else 1.0  # force units -> N
    with at(source, "plant.motor"):
        from .. import validate

        validate.positive("mass", m.mass)  # before unit scaling, so the message shows the file's value
        validate.nonnegative("viscous", m.viscous)
        viscous = m.viscous * scale
        if m.ke is not None or m.R is not None:
            if m.ke is None or m.R is None:
                raise ValueError("ke and R must be given together (B = kf*ke/R)")
            viscous += Motor.viscous_from_emf(m.kf, m.ke, m.R)
        motor = Motor(mass=m.mass * scale, payload=m.payload, kf=m.kf, viscous=viscous)
    terms = []
    forces = C.entries("force")
    for i, f in enumerate(cfg.forces):
        with at(source, f"plant.forces[{i}] ({f.type})"):
            terms.append(build_component(forces[f.type], f, scale))
    with at(source, "plant.external"):
        ext = build_component(C.entry("external"), cfg.external, scale)
    dyn = {}
    for key in ("flexible", "amplifier"):
        if getattr(cfg, key) is not None:
            with at(source, f"plant.{key}"):
                dyn[key] = build_component(C.entry(key), getattr(cfg, key))
    with at(source, "plant"):
        return Plant(motor=motor, forces=tuple(terms), external=ext, x0=cfg.x0, v0=cfg.v0, **dyn)


def build_reference(cfg, source: str):
    with at(source, f"reference ({cfg.type})"):
        ref = build_component(C.entry("reference", cfg.type), cfg, skip=("type", "init_filter"))
    if cfg.init_filter is not None:
        with at(source, "reference.init_filter"):
            ref = C.entry("init_filter").make(inner=ref, **_values(cfg.init_filter))
    return ref


def build_stage(cfg, source: str) -> Stage:
    plant = build_plant(cfg.plant, source)
    with at(source, "encoder"):
        enc = build_component(C.entry("encoder"), cfg.encoder)
    with at(source, "actuator"):
        act = build_component(C.entry("actuator"), cfg.actuator)
    return Stage(plant=plant, encoder=enc, actuator=act)


def build_options(cfg, source: str) -> SimOptions:
    with at(source, "sim"):
        opt = build_component(C.entry("sim"), cfg.sim)
    for key in ("flexible", "amplifier"):  # the plant's fastest dynamics against Ts and the RK4 step
        d = getattr(cfg.plant, key)
        if d is not None:
            obj = build_component(C.entry(key), d)
            with at(source, f"plant.{key}"):
                obj.check_sampling(opt.Ts, opt.Ts / opt.finest_substeps)
    return opt


def _is_file(module, local: Path) -> bool:
    """Whether the imported ``module`` is the file (or package) ``local``."""
    want = {local.resolve(), local.parent.resolve()} if local.name == "__init__.py" else {local.resolve()}
    found = [getattr(module, "__file__", None), *(getattr(module, "__path__", None) or [])]
    return any(f and Path(f).resolve() in want for f in found)


def _local(module: str, dirs: list) -> Path | None:
    """The file a plugin's top-level name is beside the scenario: ``<dir>/<name>.py`` or a package."""
    top = module.split(".")[0]
    for d in dirs:
        for f in (Path(d) / f"{top}.py", Path(d) / top / "__init__.py"):
            if f.is_file():
                return f
    return None


def _elsewhere(module: str, dirs: list) -> str | None:
    """Where a top-level module of this name is found without ``dirs``: imported already, built in,
    or on the rest of the Python path (a local file of that name would shadow it or be shadowed)."""
    import importlib.machinery
    import sys

    top = module.split(".")[0]
    if top in sys.modules:
        m = sys.modules[top]
        return "already imported from " + str(getattr(m, "__file__", None) or "the interpreter")
    if top in sys.builtin_module_names:
        return "built into Python"
    skip = {Path(d).resolve() for d in dirs}
    rest = [p for p in sys.path if isinstance(p, str) and Path(p or ".").resolve() not in skip]
    spec = importlib.machinery.PathFinder.find_spec(top, rest)
    if spec is None:
        return None
    return "on the Python path at " + str(spec.origin or (list(spec.submodule_search_locations or []) or [top])[0])


def import_plugins(plugins, source: str, here: str | None = None) -> None:
    """Import the modules of a scenario's ``plugins`` list before the file is validated, so that the
    components they register are in the schema; a malformed list is left to the validation.

    ``plugins``: module names, looked for in ``here`` first, or the loader's entries (each looked for
    beside the file that declares it, or in ``here`` when given: directories joined by ``os.pathsep``),
    then on the Python path. A module of the same name as one found elsewhere (imported already, such
    as ``json``, or installed, such as ``control``) is an error: one of the two would be used silently.
    """
    import os
    import re

    with at(source, "installed plugins"):
        C.load_entry_points()
    names = [getattr(m, "module", m) for m in plugins] if isinstance(plugins, list) else None
    if names is None or not all(isinstance(m, str) and re.match(S.PLUGIN, m) for m in names):
        return
    for i, (entry, mod) in enumerate(zip(plugins, names)):
        declared = getattr(entry, "declared_in", source)
        where = here if here is not None else getattr(entry, "directory", None)
        dirs = [d for d in where.split(os.pathsep) if d] if where else []
        label = f"plugins[{i}]" + ("" if declared == source else f" (set in {declared}, which {source} extends)")
        local = _local(mod, dirs)
        if local is not None:
            other = _elsewhere(mod, dirs)
            if other is not None and not (other.startswith("already") and _is_file(
                    __import__("sys").modules[mod.split(".")[0]], local)):
                raise ScenarioError(
                    f"{source}: {label}: {mod!r} is invalid: the file {local} has the name of a module "
                    f"{other}, so one of the two would be used in place of the other; accepted is a module "
                    "name of its own (rename the file and the entry, e.g. to my_law)")
        try:
            registry.load_plugin(mod, dirs)
        except ValueError as exc:
            looked = f"beside {declared} ({', '.join(dirs)}), then on the Python path" if dirs else \
                "on the Python path"
            raise ScenarioError(f"{source}: {label}: {exc}; looked for {looked}") from None


def build_controllers(cfg, source: str, only=None) -> tuple:
    """The scenario's controllers, in file order; ``only`` (names): just those, the other entries
    neither built nor checked (an unknown name is a ScenarioError naming the accepted ones)."""
    out = []
    seen = set()
    names = [c.name for c in cfg.controllers]
    for n in only or ():
        if n not in names:
            raise ScenarioError(f"controller = {n!r} is invalid for scenario {cfg.name!r}: accepted is one of "
                                + ", ".join(names))
    for i, c in enumerate(cfg.controllers):
        if c.name in seen:
            raise ScenarioError(f"{source}: controllers[{i}].name: {c.name!r} appears twice")
        seen.add(c.name)
        if only is not None and c.name not in only:
            continue
        with at(source, f"controllers[{i}] ({c.name})"):
            params = dict(c.params)
            params.setdefault("name", c.name)
            out.append(registry.make(c.preset or c.name, **params))
    return tuple(out)
