"""The sweep file schema (TOML), validated with pydantic like the scenario files.

Every table forbids unknown keys and every field is typed strictly. A sweep names a base
scenario, the controllers to run, fixed overrides (``[set]``), what varies (``[[vary]]``, one
key path each, as listed values or a distribution) and how the cases are drawn (``design``,
``samples``, ``seed``). See docs/sweeps.md.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


Pair = Annotated[list[float], Field(min_length=2, max_length=2)]
IntPair = Annotated[list[int], Field(min_length=2, max_length=2)]

#: the keys of a [[vary]] entry that say what values it takes (exactly one is given)
KINDS = ("values", "uniform", "normal", "loguniform", "choice", "integers")


class VaryCfg(_Strict):
    """One varied key path.

    ``values``: the listed values (grid axis; drawn with equal probability otherwise);
    ``uniform = [low, high]``; ``normal = [mean, std]``; ``loguniform = [low, high]`` (0 < low);
    ``choice = [...]`` (like values); ``integers = [low, high]`` (both included).
    ``relative = true``: the values are factors of the base scenario's value
    (``uniform = [0.7, 1.3]`` is +-30 %). ``points``: grid points of a distribution.
    """

    path: str
    values: Annotated[list[Any], Field(min_length=1)] | None = None
    uniform: Pair | None = None
    normal: Pair | None = None
    loguniform: Pair | None = None
    choice: Annotated[list[Any], Field(min_length=1)] | None = None
    integers: IntPair | None = None
    relative: bool = False
    points: int | None = None


class SweepCfg(_Strict):
    """A sweep file."""

    name: str | None = None
    description: str = ""
    base: str
    controllers: list[str] | None = None
    design: Literal["grid", "random", "lhs", "sobol"] = "grid"
    samples: int | None = None
    seed: Annotated[int, Field(ge=0, lt=2**32)] = 0
    set: dict[str, Any] = Field(default_factory=dict)
    vary: Annotated[list[VaryCfg], Field(min_length=1)]
    metrics: Annotated[list[str], Field(min_length=1)] = Field(
        default_factory=lambda: ["e_max_um", "e_rms_um"])
