"""The sampled-data engine and its result."""

from .engine import Prepared, SimulationDiverged, check, prepare, run, simulate
from .options import SimOptions
from .result import Result

__all__ = ["Prepared", "Result", "SimOptions", "SimulationDiverged", "check", "prepare", "run", "simulate"]
