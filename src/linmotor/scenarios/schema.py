"""The scenario file schema (TOML), validated with pydantic.

Every table forbids unknown keys (a typo is an error) and every field is typed strictly
(a string where a number belongs is an error). Values are range-checked when the objects
are built (:mod:`linmotor.scenarios.build`). See docs/scenarios.md for the full layout.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator

# defaults come from the objects the configuration builds, so they cannot drift apart
from ..plant.actuator import Actuator
from ..plant import CoggingTable, FlexibleMode, Friction, LuGre, Motor
from ..reference import InitializationFilter, PointToPoint, Sinusoid
from ..plant.sensors import Encoder
from ..sim.options import SimOptions


class _Strict(BaseModel):
    # strict: a string is not a number, a boolean is not a number; NaN and inf are no values
    # (but where a field says so: actuator.u_max = inf means no saturation)
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


#: positions and lengths [m]: a stage travels metres; beyond 1 km a value is a typo (and a
#: double would still resolve 1e-13 m there, so the bound is not a numerical one)
LENGTH = 1e3
#: speeds [m/s] and accelerations [m/s^2] beyond these are not a linear-motor stage's
SPEED, ACCEL = 1e3, 1e6
#: the largest cogging harmonic number: a magnet pitch has a few harmonics of any size
MAX_HARMONIC = 1000
#: the most repeats of a point-to-point move (the move table is built for every repeat)
MAX_REPEATS = 100_000
#: the window names the references make themselves
BUILTIN_WINDOWS = ("constant_speed",)

Length = Annotated[float, Field(ge=-LENGTH, le=LENGTH)]
#: a scenario or controller name: printable (no control characters), not only blanks
NAME = r"^[^\x00-\x1f\x7f]*[^\s\x00-\x1f\x7f][^\x00-\x1f\x7f]*$"
PosLength = Annotated[float, Field(gt=0.0, le=LENGTH)]
#: a reference's angular frequency [rad/s]: 1e6 rad/s is 160 kHz, far above any sample rate here
Omega = Annotated[float, Field(le=1e6)]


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
    pitch: PosLength
    amplitudes: list[float]
    phases: list[float] | None = None
    harmonics: list[Annotated[int, Field(ge=1, le=MAX_HARMONIC)]] | None = None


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
    frequency: Annotated[float, Field(ge=0.0)] = 0.0
    phase: float = 0.0
    step: float = 0.0
    step_time: Annotated[float, Field(ge=0.0)] = 0.0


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
    x0: Length = 0.0
    v0: Annotated[float, Field(ge=-SPEED, le=SPEED)] = 0.0
    flexible: FlexibleCfg | None = None
    amplifier: AmplifierCfg | None = None


class EncoderCfg(_Strict):
    resolution: float = Encoder.resolution
    noise_std: float = Encoder.noise_std
    seed: int = Encoder.seed
    velocity_cutoff: float | None = Encoder.velocity_cutoff
    velocity_filter_order: int = Encoder.velocity_filter_order


class ActuatorCfg(_Strict):
    u_max: Annotated[float, Field(allow_inf_nan=True)] = Actuator.u_max  # inf: no saturation


class SimCfg(_Strict):
    Ts: float = SimOptions.Ts
    substeps: int = SimOptions.substeps
    delay: int = SimOptions.delay
    travel: Annotated[float, Field(gt=0.0, le=1e6)] = SimOptions.travel


class InitFilterCfg(_Strict):
    # the characteristic polynomial's coefficients: bounded so that the Hurwitz test b1 b2 > b3
    # cannot overflow (poles up to ~1e5 rad/s give coefficients up to ~1e15)
    beta: list[Annotated[float, Field(gt=0.0, le=1e15)]] = list(InitializationFilter.beta)


class SinusoidCfg(_Strict):
    """y = offset + amplitude sin(omega t + phase)."""

    type: Literal["sinusoid"]
    amplitude: Length
    omega: Omega
    phase: float = Sinusoid.phase
    offset: Length = Sinusoid.offset
    init_filter: InitFilterCfg | None = None


class CosineCfg(_Strict):
    """y = offset - amplitude cos(omega t) (the PADOB paper's reference)."""

    type: Literal["cosine"]
    amplitude: Length
    omega: Omega
    offset: Length = Sinusoid.offset
    init_filter: InitFilterCfg | None = None


class PointToPointCfg(_Strict):
    type: Literal["point_to_point"]
    distance: Length
    v_max: Annotated[float, Field(le=SPEED)]
    a_max: Annotated[float, Field(le=ACCEL)]
    j_max: Annotated[float, Field(le=1e9)] | None = PointToPoint.j_max
    start: Length = PointToPoint.start
    dwell: float = PointToPoint.dwell
    repeats: Annotated[int, Field(le=MAX_REPEATS)] = PointToPoint.repeats
    start_delay: float = PointToPoint.start_delay
    init_filter: InitFilterCfg | None = None


ReferenceCfg = Annotated[Union[SinusoidCfg, CosineCfg, PointToPointCfg], Field(discriminator="type")]


class ControllerCfg(_Strict):
    """One controller: a preset name (see ``linmotor list``) and parameter overrides."""

    name: Annotated[str, Field(min_length=1, max_length=100, pattern=NAME)]
    preset: str | None = None     # defaults to name
    params: dict[str, Any] = {}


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


class ScenarioCfg(_Strict):
    # modules that register controller presets (code that is not installed as a plugin)
    plugins: list[Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")]] = []
    name: Annotated[str, Field(min_length=1, max_length=200, pattern=NAME)]
    description: str = ""
    paper: Literal["dcarc", "padob"] | None = None
    duration: float
    sim: SimCfg = SimCfg()
    plant: PlantCfg
    encoder: EncoderCfg = EncoderCfg()
    actuator: ActuatorCfg = ActuatorCfg()
    reference: ReferenceCfg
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
