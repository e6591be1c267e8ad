"""Sweeps: many runs of one base scenario with some key paths varied.

A sweep names a base scenario, its controllers, fixed overrides and what varies: as a file
(TOML, :mod:`linmotor.sweeps.schema`) read by :func:`load`, or in Python as
``Sweep(base=..., vary=[...], ...)`` with the file's keys as arguments. Either way the same code
validates it and every case it expands to (each case is the base scenario with ``--set``-style
overrides, built exactly as ``linmotor validate`` would) before anything runs.
:func:`linmotor.sweeps.runner.run` maps the (case, controller) runs through a process pool or a
Dask cluster into a resumable SQLite store (:mod:`linmotor.sweeps.store`). See docs/sweeps.md.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from pydantic import ValidationError

from ..scenarios import ScenarioError

__all__ = ["Case", "Sweep", "SweepError", "flatten", "load", "load_text", "plugin_dir", "scenario_text", "set_line"]


class SweepError(ScenarioError):
    """A sweep (a file, or the arguments of :class:`Sweep`) is wrong; the message names the file,
    key and value (exit code 2)."""


@dataclass(frozen=True)
class Case:
    """One case of a sweep: the base scenario with ``overrides`` (fixed ``[set]`` + ``params``)."""

    index: int
    params: dict          # varied key path -> value
    overrides: dict       # every override of the case (the fixed ones, then params)
    scenario_hash: str    # sha256 of the resolved scenario (linmotor show), 20 hex digits
    scenario: str         # the scenario's name


@dataclass(frozen=True, init=False)
class Sweep:
    """A validated sweep: its cases and the controllers run on each.

    ``Sweep(base=..., vary=[...], ...)`` takes the keys of a sweep file (docs/sweeps.md) as
    arguments: ``vary`` is a list of dicts with the keys of ``[[vary]]`` entries, ``set`` the fixed
    overrides (``{"duration": 2.0}``), and ``name``, ``description``, ``controllers``, ``design``,
    ``samples``, ``seed``, ``metrics`` as in a file. It checks them and every case they expand to
    exactly as :func:`load_text` checks a file (a file is built through this constructor), and
    raises :class:`SweepError` with the same one-line messages, which begin with ``source``.
    ``sweep_dir`` is the directory a relative ``base`` file is found in (a sweep file's own
    directory; default: the working directory); more than ``max_cases`` cases are refused before
    one is drawn.
    """

    name: str
    source: str           # label of the sweep in messages (its file)
    base: str             # the base scenario: a built-in name or a file path (found from sweep_dir)
    base_text: str        # its TOML text (shipped to the workers, which may be other machines)
    plugin_dir: str | None  # where the base's ``plugins`` are found first (its file's directory)
    controllers: tuple
    cases: tuple
    paths: tuple          # the varied key paths, in order
    fixed: dict           # the [set] overrides, flattened to key paths
    metrics: tuple        # metrics of the report (figures, worst cases)
    config: object        # the SweepCfg
    labels: dict          # each varied key path's name and unit, as an axis says it ("payload [kg]")

    def __init__(self, base: str, vary: list, *, name: str | None = None, description: str = "",
                 controllers: list | None = None, design: str = "grid", samples: int | None = None,
                 seed: int = 0, set: dict | None = None, metrics: list | None = None,  # noqa: A002 - the file's key
                 source: str = "<sweep>", sweep_dir: Path | None = None, max_cases: int = 1_000_000):
        keys = {"name": name, "description": description, "base": base, "controllers": controllers,
                "design": design, "samples": samples, "seed": seed, "vary": vary}
        if set is not None:
            keys["set"] = set
        if metrics is not None:
            keys["metrics"] = metrics
        for field, value in _expand(_config(keys, source), source, sweep_dir, max_cases).items():
            object.__setattr__(self, field, value)

    def __repr__(self) -> str:
        return (f"Sweep({self.name!r}: base {self.base!r}, {len(self.cases)} cases x "
                f"{len(self.controllers)} controllers ({', '.join(self.controllers)}), "
                f"varied {', '.join(self.paths)})")

    def runs(self) -> list[tuple]:
        """Every (case, controller) of the sweep."""
        return [(c, k) for c in self.cases for k in self.controllers]


#: scalar metrics of a run's record (``run --json``) that a sweep can report and tune
METRICS = ("e_max_um", "e_rms_um", "e_final_um", "e_rms_final_um", "e_meas_max_um", "e_meas_rms_um",
           "e_meas_final_um", "e_meas_rms_final_um", "u_rms", "u_peak", "saturated_fraction", "chattering")


def flatten(d: dict, prefix: str = "") -> dict:
    """Nested tables as dotted key paths: ``{"sim": {"Ts": 1e-4}}`` -> ``{"sim.Ts": 1e-4}``."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            out.update(flatten(v, key))
        else:
            out[key] = v
    return out


def _toml_value(v) -> str:
    import tomli_w

    return tomli_w.dumps({"v": v})[4:].strip()


def set_line(overrides: dict) -> str:
    """``--set`` options that reproduce a case: ``--set plant.motor.payload=3.5 ...``."""
    import shlex

    return " ".join(f"--set {shlex.quote(f'{k}={_toml_value(v)}')}" for k, v in overrides.items())


def _fmt(v) -> str:
    return _toml_value(v) if not isinstance(v, str) else repr(v)


def _base_spec(base: str, sweep_dir: Path | None) -> str:
    """A built-in name stays a name; a relative file path is relative to the sweep file."""
    from .. import scenarios

    p = Path(base)
    if base in scenarios.builtin_names() and not p.exists():
        return base
    if sweep_dir is not None and not p.is_absolute() and (p.suffix == ".toml" or "/" in base):
        q = sweep_dir / p
        if q.exists() or not p.exists():
            return str(q)
    return base


def plugin_dir(spec: str) -> str | None:
    """The directories of a base scenario file and of its bases (where its ``plugins`` are found,
    joined by ``os.pathsep``), None for a built-in."""
    p = Path(spec)
    if not p.is_file():
        return None
    from ..scenarios.extends import resolved

    try:
        return resolved(spec).plugin_dir
    except ValueError:  # the base's own error is reported where it is loaded
        return str(p.resolve().parent)


def scenario_text(spec: str) -> str:
    """A scenario's TOML text, self-contained (an ``extends`` chain merged in): what the workers of
    a sweep or a tuning study read from a temporary file, possibly on another machine. ``spec`` is
    a built-in name or a file path; SweepError when it cannot be read."""
    return _resolved(spec).text


def _resolved(spec: str):
    """The base scenario's text (see :func:`scenario_text`) and :func:`plugin_dir`, from one reading."""
    from ..scenarios.extends import resolved

    try:
        return resolved(spec)
    except ValueError as exc:
        raise SweepError(str(exc)) from None


def _lookup(resolved: dict, path: str, scenario=None):
    """The base scenario's value at a key path (controllers[NAME] and [i] accepted), or None."""
    node = resolved
    keys = path.split(".")
    for i, k in enumerate(keys):
        idx = None
        if k.endswith("]") and "[" in k:
            k, _, rest = k.partition("[")
            idx = rest[:-1].strip("'\"")
        if not isinstance(node, dict) or k not in node:
            return None
        node = node[k]
        if idx is not None:
            if not isinstance(node, list):
                return None
            if idx.lstrip("-").isdigit():
                j = int(idx)
                if not -len(node) <= j < len(node):
                    return None
                node = node[j]
            else:
                hit = [e for e in node if isinstance(e, dict) and e.get("name") == idx]
                if not hit:
                    return None
                node = hit[0]
                if keys[i + 1 : i + 2] == ["params"] and len(keys) == i + 3 and scenario is not None:
                    p = node.get("params", {})
                    if keys[-1] in p:
                        return p[keys[-1]]
                    return getattr(scenario.controller(idx), keys[-1], None)  # the preset's default
    return node


def _pydantic_message(exc: ValidationError, source: str) -> str:
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])  # a typo explains what is missing
    loc = "".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in err["loc"]).lstrip(".") or "(top level)"
    if err["type"] == "extra_forbidden":
        msg = "unknown key (accepted are the keys listed in docs/sweeps.md)"
    elif err["type"] == "missing":
        msg = "required key is missing"
    else:
        msg = err["msg"]
    got = "" if err["type"] == "missing" else f"; got {err.get('input')!r}"
    return f"{source}: {loc}: {msg}{got}"


def _check(cfg, source: str) -> None:
    from .schema import KINDS

    seen = set()
    for i, v in enumerate(cfg.vary):
        where = f"{source}: vary[{i}] ({v.path})"
        given = [k for k in KINDS if getattr(v, k) is not None]
        if len(given) != 1:
            what = "no values or distribution is given" if not given else f"{' and '.join(given)} are both given"
            raise SweepError(f"{where}: {what}: accepted is exactly one of {', '.join(KINDS)}")
        kind = given[0]
        if v.path in seen:
            raise SweepError(f"{where}: path appears twice: accepted is one [[vary]] per key path")
        seen.add(v.path)
        if v.path in cfg.set:
            raise SweepError(f"{where}: path is also in [set]: accepted is either fixed or varied")
        val = getattr(v, kind)
        if kind in ("uniform", "loguniform", "integers"):
            lo, hi = val
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise SweepError(f"{where}: {kind} = {val!r} is an empty or invalid range: "
                                 "accepted is [low, high] with finite low < high")
            if kind == "loguniform" and lo <= 0:
                raise SweepError(f"{where}: loguniform = {val!r} is invalid: accepted is 0 < low < high")
        if kind == "normal":
            mean, std = val
            if not (math.isfinite(mean) and math.isfinite(std)) or std <= 0:
                raise SweepError(f"{where}: normal = {val!r} is invalid (scale {std!r}): "
                                 "accepted is [mean, std] with std > 0")
        if v.points is not None and (v.points < 2 or kind not in ("uniform", "loguniform", "normal")):
            raise SweepError(f"{where}: points = {v.points!r} is invalid: accepted is an integer >= 2, "
                             "with uniform, loguniform or normal")
        if cfg.design == "grid" and kind in ("uniform", "loguniform", "normal") and v.points is None:
            raise SweepError(f"{where}: {kind} on a grid needs points = N (grid values), "
                             "or a design random, lhs or sobol")
        if v.relative and kind not in ("values", "uniform", "normal", "loguniform", "choice"):
            raise SweepError(f"{where}: relative = true is invalid with {kind}: accepted with values, "
                             "uniform, normal, loguniform or choice")
    for m in cfg.metrics:
        if m not in METRICS and not m.endswith(("_e_max_um", "_e_rms_um")):
            raise SweepError(f"{source}: metrics: {m!r} is invalid: accepted are {', '.join(METRICS)} "
                             "or a window's <window>_e_max_um / <window>_e_rms_um")
    if cfg.design == "grid":
        if cfg.samples is not None:
            raise SweepError(f"{source}: samples = {cfg.samples!r} is invalid with design = 'grid' "
                             "(the grid is every combination): accepted is no samples, or a design "
                             "random, lhs or sobol")
    else:
        if cfg.samples is None or cfg.samples < 1:
            raise SweepError(f"{source}: samples = {cfg.samples!r} is invalid with design = "
                             f"{cfg.design!r}: accepted is an integer >= 1")
        if cfg.design == "sobol" and cfg.samples & (cfg.samples - 1):
            lo = 1 << (cfg.samples.bit_length() - 1)
            raise SweepError(f"{source}: samples = {cfg.samples} is invalid with design = 'sobol': accepted "
                             f"is a power of 2 (a Sobol' sequence is balanced only then), e.g. {lo} or {2 * lo}")


def _config(keys: dict, source: str):
    """The SweepCfg of a sweep's keys; SweepError naming the first wrong key."""
    from .schema import SweepCfg

    try:
        cfg = SweepCfg.model_validate(keys)
    except ValidationError as exc:
        raise SweepError(_pydantic_message(exc, source)) from None
    _check(cfg, source)
    return cfg


def _expand(cfg, source: str, sweep_dir: Path | None, max_cases: int) -> dict:
    """The fields of the Sweep of ``cfg``: the base scenario and every case, each validated."""
    from .. import scenarios
    from ..scenarios.keys import label
    from .design import axis_length, count, draw

    fixed = flatten(cfg.set)
    spec = _base_spec(cfg.base, sweep_dir)
    try:
        base = scenarios.load(spec, fixed)
    except ScenarioError as exc:
        raise SweepError(f"{source}: base = {cfg.base!r} with [set]: {exc}") from None
    names = cfg.controllers if cfg.controllers is not None else [c.name for c in base.controllers]
    if not names:
        raise SweepError(f"{source}: controllers = [] is invalid: accepted is a non-empty list of "
                         f"controllers of {base.name!r} ({', '.join(c.name for c in base.controllers)})")
    if len(set(names)) != len(names):
        raise SweepError(f"{source}: controllers: a controller is named twice")
    for n in names:
        try:
            base.controller(n)
        except ScenarioError as exc:
            raise SweepError(f"{source}: controllers: {exc}") from None

    resolved = base.config.model_dump(mode="python")
    paths = tuple(v.path for v in cfg.vary)
    factors = []
    for i, v in enumerate(cfg.vary):
        b = _lookup(resolved, v.path, base)
        if v.relative:
            if isinstance(b, bool) or not isinstance(b, (int, float)):
                raise SweepError(f"{source}: vary[{i}] ({v.path}): relative = true needs a number in the base "
                                 f"scenario; got {b!r}")
        factors.append(b if v.relative else None)

    n_cases = count(cfg)
    if n_cases > max_cases:  # refused before a single case is drawn
        what = (f"samples = {cfg.samples!r}" if cfg.design != "grid" and cfg.samples is not None
                else f"the grid of {' x '.join(str(axis_length(v)) for v in cfg.vary)} values")
        raise SweepError(f"{source}: {what} makes {n_cases} cases, too many: accepted is at most {max_cases} (each "
                         "case is validated and stored; split the study into several sweeps)")
    points = draw(cfg)
    for i, path in enumerate(paths):  # a key path that does not exist is the entry's fault, not a case's
        try:
            x = points[0][i] if factors[i] is None else points[0][i] * factors[i]
            scenarios.load_config(spec, {**fixed, path: x})
        except ScenarioError as exc:
            msg = str(exc)
            if "does not exist" in msg:
                raise SweepError(f"{source}: vary[{i}].path: {msg.split(': ', 1)[-1]}") from None
    if len(points) > max_cases:
        raise SweepError(f"{source}: {len(points)} cases is too many: accepted is at most {max_cases}")
    cases = []
    window_names: set = set()
    for i, p in enumerate(points):
        params = {}
        for path, x, f in zip(paths, p, factors):
            params[path] = x * f if f is not None else x
            if isinstance(params[path], float) and isinstance(f, int) and not isinstance(f, bool):
                params[path] = float(params[path])
        overrides = {**fixed, **params}
        try:
            s = scenarios.load(spec, overrides)
        except ScenarioError as exc:
            what = ", ".join(f"{k}={_fmt(x)}" for k, x in params.items())
            raise SweepError(f"{source}: case {i} ({what}): {exc}") from None
        digest = hashlib.sha256(scenarios.to_toml(s.config).encode()).hexdigest()[:20]
        cases.append(Case(i, params, overrides, digest, s.name))
        if len(window_names) < 1000:
            window_names |= {w.name for w in s.reference.windows(s.duration)} | {w.name for w in s.windows}
    for m in cfg.metrics:
        if m not in METRICS and m.rsplit("_e_", 1)[0] not in window_names:
            known = ", ".join(f"{w}_e_max_um" for w in sorted(window_names)) or "none: the base has no windows"
            raise SweepError(f"{source}: metrics: {m!r} is invalid: {m.rsplit('_e_', 1)[0]!r} is not a window of "
                             f"the base scenario's runs; accepted are {', '.join(METRICS)} or a window's metric "
                             f"({known})")
    name = cfg.name or (Path(source).stem if source not in ("<sweep>", "<stdin>") else base.name)
    shipped = _resolved(spec)
    return {"name": name, "source": source, "base": spec, "base_text": shipped.text,
            "plugin_dir": shipped.plugin_dir, "controllers": tuple(names), "cases": tuple(cases), "paths": paths,
            "fixed": fixed, "metrics": tuple(cfg.metrics), "config": cfg,
            "labels": {p: label(base.config, p) for p in paths}}


def load_text(text: str, source: str = "<sweep>", sweep_dir: Path | None = None, max_cases: int = 1_000_000) -> Sweep:
    """Validate a sweep file's text and every case it expands to (see :class:`Sweep`)."""
    from ..scenarios.source import check_keys

    try:
        check_keys(text, source, "a sweep file")
    except ValueError as exc:
        raise SweepError(str(exc)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise SweepError(f"{source}: is nested too deeply to be a sweep file") from None
    _config(data, source)  # a missing, unknown or mistyped key is named as the file's, before Python's own check
    return Sweep(**data, source=source, sweep_dir=sweep_dir, max_cases=max_cases)


def builtin_sweep_names() -> list[str]:
    """Names of the sweeps shipped with the package (``linmotor sweep NAME``)."""
    from importlib import resources

    d = resources.files("linmotor.sweeps").joinpath("builtin")
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml")) if d.is_dir() else []


def sweep_description(name: str) -> str:
    """The ``description`` of a built-in sweep, read without expanding it (``linmotor list``)."""
    from importlib import resources

    text = resources.files("linmotor.sweeps").joinpath("builtin", f"{name}.toml").read_text(encoding="utf-8")
    desc = tomllib.loads(text).get("description", "")
    return desc if isinstance(desc, str) else ""


def load(path: str | Path, max_cases: int = 1_000_000) -> Sweep:
    """Read and validate a sweep file (or a built-in sweep by name) and every case it expands to."""
    from ..files import read_text

    p = Path(path)
    if not p.exists() and str(path) in builtin_sweep_names():
        from importlib import resources

        text = resources.files("linmotor.sweeps").joinpath("builtin", f"{path}.toml").read_text(encoding="utf-8")
        return load_text(text, f"{path} (built-in)", None, max_cases)
    if not p.exists():
        names = builtin_sweep_names()
        raise SweepError(f"{path}: no such file: accepted is a sweep file"
                         + (f" or a built-in sweep ({', '.join(names)})" if names else ""))
    try:
        text = read_text(path, "a TOML sweep file", 64 * 1024**2)
    except ValueError as exc:
        raise SweepError(str(exc)) from None
    return load_text(text, str(path), p.resolve().parent, max_cases)
