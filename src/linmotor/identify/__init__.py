"""Identification as the DCARC paper does it (Section V.A): the rigid-body parameters from a
logged run by least squares, the cogging series from a blocked-force map (pitch by a
frequency analysis, eq (3)/(38) basis), and theta_hat(0) and bounds for the DCARC presets.

Pure functions from arrays to estimates with 95 % intervals; files are the command's job
(``linmotor identify``, ``linmotor experiment``; docs/identify.md).
"""

from .cogging import CoggingEstimate, identify_cogging
from .motion import MotionEstimate, identify_motion
from .suggest import dcarc_params, dcarc_theta, pid_params

__all__ = ["CoggingEstimate", "MotionEstimate", "dcarc_params", "dcarc_theta", "identify_cogging",
           "identify_motion", "pid_params"]
