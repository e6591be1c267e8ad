"""The sampled-data engine and its result."""

from .diagnosis import SimulationDiverged
from .engine import assemble, check, prepare, run, simulate
from .options import SimOptions
from .prepared import Prepared
from .result import Result
from .run_info import Failure, RunInfo

__all__ = ["Failure", "Prepared", "Result", "RunInfo", "SimOptions", "SimulationDiverged", "assemble", "check",
           "prepare", "run", "simulate"]
