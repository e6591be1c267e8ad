"""From identification to control: theta_hat(0), theta_min, theta_max for the DCARC presets and
the paper's PID for an identified stage (a scenario updated with the estimates:
:mod:`linmotor.scenarios.update`).

theta = [M, B, A_f, A_r (sin/cos weights of eq (3), q harmonics), d_n] in the units of the
input (volts: the DCARC paper's normalized units). theta_hat(0) is the estimate (the paper's
Section V.A uses its least-squares values 0.1, 0.2, 0.1 and zeros). The bounds of eq (7)
keep the paper's proportions to its own theta_hat(0) (Section V.A: M 0.08..0.20 around 0.1,
B 0.15..0.35 around 0.2, A_f 0.08..0.15 around 0.1: -20 %/+100 %, -25 %/+75 %, -20 %/+50 %;
the mass range leaves room for a payload as heavy as the mover), widened where needed to
hold the estimate +- 3 half-widths of its 95 % interval. The cogging weights share one
symmetric box of 2.5 times the largest identified amplitude (the paper's +-0.1 around
amplitudes up to 0.04), and d_n gets +-max(|d_hat| + 3 half-widths, 5 % of u_max) (the
paper's +-0.5 for its 10 V input: bounds "based on the control saturation level").
"""

from __future__ import annotations

import math

#: the paper's proportions theta_min/theta_hat(0) and theta_max/theta_hat(0) for M, B, A_f
RATIOS = {"mass": (0.8, 2.0), "viscous": (0.75, 1.75), "coulomb": (0.8, 1.5)}
COGGING_BOX = 2.5
DN_FRACTION = 0.05
PAPER_GAMMA_PHYS = (1.0, 10.0, 10.0)
PAPER_GAMMA_COG = 100.0
PAPER_GAMMA_DN = 1000.0
KS_PER_MASS = 500.0   # the paper's ks = 500 x 0.1, i.e. 500 times the mass estimate
K1 = 300.0


def _bounds(est, hw, ratios):
    """The paper's proportions around a positive estimate, widened to est +- 3 hw."""
    if est > 0:
        return min(est * ratios[0], est - 3 * hw), max(est * ratios[1], est + 3 * hw)
    return est - max(3 * hw, 1e-9), est + max(3 * hw, 1e-9)


def _hw(ci, scale, fallback):
    """Half-width of an interval in input units (``fallback`` when unbounded)."""
    h = 0.5 * (ci[1] - ci[0]) * scale
    return h if math.isfinite(h) else fallback


def dcarc_theta(est, u_max: float | None = None, controller: str = "DCARC1") -> dict:
    """theta0, theta_min, theta_max, harmonics, pitch, gamma and ks1 for a DCARC preset, from a
    :class:`linmotor.identify.motion.MotionEstimate` (converted to input units)."""
    to_in = 1.0 / est.kf if est.units == "N" else 1.0
    names, th0, lo, hi = [], [], [], []
    for key, nm in (("mass", "M"), ("viscous", "B"), ("coulomb", "Af")):
        e = getattr(est, key) * to_in
        a, b = _bounds(e, _hw(est.ci95[key], to_in, abs(e)), RATIOS[key])
        if key == "mass":  # a mass bound must stay positive
            a = max(a, 0.1 * e) if e > 0 else a
        names.append(nm)
        th0.append(e)
        lo.append(a)
        hi.append(b)
    w = [x * to_in for x in est.weights()]
    q = len(w) // 2
    if q:
        amax = max(est.cogging["amplitudes"]) * to_in
        hws = [_hw(est.ci95[k], to_in, amax) for h in range(1, q + 1) for k in (f"a{h}", f"b{h}")]
        box = max(COGGING_BOX * amax, max(abs(x) for x in w) + 3 * max(hws))
        for h in range(1, q + 1):
            names += [f"Ar{h}s", f"Ar{h}c"]
        th0 += w
        lo += [-box] * (2 * q)
        hi += [box] * (2 * q)
    d = est.bias * to_in
    hw = _hw(est.ci95["bias"], to_in, abs(d))
    umax = u_max if u_max is not None else est.input_peak * to_in
    dn = max(abs(d) + 3 * hw, DN_FRACTION * umax)
    names.append("dn")
    th0.append(d)
    lo.append(-dn)
    hi.append(dn)
    gc = 0.0 if controller == "DCARC2" else PAPER_GAMMA_COG
    gamma = list(PAPER_GAMMA_PHYS) + [gc] * (2 * q) + [PAPER_GAMMA_DN]
    m = th0[0]
    return {"names": names, "theta0": th0, "theta_min": lo, "theta_max": hi, "harmonics": q,
            "pitch": est.cogging["pitch"] if q else 0.05, "gamma": gamma, "ks1": KS_PER_MASS * m, "k1": K1}


def dcarc_params(est, u_max=None, controller: str = "DCARC1") -> dict:
    """The scenario-file ``params`` of a DCARC preset from an estimate."""
    s = dcarc_theta(est, u_max, controller)
    p = {k: s[k] for k in ("theta0", "theta_min", "theta_max", "harmonics", "gamma", "ks1", "k1")}
    if s["harmonics"]:
        p["pitch"] = s["pitch"]
    return p


def pid_params(est) -> dict:
    """The paper's PID of eq (39) for the identified stage: feedforward with theta_hat(0), gains
    of eqs (40)-(41) from k1 = 300, ks = 500 M_hat, gamma_5 = 1000."""
    from ..control.arc import pid_gains_from_dcarc

    to_in = 1.0 / est.kf if est.units == "N" else 1.0
    m = est.mass * to_in
    g = pid_gains_from_dcarc(K1, KS_PER_MASS * m, PAPER_GAMMA_DN)
    return {**g, "mass_ff": max(m, 0.0), "viscous_ff": max(est.viscous * to_in, 0.0),
            "coulomb_ff": max(est.coulomb * to_in, 0.0), "disturbance_ff": est.bias * to_in}
