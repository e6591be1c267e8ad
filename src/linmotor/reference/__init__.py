"""Reference trajectories with analytic position, velocity, acceleration and jerk (a table's: from
the polynomial through its rows)."""

from linmotor.reference.base import Reference, Window
from linmotor.reference.init_filter import InitializationFilter
from linmotor.reference.point_to_point import PointToPoint
from linmotor.reference.sinusoid import Sinusoid
from linmotor.reference.table import TableReference

__all__ = ["Reference", "Window", "Sinusoid", "PointToPoint", "InitializationFilter", "TableReference"]
