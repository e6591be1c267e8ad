"""The cross-coupled contour loop's arrays: its parameters, its state and the path frame per sample.

The law (docs/gantry.md, after Koren's cross-coupled controller and the task coordinate frame of
Chiu and Tomizuka): with the deviation ``d = y - y_d`` of the measured position from the desired
point, the unit tangent ``t`` and left normal ``n`` of the path there and its signed curvature
``kappa``,

    e_n = n . d,  e_t = t . d,  eps = e_n - kappa e_t^2 / 2          (second-order contour estimate)
    u_c = kp eps + ki sum(eps Ts) + kd (eps_k - eps_{k-1}) / Ts
    u_i += -m_i n_i u_c                                              (i = X, Y)

``kp`` [1/s^2], ``ki`` [1/s^3] and ``kd`` [1/s] act per unit mass: ``m_i`` is each axis's nominal
mass in the input's unit per m/s^2, so the correction is an acceleration along the normal.
"""

from __future__ import annotations

from ..layout import Layout

PARAMS = Layout("ContourParams", "on", "Ts", "kp", "ki", "kd", "mass_x", "mass_y")
STATE = Layout("ContourState", "integral", "eps_prev")
FRAME = Layout("PathFrame", "tx", "ty", "nx", "ny", "kappa", header=False)
CP, CS, FR = PARAMS.at, STATE.at, FRAME.at
N_FRAME = len(FRAME.scalars)

#: the H-frame (linmotor.gantry.hframe): total moving mass in Y [kg], X carriage's mass [kg], the
#: yaw inertia without the carriage's [kg m^2], rail spacing L [m], yaw stiffness [N m/rad], the X
#: position at the beam's centre [m]
HFRAME = Layout("HFrameParams", "mass", "carriage_mass", "inertia", "rail_spacing", "yaw_stiffness", "x_mid")
#: the synchronization loop of the two Y drives: u_1 += m (kp d + kd d'), u_2 -= the same, d = y2 - y1
SYNC = Layout("SyncParams", "on", "kp", "kd", "mass")
HF, SY = HFRAME.at, SYNC.at
