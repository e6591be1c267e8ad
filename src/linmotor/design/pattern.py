"""The pole patterns of the designs and the bandwidth they give, in closed form.

DCARC paper (Section V, eqs (40)-(41)): the PID of eq (39) and DCARC share ``k1``, ``ks`` and
``gamma5`` (``Kd = ks``, ``Ki = gamma5 k1``, ``Kp = gamma5 + ks k1``). The paper's ``k1 = 300``,
``ks = 500 x 0.1`` and ``gamma5 = 1000`` at ``M = 0.1`` are one pattern scaled by the rate
``w = ks/M`` (500 rad/s): ``k1 = 0.6 w``, ``ks = M w``, ``gamma5 = 0.04 M w^2``. With the rigid
plant ``M s^2`` the loop's characteristic polynomial is then
``M (s^3 + w s^2 + 0.64 w^2 s + 0.024 w^3)``, whose roots at ``w = 500`` are the paper's
``-240 +- 304.7j`` and ``-19.9``: every pole scales with ``w``, the damping stays the paper's.

PADOB paper (eq (14) with the DOB of Fig. 2): ``K0 = Mn w``, ``lambda = 0.3 w`` (error poles
``-K0/Mn`` and ``-lambda``), the Q-filter's poles at ``pi w`` (``q_bandwidth = w/2`` Hz) and the
PI-DOB's ``KI = lambda K0 / 4``: the ratios of the linmotor presets (K0 = 2400, lambda = 60,
100 Hz on Mn = 12, docs/assumptions.md), one pattern scaled by ``w = K0/Mn``.

The bandwidth of a design is the gain crossover of its loop, broken at the plant input, in
continuous time on the rigid nominal plant ``M s^2``: ``L(j w_c) = 1``. Every pattern is scaled
by ``w`` alone, so ``w_c = x_c w`` with a constant ``x_c`` per structure (:func:`crossover_ratio`),
and a requested bandwidth gives ``w = 2 pi f / x_c``. The viscous term, the sampling, the
computation delay and the velocity estimate are left out of the rule; the designed loop's
crossover and margins are then measured on the loop model as simulated (:mod:`linmotor.analysis`).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

__all__ = ["DCARC_PAPER", "DOB_PRESET", "STRUCTURES", "arc_gains", "crossover_ratio", "default_rate",
           "dob_gains", "loop_response", "poles", "rate_for"]

#: the DCARC paper's gains, Section V: k1 = 300, ks = 500 x 0.1, gamma5 = 1000 at M = 0.1
DCARC_PAPER = {"M": 0.1, "k1": 300.0, "ks": 500.0 * 0.1, "gamma5": 1000.0}
#: the rate of the DCARC paper's pattern, w = ks/M [rad/s]
W_PAPER = DCARC_PAPER["ks"] / DCARC_PAPER["M"]
#: k1/w and gamma5/(M w^2) of the paper's pattern (0.6, 0.04)
K1_RATIO = DCARC_PAPER["k1"] / W_PAPER
GAMMA5_RATIO = DCARC_PAPER["gamma5"] / (DCARC_PAPER["M"] * W_PAPER ** 2)

#: the linmotor DOB presets on the PADOB paper's stage (Mn = 12): K0 = 2400, lambda = 60, Q 100 Hz
DOB_PRESET = {"Mn": 12.0, "K0": 2400.0, "lam": 60.0, "q_bandwidth": 100.0, "KI": 36000.0}
W_DOB = DOB_PRESET["K0"] / DOB_PRESET["Mn"]
LAM_RATIO = DOB_PRESET["lam"] / W_DOB                                  # 0.3
Q_RATIO = 2 * math.pi * DOB_PRESET["q_bandwidth"] / W_DOB                # pi
KI_RATIO = DOB_PRESET["KI"] / (DOB_PRESET["lam"] * DOB_PRESET["K0"])    # 1/4
Q_ORDER = 3

#: the loop structures: PID-equivalent (PID, DCARC), ARC (state regressor: M k1 more damping),
#: DOB (eq (14) + DOB), PI-DOB (with KI)
STRUCTURES = ("pid", "arc", "dob", "pi-dob")


def arc_gains(M: float, w: float) -> dict:
    """k1, ks, gamma5 of the paper's pattern at rate ``w`` [rad/s] and the PID gains of eq (41)."""
    k1 = K1_RATIO * w
    ks = M * w
    g5 = GAMMA5_RATIO * M * w * w
    return {"k1": k1, "ks": ks, "gamma5": g5, "kp": g5 + ks * k1, "ki": g5 * k1, "kd": ks}


def dob_gains(Mn: float, w: float) -> dict:
    """K0, lambda, the Q-filter's bandwidth [Hz] and KI of the DOB pattern at rate ``w`` [rad/s]."""
    K0 = Mn * w
    lam = LAM_RATIO * w
    return {"K0": K0, "lam": lam, "q_bandwidth": Q_RATIO * w / (2 * math.pi), "KI": KI_RATIO * lam * K0}


def poles(w: float) -> np.ndarray:
    """Closed-loop poles [rad/s] of the PID-equivalent pattern at rate ``w``: the roots of
    ``s^3 + w s^2 + (k1/w + gamma5/(M w^2)) w^2 s + (k1 gamma5/(M w^3)) w^3``."""
    a, c = K1_RATIO, GAMMA5_RATIO
    r = np.roots([1.0, w, (a + c) * w * w, a * c * w ** 3])
    return r[np.argsort(r.imag)]


def loop_response(structure: str, M: float, w: float, s) -> np.ndarray:
    """The continuous loop gain ``L(s)`` of a pattern at rate ``w`` on the rigid plant ``M s^2``."""
    s = np.asarray(s, complex)
    if structure in ("pid", "arc"):
        g = arc_gains(M, w)
        kd = g["kd"] + (M * g["k1"] if structure == "arc" else 0.0)   # ARC's phi_M carries -M k1 e'
        return (kd * s * s + g["kp"] * s + g["ki"]) / (M * s ** 3)
    if structure in ("dob", "pi-dob"):
        g = dob_gains(M, w)
        c = (g["K0"] + M * g["lam"]) * s + g["K0"] * g["lam"]
        if structure == "pi-dob":
            c = c + g["KI"] * (s + g["lam"]) / s
        Q = 1.0 / (s / (2 * math.pi * g["q_bandwidth"]) + 1.0) ** Q_ORDER
        # u = -(C + Q Pn^-1)/(1 - Q) x with Pn = 1/(M s^2): L = (C/(M s^2) + Q)/(1 - Q)
        return (c / (M * s * s) + Q) / (1.0 - Q)
    raise ValueError(f"structure = {structure!r} is invalid: accepted is one of {', '.join(STRUCTURES)}")


@lru_cache(maxsize=None)
def crossover_ratio(structure: str) -> float:
    """``x_c = w_c / w``: the highest gain crossover of the pattern's loop at ``w = 1`` (M = 1)."""
    from scipy.optimize import brentq

    x = np.logspace(-3, 3, 6001)
    mag = np.log(np.abs(loop_response(structure, 1.0, 1.0, 1j * x)))
    idx = np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))
    i = int(idx[-1])
    return float(brentq(lambda v: float(np.log(np.abs(loop_response(structure, 1.0, 1.0, 1j * v)))),
                        x[i], x[i + 1], xtol=1e-14))


def default_rate(structure: str) -> float:
    """The rate of the reference design: the DCARC paper's w = 500 rad/s (PID, DCARC, ARC), the
    DOB presets' K0/Mn = 200 rad/s (DOB, PI-DOB, PADOB)."""
    return W_PAPER if structure in ("pid", "arc") else W_DOB


def rate_for(structure: str, bandwidth_hz: float | None) -> float:
    """The pattern's rate ``w`` [rad/s] whose loop crosses over at ``bandwidth_hz`` (None: the
    reference design's :func:`default_rate`)."""
    if bandwidth_hz is None:
        return default_rate(structure)
    if not (isinstance(bandwidth_hz, (int, float)) and math.isfinite(bandwidth_hz) and bandwidth_hz > 0):
        raise ValueError(f"bandwidth = {bandwidth_hz!r} is invalid: accepted is a frequency > 0 in Hz")
    return 2 * math.pi * float(bandwidth_hz) / crossover_ratio(structure)


def bandwidth_of(structure: str, w: float) -> float:
    """The crossover [Hz] of the pattern at rate ``w``."""
    return crossover_ratio(structure) * w / (2 * math.pi)
