"""The world side: the motor, its cogging and friction forces, external forces, and the stage
built around them (the encoder the controller reads, the amplifier that saturates its input)."""

from .dynamics import CurrentLoop, FlexibleMode
from .forces import CoggingHarmonics, CoggingTable, ExternalForce, ForceTerm, Friction, LuGre, SineStep
from .motor import Motor
from .plant import CompiledPlant, Plant
from .actuator import Actuator
from .sensors import Encoder
from .stage import Stage

__all__ = [
    "Actuator",
    "Encoder",
    "Stage",
    "CoggingHarmonics",
    "CoggingTable",
    "CompiledPlant",
    "CurrentLoop",
    "ExternalForce",
    "FlexibleMode",
    "ForceTerm",
    "Friction",
    "LuGre",
    "Motor",
    "Plant",
    "SineStep",
]
