"""What the world does: the motor, its cogging and friction forces, external forces."""

from .dynamics import CurrentLoop, FlexibleMode
from .forces import CoggingHarmonics, CoggingTable, ExternalForce, ForceTerm, Friction, LuGre, SineStep
from .motor import Motor
from .plant import CompiledPlant, Plant

__all__ = [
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
