"""The scenario file schema (TOML), validated with pydantic.

Every table forbids unknown keys (a typo is an error) and every field is typed strictly
(a string where a number belongs is an error). Values are range-checked when the objects
are built (:mod:`linmotor.scenarios.build`). See docs/scenarios.md for the full layout.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field

# defaults come from the objects the configuration builds, so they cannot drift apart
from ..actuator import Actuator
from ..plant import CoggingTable, FlexibleMode, Friction, LuGre, Motor
from ..reference import InitializationFilter, PointToPoint, Sinusoid
from ..sensors import Encoder
from ..sim.engine import SimOptions


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class MotorCfg(_Strict):
    """Mover: ``mass`` and ``viscous`` in the plant's units (see PlantCfg.units)."""

    mass: float
    viscous: float = Motor.viscous
    payload: float = Motor.payload  # kg, always SI
    kf: float = Motor.kf            # N/V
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
    method: Literal["cubic", "linear"] = CoggingTable.method


class FrictionCfg(_Strict):
    type: Literal["friction"]
    fc: float
    fs: float = Friction.fs
    vs: float = Friction.vs
    b: float = Friction.b
    model: Literal["karnopp", "smooth"] = Friction.model
    dv: float = Friction.dv
    tau_stick: float = Friction.tau_stick
    v_eps: float = Friction.v_eps


class LuGreCfg(_Strict):
    type: Literal["lugre"]
    sigma0: float
    sigma1: float
    sigma2: float
    fc: float
    fs: float = LuGre.fs
    vs: float = LuGre.vs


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


class FlexibleCfg(_Strict):
    """Two-mass mode: resonance [Hz], damping ratio, load-side fraction of the mass, encoder side."""

    frequency: float
    damping: float = FlexibleMode.damping
    load_fraction: float = FlexibleMode.load_fraction
    sensor: Literal["motor", "load"] = FlexibleMode.sensor


class AmplifierCfg(_Strict):
    """Current loop: first-order lag of this bandwidth [Hz] from commanded to applied force."""

    bandwidth: float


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
    flexible: FlexibleCfg | None = None
    amplifier: AmplifierCfg | None = None


class EncoderCfg(_Strict):
    resolution: float = Encoder.resolution
    noise_std: float = Encoder.noise_std
    seed: int = Encoder.seed
    velocity_cutoff: float | None = Encoder.velocity_cutoff
    velocity_filter_order: int = Encoder.velocity_filter_order


class ActuatorCfg(_Strict):
    u_max: float = Actuator.u_max


class SimCfg(_Strict):
    Ts: float = SimOptions.Ts
    substeps: int = SimOptions.substeps
    delay: int = SimOptions.delay
    travel: float = SimOptions.travel


class InitFilterCfg(_Strict):
    beta: list[float] = list(InitializationFilter.beta)


class SinusoidCfg(_Strict):
    """y = offset + amplitude sin(omega t + phase)."""

    type: Literal["sinusoid"]
    amplitude: float
    omega: float
    phase: float = Sinusoid.phase
    offset: float = Sinusoid.offset
    init_filter: InitFilterCfg | None = None


class CosineCfg(_Strict):
    """y = offset - amplitude cos(omega t) (the PADOB paper's reference)."""

    type: Literal["cosine"]
    amplitude: float
    omega: float
    offset: float = Sinusoid.offset
    init_filter: InitFilterCfg | None = None


class PointToPointCfg(_Strict):
    type: Literal["point_to_point"]
    distance: float
    v_max: float
    a_max: float
    j_max: float | None = PointToPoint.j_max
    start: float = PointToPoint.start
    dwell: float = PointToPoint.dwell
    repeats: int = PointToPoint.repeats
    start_delay: float = PointToPoint.start_delay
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
