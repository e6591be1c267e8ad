"""A scenario's merged data validated against the schema: the first error as one line naming the
file (and the base of an ``extends`` chain that set the bad key), the key path, the value and
what is accepted."""

from __future__ import annotations

from pydantic import ValidationError

from ..errors import ScenarioError
from . import schema as S


def _file_keys(loc) -> list:
    """A pydantic error location without the unions' tags (reference.sinusoid.omega: the tag
    ``sinusoid`` is no key of the file)."""
    tags = S.union_tags()
    return [x for x in loc if not (isinstance(x, str) and x in tags)]


def _loc(loc) -> str:
    """A pydantic error location as a key path: plant.forces[0].fc."""
    out = ""
    for x in _file_keys(loc):
        out += f"[{x}]" if isinstance(x, int) else (f".{x}" if out else str(x))
    return out or "(top level)"


def _from_base(origin: dict, loc, source: str) -> str:
    """`` (set in BASE, which SOURCE extends)`` when the key path of a pydantic error was set by a base."""
    path = []
    for x in _file_keys(loc):
        if not isinstance(x, str) and tuple(path + [x]) not in origin:
            break  # a list entry: the file that set the list
        path.append(x)
    while path:
        src = origin.get(tuple(path))
        if src is not None:
            return "" if src == source else f" (set in {src}, which {source} extends)"
        path.pop()
    return ""


def validate(data: dict, source: str, origin: dict | None = None, file: str | None = None) -> S.ScenarioCfg:
    """The validated configuration of ``data``, else a ScenarioError. ``origin`` ({key path: file})
    and ``file`` (the file named first) say which file of an ``extends`` chain set a bad key."""
    try:
        return S.ScenarioCfg.model_validate(data)
    except ValidationError as exc:
        raise first_error(exc, source, origin, file) from None


def first_error(exc: ValidationError, source: str, origin: dict | None = None,
                file: str | None = None) -> ScenarioError:
    """The ScenarioError (one line: file, key path, message, value, how many more) of the first error of
    a pydantic ValidationError of a scenario model."""
    errors = exc.errors()
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])  # a typo explains what is missing
    loc = _loc(err["loc"]) + (_from_base(origin, err["loc"], file) if origin else "")
    msg = err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown key (check the spelling; see `linmotor show` for the accepted keys)"
    got = err.get("input")
    what = "" if err["type"] == "missing" else f"; got {got!r}"
    if err["type"] == "missing":
        msg = "required key is missing"
    if err["type"] == "string_pattern_mismatch" and err["loc"][:1] == ("plugins",):
        msg = ("is not a module name; accepted is a module name such as my_law or lab.controllers "
               "(the file my_law.py beside the scenario, not a path)")
    ctx = err.get("ctx") or {}
    if err["type"] == "union_tag_invalid":  # pydantic's own wording names its "tags" and "discriminator"
        key = ctx.get("discriminator", "type").strip("'")
        msg = f"{key} = {ctx.get('tag')!r} is invalid: accepted is one of {ctx.get('expected_tags')}"
        what = ""
    elif err["type"] == "union_tag_not_found":
        key = ctx.get("discriminator", "type").strip("'")
        msg = f"the key {key!r} is missing: accepted is a table whose {key} names its kind (see docs/scenarios.md)"
    rest = [e for e in errors if e is not err]
    more = ""
    if rest:
        shown = ", ".join(_loc(e["loc"]) for e in rest[:3])
        more = f" (and {len(rest)} more: {shown}{', ...' if len(rest) > 3 else ''})"
    return ScenarioError(f"{source}: {loc}: {msg}{what}{more}")


def check_params(cfg: S.ScenarioCfg, source: str, origin: dict | None, file: str | None) -> None:
    """A controller is named by its entry's ``name``: ``params.name`` would rename it behind the check
    that the names are distinct."""
    for i, c in enumerate(cfg.controllers):
        if "name" in c.params:
            note = _from_base(origin, ("controllers", i, "params", "name"), file) if origin else ""
            raise ScenarioError(f"{source}: controllers[{i}].params.name{note}: {c.params['name']!r} is invalid: "
                                f"the entry's name ({c.name!r}) names the controller; accepted is the preset's "
                                "parameters without name (set the entry's name instead)")
