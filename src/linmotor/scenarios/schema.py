"""The scenario file schema (TOML), validated with pydantic.

Every table forbids unknown keys (a typo is an error) and every field is typed strictly
(a string where a number belongs is an error). Values are range-checked when the objects
are built (:mod:`linmotor.scenarios.build`). See docs/scenarios.md for the full layout.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class MotorCfg(_Strict):
    """Mover: ``mass`` and ``viscous`` in the plant's units (see PlantCfg.units)."""

    mass: float
    viscous: float = 0.0
    payload: float = 0.0          # kg, always SI
    kf: float = 1.0               # N/V
    ke: float | None = None       # V/(m/s): with R, adds B = kf*ke/R
    R: float | None = None        # ohm


class CoggingHarmonicsCfg(_Strict):
    type: Literal["cogging_harmonics"]
    pitch: float
    amplitudes: list[float]
    phases: list[float] | None = None
    harmonics: list[int] | None = None


class CoggingTableCfg(_Strict):
    type: Literal["cogging_table"]
    positions: list[float]
    forces: list[float]
    period: float | None = None
    method: Literal["cubic", "linear"] = "cubic"


class FrictionCfg(_Strict):
    type: Literal["friction"]
    fc: float
    fs: float = 0.0
    vs: float = 0.1
    b: float = 0.0
    model: Literal["karnopp", "smooth"] = "karnopp"
    dv: float = 1e-5
    tau_stick: float = 1e-4
    v_eps: float = 1e-4


class LuGreCfg(_Strict):
    type: Literal["lugre"]
    sigma0: float
    sigma1: float
    sigma2: float
    fc: float
    fs: float = 0.0
    vs: float = 0.01


ForceCfg = Annotated[
    Union[CoggingHarmonicsCfg, CoggingTableCfg, FrictionCfg, LuGreCfg], Field(discriminator="type")
]


class ExternalCfg(_Strict):
    """Applied force: bias + amplitude*sin(2 pi frequency t + phase) (+ a step)."""

    bias: float = 0.0
    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    step: float = 0.0
    step_time: float = 0.0


class PlantCfg(_Strict):
    """``units = "N"``: forces in N, mass in kg, viscous in N/(m/s). ``units = "V"``: the
    DCARC paper's normalized units (forces in V, mass in V/(m/s^2), viscous in V/(m/s)),
    converted to SI with ``motor.kf``."""

    units: Literal["N", "V"] = "N"
    motor: MotorCfg
    forces: list[ForceCfg] = []
    external: ExternalCfg = ExternalCfg()
    x0: float = 0.0
    v0: float = 0.0


class EncoderCfg(_Strict):
    resolution: float = 0.5e-6
    noise_std: float = 0.0
    seed: int = 0
    velocity_cutoff: float | None = None
    velocity_filter_order: int = 1


class ActuatorCfg(_Strict):
    u_max: float = math.inf


class SimCfg(_Strict):
    Ts: float = 2e-4
    substeps: int = 10
    delay: int = 0
    travel: float = 10.0


class InitFilterCfg(_Strict):
    beta: list[float] = [150.0, 7500.0, 125000.0]


class SinusoidCfg(_Strict):
    """y = offset + amplitude sin(omega t + phase)."""

    type: Literal["sinusoid"]
    amplitude: float
    omega: float
    phase: float = 0.0
    offset: float = 0.0
    init_filter: InitFilterCfg | None = None


class CosineCfg(_Strict):
    """y = offset - amplitude cos(omega t) (the PADOB paper's reference)."""

    type: Literal["cosine"]
    amplitude: float
    omega: float
    offset: float = 0.0
    init_filter: InitFilterCfg | None = None


class PointToPointCfg(_Strict):
    type: Literal["point_to_point"]
    distance: float
    v_max: float
    a_max: float
    j_max: float | None = None
    start: float = 0.0
    dwell: float = 0.0
    repeats: int = 1
    start_delay: float = 0.0
    init_filter: InitFilterCfg | None = None


ReferenceCfg = Annotated[Union[SinusoidCfg, CosineCfg, PointToPointCfg], Field(discriminator="type")]


class ControllerCfg(_Strict):
    """One controller: a preset name (see ``linmotor list``) and parameter overrides."""

    name: str
    preset: str | None = None     # defaults to name
    params: dict[str, Any] = {}


class WindowCfg(_Strict):
    name: str
    t0: float
    t1: float


class ScenarioCfg(_Strict):
    name: str
    description: str = ""
    paper: str | None = None
    duration: float
    sim: SimCfg = SimCfg()
    plant: PlantCfg
    encoder: EncoderCfg = EncoderCfg()
    actuator: ActuatorCfg = ActuatorCfg()
    reference: ReferenceCfg
    controllers: list[ControllerCfg] = Field(min_length=1)
    windows: list[WindowCfg] = []
