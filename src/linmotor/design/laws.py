"""Controllers designed from the nominal plant: every parameter from a stated rule.

One function per preset (``pid``, ``dcarc1``, ``dcarc2``, ``dcarc1_fast``, ``arc``, ``dob``,
``pi_dob``, ``padob``): each takes the plant (a :class:`linmotor.Stage`, a
:class:`linmotor.Scenario`, a :class:`~linmotor.design.nominal.Nominal` or the JSON record of
``linmotor identify motion --json``) and a bandwidth [Hz] (the loop's gain crossover; None: the
reference design, the paper's) and returns a :class:`Design` whose ``params`` are the preset's
parameters by name. The rules (docs/designing.md):

* feedback: the pole patterns of :mod:`linmotor.design.pattern`, scaled to the bandwidth;
* feedforward and ``theta_hat(0)``: the nominal ``M``, ``B``, ``A_f`` (the paper's offline
  estimates play this part in its eq (39) and Section V);
* ``theta_min``/``theta_max``: the DCARC paper's proportions to its ``theta_hat(0)`` (M -20/+100 %,
  B -25/+75 %, A_f -20/+50 %), the cogging weights within 2.5 times the largest nominal amplitude
  (the paper's +-0.1 V around amplitudes up to 0.04 V), ``d_n`` within 5 % of the input limit
  (the paper's +-0.5 V of its 10 V, bounds "based on the control saturation level");
* ``Gamma``: the paper's proportions ``diag{1, 10, 10, 100..., 1000}`` scaled so that its last
  entry is the pattern's ``gamma5``;
* the robust term: ``delta_d = 1.5 A_f`` and ``epsilon`` giving ``u_s2`` the share of ``ks1``
  the DCARC reproduction's values give it at the analysis's operating point;
* DOB, PI-DOB, PADOB: ``Mn``, ``Bn`` nominal, ``K0``, ``lambda``, ``KI`` and the Q-filter from the
  DOB pattern, PADOB's learning gains ``K1 = K2 = K0/2`` and its learning low-pass at 1.5 times
  the Q bandwidth with as many taps as the presets' at their Ts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import pattern as PT
from .nominal import Nominal, from_estimate, from_stage

__all__ = ["CONTROLLERS", "Design", "arc", "dcarc1", "dcarc1_fast", "dcarc2", "design", "dob", "nominal_of",
           "padob", "pi_dob", "pid"]

# ---- the DCARC paper's proportions (Section V) ------------------------------------------------
#: theta_min/theta_hat(0) and theta_max/theta_hat(0) of M, B, A_f: 0.08..0.20 around 0.1,
#: 0.15..0.35 around 0.2, 0.08..0.15 around 0.1
RATIOS = {"M": (0.8, 2.0), "B": (0.75, 1.75), "Af": (0.8, 1.5)}
#: a zero nominal B or A_f: bounds [0, the paper's upper bound in proportion to its M] (0.35/0.1, 0.15/0.1)
ZERO_UPPER = {"B": 0.35 / 0.1, "Af": 0.15 / 0.1}
#: the cogging box: 2.5 times the largest amplitude (0.1 around 0.04); with no cogging known, 1 % of
#: the input limit (0.1 of 10 V), or without a limit the paper's 0.1 per 0.1 of M (1 m/s^2 of M)
COGGING_BOX = 0.1 / 0.04
COGGING_OF_UMAX = 0.1 / 10.0
COGGING_OF_M = 0.1 / 0.1
#: d_n: 5 % of the input limit (0.5 of 10 V), or without a limit 0.5 per 0.1 of M (5 m/s^2 of M)
DN_OF_UMAX = 0.5 / 10.0
DN_OF_M = 0.5 / 0.1
#: Gamma's proportions: M, B, A_f, each cogging weight, d_n (the last is gamma5)
GAMMA_PAPER = (1.0, 10.0, 10.0, 100.0, 1000.0)
GAMMA_FAST = (100.0, 10.0, 10.0, 100.0, 1000.0)   # the DCARC1-fast preset's gamma_M = 100
#: the paper's S_f = (2/pi) arctan(1000 x2)
SF_GAIN = 1000.0
#: the DCARC reproduction's delta_d = 0.15 V against A_f = 0.1 V (docs/assumptions.md)
DELTA_OF_AF = 0.15 / 0.1
#: the DCARC reproduction's epsilon = 2.0 V m/s with its bounds, delta_d and ks1 = 50 (docs/assumptions.md)
REFERENCE_EPSILON = 2.0
#: the DOB presets' learning filter: 81 taps with a 150 Hz cut-off at Ts = 2e-4 s (cut-off x Ts x taps),
#: and its cut-off against the Q bandwidth (150 Hz / 100 Hz)
TAPS_CUTOFF_TS = 81 * 150.0 * 2e-4
LEARNING_OF_Q = 150.0 / 100.0
#: the DOB presets' Q-filter sits 25 times below the Nyquist frequency (100 Hz at 5 kHz)
Q_NYQUIST_FRACTION = 1.0 / 25.0


@dataclass(frozen=True)
class Design:
    """A designed controller: the preset it fills, its parameters by name, and how they were found.

    ``bandwidth_hz``: the requested crossover (or the reference design's); ``rate``: the pattern's
    rate w [rad/s]; ``pattern``: the pattern's gains (k1, ks, gamma5 and the PID-equivalent Kp, Ki,
    Kd, or K0, lambda, ...) and its closed-loop poles; ``notes``: what a user should know.
    """

    controller: str
    params: dict
    bandwidth_hz: float
    structure: str
    rate: float
    pattern: dict
    nominal: Nominal
    notes: tuple = field(default=())

    def __post_init__(self):
        object.__setattr__(self, "params", {k: _tidy(v) for k, v in self.params.items()})

    def build(self, name: str | None = None):
        """The controller (``registry.make`` of the preset with the designed parameters)."""
        from ..control import registry

        return registry.make(self.controller, **self.params, **({"name": name} if name else {}))

    def loop_controller(self, name: str | None = None):
        """The controller whose linear loop stands for this design in the loop analysis: the design
        itself, or for PADOB the DOB of its first phase (same K0, lambda, Q-filter)."""
        if self.controller != "PADOB":
            return self.build(name)
        from ..control import registry

        keys = ("Mn", "Bn", "K0", "lam", "q_kind", "q_order", "q_bandwidth")
        return registry.make("DOB", **{k: self.params[k] for k in keys}, name=name or "PADOB (DOB phase)")

    def to_json(self) -> dict:
        """The designed parameters by name (kp, ki, kd, ...), then the rule's values."""
        return {"controller": self.controller, **self.params, "bandwidth_hz": self.bandwidth_hz,
                "structure": self.structure, "rate_rad_s": self.rate, "pattern": self.pattern,
                "nominal": self.nominal.as_dict(), "notes": list(self.notes)}


def _tidy(v):
    """A designed number to 12 significant digits (0.8 x 0.1 is 0.08, not 0.08000000000000002)."""
    if isinstance(v, float) and math.isfinite(v):
        return float(f"{v:.12g}")
    if isinstance(v, (list, tuple)):
        return [_tidy(x) for x in v]
    return v


def nominal_of(plant, Ts: float | None = None) -> Nominal:
    """The :class:`Nominal` of a Stage, a Scenario, an identification record (dict) or a Nominal."""
    from ..plant.stage import Stage

    if isinstance(plant, Nominal):
        nom = plant
    elif isinstance(plant, Stage):
        nom = from_stage(plant)
    elif isinstance(plant, dict):
        nom = from_estimate(plant)
    elif hasattr(plant, "stage") and hasattr(plant, "options"):   # a Scenario
        nom = from_stage(plant.stage, plant.options, source=f"the plant of scenario {plant.name!r}")
    else:
        raise ValueError(f"plant = {type(plant).__name__} is invalid: accepted is a linmotor.Stage, a Scenario, "
                         "a design.Nominal or the JSON record of linmotor identify motion --json")
    if Ts is not None:
        if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
            raise ValueError(f"Ts = {Ts!r} is invalid: accepted is a sample period > 0 in s")
        from dataclasses import replace

        nom = replace(nom, Ts=float(Ts))
    return nom


#: the lowest crossover designed [Hz]: a position loop slower than this is not one
MIN_BANDWIDTH = 1e-3


def _rate(structure: str, bandwidth, Ts: float | None = None):
    """(pattern rate w [rad/s], crossover [Hz]); a crossover at or above the Nyquist frequency of ``Ts``
    is refused (the loop cannot cross over where it is not sampled)."""
    if bandwidth is not None and Ts is not None and isinstance(bandwidth, (int, float)) and not bandwidth < 0.5 / Ts:
        raise ValueError(f"bandwidth = {bandwidth!r} Hz is invalid at Ts = {Ts:g} s: a crossover at or above the "
                         f"Nyquist frequency {0.5 / Ts:g} Hz cannot be sampled; accepted is a bandwidth below "
                         f"{0.5 / Ts:g} Hz")
    if bandwidth is not None and isinstance(bandwidth, (int, float)) and 0 < bandwidth < MIN_BANDWIDTH:
        raise ValueError(f"bandwidth = {bandwidth!r} Hz is invalid: a loop crossing over below {MIN_BANDWIDTH:g} Hz "
                         "takes longer than a quarter of an hour to react and its gains underflow; accepted is a "
                         f"bandwidth of at least {MIN_BANDWIDTH:g} Hz")
    w = PT.rate_for(structure, bandwidth)
    bw = PT.bandwidth_of(structure, w) if bandwidth is None else float(bandwidth)
    return w, bw


# ---- DCARC paper: PID (eq (39)) and the adaptive robust laws ----------------------------------

def pid(plant, bandwidth: float | None = None, *, Ts: float | None = None) -> Design:
    """The PID with feedforward of the DCARC paper's eq (39): Kp, Ki, Kd of eq (41) from the
    pattern's k1, ks, gamma5; feedforward M, B, A_f of the nominal plant."""
    nom = nominal_of(plant, Ts)
    w, bw = _rate("pid", bandwidth, nom.Ts)
    g = PT.arc_gains(nom.M, w)
    params = {"kp": g["kp"], "ki": g["ki"], "kd": g["kd"], "mass_ff": nom.M, "viscous_ff": nom.B,
              "coulomb_ff": nom.Af, "sf_gain": SF_GAIN}
    return Design("PID", params, bw, "pid", w, _dcarc_pattern(g, w), nom, nom.notes)


def _dcarc_pattern(g: dict, w: float) -> dict:
    p = PT.poles(w)
    return {**g, "closed_loop_poles": [[float(z.real), float(z.imag)] for z in p]}


def _bounds(name: str, value: float, M: float) -> tuple[float, float]:
    if value > 0:
        lo, hi = RATIOS[name]
        return lo * value, hi * value
    return 0.0, ZERO_UPPER[name] * M


def _operating_phi_norm(q: int, sf_gain: float) -> float:
    """||phi_d|| at the loop analysis's operating point (y_d' = v, y_d'' = 0), as
    :meth:`linmotor.control.arc.DCARC.linear_model` evaluates the robust gain."""
    from ..analysis.operating import DEFAULT_VELOCITY as v

    return math.sqrt(v * v + (2 / math.pi * math.atan(sf_gain * v)) ** 2 + q + 1.0)


def _robust_share() -> float:
    """The share u_s2's gain h^2/(4 eps) has of ks1 in the DCARC reproduction (its preset values)."""
    from ..control.arc import DCARC

    ref = DCARC()
    return ref.robust_gain(_operating_phi_norm(ref.harmonics, ref.sf_gain)) / ref.ks1


def _adaptive(preset: str, structure: str, gamma_ratio: tuple, plant, bandwidth, harmonics, pitch, Ts,
              extra: dict | None = None) -> Design:
    import numpy as np

    nom = nominal_of(plant, Ts)
    notes = list(nom.notes)
    w, bw = _rate(structure, bandwidth, nom.Ts)
    g = PT.arc_gains(nom.M, w)
    if pitch is None:
        pitch = nom.pitch
    if harmonics is None:
        harmonics = 3 if pitch is not None else 0
        if pitch is None:
            notes.append(f"{preset}: the nominal plant has no cogging term: harmonics = 0 (give pitch and "
                         "harmonics to compensate a cogging force)")
    if not (isinstance(harmonics, int) and not isinstance(harmonics, bool) and harmonics >= 0):
        raise ValueError(f"harmonics = {harmonics!r} is invalid: accepted is an integer >= 0")
    if harmonics and pitch is None:
        raise ValueError(f"pitch = None is invalid with harmonics = {harmonics}: accepted is the magnet pitch "
                         "in m (the nominal plant has no cogging term to take it from)")
    q = harmonics
    th0, lo, hi = [nom.M, nom.B, nom.Af], [], []
    for name, v in (("M", nom.M), ("B", nom.B), ("Af", nom.Af)):
        a, b = _bounds(name, v, nom.M)
        lo.append(a)
        hi.append(b)
    finite_umax = math.isfinite(nom.u_max)
    if nom.cogging:
        box = COGGING_BOX * nom.cogging
    else:
        box = COGGING_OF_UMAX * nom.u_max if finite_umax else COGGING_OF_M * nom.M
    dn = DN_OF_UMAX * nom.u_max if finite_umax else DN_OF_M * nom.M
    th0 += [0.0] * (2 * q) + [0.0]
    lo += [-box] * (2 * q) + [-dn]
    hi += [box] * (2 * q) + [dn]
    scale = g["gamma5"] / gamma_ratio[-1]
    gamma = [r * scale for r in gamma_ratio[:3]] + [gamma_ratio[3] * scale] * (2 * q) + [g["gamma5"]]
    delta = DELTA_OF_AF * nom.Af
    theta_m = float(np.linalg.norm(np.subtract(hi, lo)))
    h = theta_m * _operating_phi_norm(q, SF_GAIN) + delta
    eps = h * h / (4.0 * _robust_share() * g["ks"])
    params = {"k1": g["k1"], "ks1": g["ks"], "gamma": gamma, "theta0": th0, "theta_min": lo, "theta_max": hi,
              "harmonics": q, **({"pitch": float(pitch)} if pitch is not None else {}), "sf_gain": SF_GAIN,
              "epsilon": eps, "delta_d": delta, **(extra or {})}
    return Design(preset, params, bw, structure, w, _dcarc_pattern(g, w), nom, tuple(notes))


def dcarc1(plant, bandwidth: float | None = None, *, harmonics: int | None = None, pitch: float | None = None,
           Ts: float | None = None) -> Design:
    """DCARC with cogging compensation (DCARC paper Section IV-V) designed from the nominal plant."""
    return _adaptive("DCARC1", "pid", GAMMA_PAPER, plant, bandwidth, harmonics, pitch, Ts)


def dcarc2(plant, bandwidth: float | None = None, *, harmonics: int | None = None, pitch: float | None = None,
           Ts: float | None = None) -> Design:
    """DCARC without cogging compensation (cogging rates 0), DCARC paper Section V."""
    return _adaptive("DCARC2", "pid", GAMMA_PAPER[:3] + (0.0,) + GAMMA_PAPER[4:], plant, bandwidth, harmonics,
                     pitch, Ts)


def dcarc1_fast(plant, bandwidth: float | None = None, *, harmonics: int | None = None,
                pitch: float | None = None, Ts: float | None = None) -> Design:
    """DCARC1-fast: DCARC1 with the error-differenced velocity, eq (37) and gamma_M 100 times the paper's."""
    return _adaptive("DCARC1-fast", "pid", GAMMA_FAST, plant, bandwidth, harmonics, pitch, Ts,
                     {"velocity": "error_difference", "adaptation": "integration_by_parts"})


def arc(plant, bandwidth: float | None = None, *, harmonics: int | None = None, pitch: float | None = None,
        Ts: float | None = None) -> Design:
    """ARC with the state regressor (DCARC paper Section III): its phi_M = -(y_d'' - k1 e') adds
    M k1 to the derivative gain, so its crossover ratio is its own (pattern ``arc``)."""
    return _adaptive("ARC", "arc", GAMMA_PAPER, plant, bandwidth, harmonics, pitch, Ts)


# ---- PADOB paper: DOB, PI-DOB, PADOB ---------------------------------------------------------

def _dob_params(preset: str, structure: str, plant, bandwidth, Ts) -> tuple[dict, Nominal, float, float, dict, list]:
    nom = nominal_of(plant, Ts)
    if nom.Ts is None:
        raise ValueError(f"Ts = None is invalid for {preset}: accepted is the sample period in s (the Q-filter "
                         "is discretized at it): give Ts=, or a Scenario")
    notes = list(nom.notes)
    w, bw = _rate(structure, bandwidth, nom.Ts)
    g = PT.dob_gains(nom.M, w)
    nyq = 0.5 / nom.Ts
    if not g["q_bandwidth"] < nyq:
        raise ValueError(f"bandwidth = {bw:g} Hz is invalid for {preset} at Ts = {nom.Ts:g} s: its Q-filter would "
                         f"sit at {g['q_bandwidth']:.4g} Hz, above the Nyquist frequency {nyq:g} Hz; accepted is a "
                         f"bandwidth below {PT.bandwidth_of(structure, 2 * math.pi * nyq / PT.Q_RATIO):.4g} Hz")
    if g["q_bandwidth"] > Q_NYQUIST_FRACTION * nyq:
        notes.append(f"{preset}: the Q-filter at {g['q_bandwidth']:.4g} Hz is less than 25 times below the Nyquist "
                     f"frequency {nyq:g} Hz (the presets' margin): its discretization and the encoder's quantization "
                     "noise in tau_hat (about Mn (2 pi f_Q)^2 q / sqrt(12)) grow")
    params = {"Mn": nom.M, "Bn": nom.B, "K0": g["K0"], "lam": g["lam"], "q_kind": "binomial",
              "q_order": PT.Q_ORDER, "q_bandwidth": g["q_bandwidth"]}
    pattern = {**g, "closed_loop_poles": [[-g["K0"] / nom.M, 0.0], [-g["lam"], 0.0]]}
    return params, nom, w, bw, pattern, notes


def dob(plant, bandwidth: float | None = None, *, Ts: float | None = None) -> Design:
    """Eq (14) of the PADOB paper with the classical DOB (binomial Q of order 3)."""
    params, nom, w, bw, pat, notes = _dob_params("DOB", "dob", plant, bandwidth, Ts)
    pat.pop("KI")
    return Design("DOB", params, bw, "dob", w, pat, nom, tuple(notes))


def pi_dob(plant, bandwidth: float | None = None, *, Ts: float | None = None) -> Design:
    """The PADOB paper's baseline: a PI on S with the classical DOB, KI = lambda K0 / 4."""
    params, nom, w, bw, pat, notes = _dob_params("PI-DOB", "pi-dob", plant, bandwidth, Ts)
    params["KI"] = pat["KI"]
    return Design("PI-DOB", params, bw, "pi-dob", w, pat, nom, tuple(notes))


def padob(plant, bandwidth: float | None = None, *, Ts: float | None = None) -> Design:
    """PADOB (PADOB paper (12)-(18)): the DOB phase of :func:`dob`, K1 = K2 = K0/2 (the learning
    contracts at every frequency of the ideal loop iff K1 + K2 < 2 K0, dead-beat at DC at K0), and
    the learning low-pass at 1.5 times the Q bandwidth, taps for the presets' transition at this Ts."""
    params, nom, w, bw, pat, notes = _dob_params("PADOB", "dob", plant, bandwidth, Ts)
    pat.pop("KI")
    cutoff = LEARNING_OF_Q * params["q_bandwidth"]
    nyq = 0.5 / nom.Ts
    if not cutoff < nyq:
        cutoff = 0.5 * nyq
        notes.append(f"PADOB: the learning cut-off is set to half the Nyquist frequency, {cutoff:g} Hz")
    taps = int(2 * round((TAPS_CUTOFF_TS / (cutoff * nom.Ts) - 1) / 2) + 1)
    params.update({"K1": 0.5 * params["K0"], "K2": 0.5 * params["K0"], "learning_cutoff": cutoff,
                   "learning_taps": max(taps, 1)})
    pat.update({"K1": params["K1"], "K2": params["K2"], "learning_cutoff": cutoff, "learning_taps": params["learning_taps"]})
    return Design("PADOB", params, bw, "dob", w, pat, nom, tuple(notes))


#: the preset name -> its design function
CONTROLLERS = {"PID": pid, "DCARC1": dcarc1, "DCARC2": dcarc2, "DCARC1-fast": dcarc1_fast, "ARC": arc,
               "DOB": dob, "PI-DOB": pi_dob, "PADOB": padob}


def design(controller: str, plant, bandwidth: float | None = None, **kw) -> Design:
    """The design of the preset ``controller`` (one of :data:`CONTROLLERS`)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"controller = {controller!r} is invalid: accepted is one of {', '.join(CONTROLLERS)}")
    return CONTROLLERS[controller](plant, bandwidth, **kw)
