"""The sampled-data engine and its result."""

from .engine import SimOptions, SimulationDiverged, simulate
from .result import Result

__all__ = ["Result", "SimOptions", "SimulationDiverged", "simulate"]
