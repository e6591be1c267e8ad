"""What the computer does: the discrete-time control laws."""

from .base import CompiledController, ControlContext, Controller
from .pid import PIDFF

__all__ = ["CompiledController", "ControlContext", "Controller", "PIDFF"]
