"""What the world does: the motor, its cogging and friction forces, external forces."""

from .forces import CoggingHarmonics, CoggingTable, ExternalForce, ForceTerm, Friction, LuGre, SineStep
from .motor import Motor
from .plant import CompiledPlant, Plant

__all__ = [
    "CoggingHarmonics",
    "CoggingTable",
    "CompiledPlant",
    "ExternalForce",
    "ForceTerm",
    "Friction",
    "LuGre",
    "Motor",
    "Plant",
    "SineStep",
]
