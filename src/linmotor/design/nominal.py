"""The nominal plant a design starts from, in the units of the control input.

A controller's parameters are in the units of the input it commands (V in the DCARC paper, N in
the PADOB paper's scenarios): ``M = m/kf`` [u/(m/s^2)], ``B = b/kf`` [u/(m/s)], ``A_f = F_c/kf``
[u], the DCARC paper's normalized parameters (its footnote 2). :func:`from_stage` reads them off a
stage (the total moving mass, the motor's viscous coefficient plus the friction terms' viscous
parts, the friction terms' Coulomb levels, the cogging terms' pitch and largest amplitude);
:func:`from_estimate` off the JSON record of ``linmotor identify motion --json``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

__all__ = ["Nominal", "from_estimate", "from_stage", "with_estimate"]


@dataclass(frozen=True)
class Nominal:
    """The nominal plant of a design, in input units (``u``: the input's unit, V or N).

    ``M`` [u/(m/s^2)] > 0, ``B`` [u/(m/s)] >= 0, ``Af`` [u] >= 0: the rigid-body model of the
    DCARC paper's eq (1) normalized by ``kf`` [N/u]; ``pitch`` [m] and ``cogging`` [u] (the
    largest harmonic amplitude) of the cogging force, None when the plant has none; ``u_max`` [u]
    the input limit (inf: none); ``Ts`` [s] the sample period; ``delay`` samples of computation
    delay; ``source`` where the values come from.
    """

    M: float
    B: float = 0.0
    Af: float = 0.0
    kf: float = 1.0
    pitch: float | None = None
    cogging: float | None = None
    u_max: float = math.inf
    Ts: float | None = None
    delay: int = 0
    source: str = ""
    notes: tuple = field(default=())
    #: the units of an identification record ("N": SI, divided by its kf; "V": per volt); None for a stage
    units: str | None = None

    def __post_init__(self):
        for name, lo in (("M", "> 0"), ("B", ">= 0"), ("Af", ">= 0"), ("kf", "> 0")):
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and math.isfinite(v) and (v > 0 if lo == "> 0" else v >= 0)
            if not ok:
                raise ValueError(f"nominal {name} = {v!r} is invalid: accepted is a finite number {lo}"
                                 + (f" (from {self.source})" if self.source else ""))

    @property
    def unit(self) -> str:
        """The input's unit: N when kf = 1 (the input is the force), V otherwise."""
        return "N" if self.kf == 1.0 else "V"

    def as_dict(self) -> dict:
        return {"M": self.M, "B": self.B, "Af": self.Af, "kf": self.kf, "pitch": self.pitch,
                "cogging_amplitude": self.cogging, "u_max": self.u_max if math.isfinite(self.u_max) else None,
                "Ts": self.Ts, "delay": self.delay, "input_unit": self.unit, "source": self.source}


def from_stage(stage, options=None, source: str = "") -> Nominal:
    """The nominal plant of a :class:`linmotor.Stage` (and, given, the sample period and delay of
    its :class:`linmotor.SimOptions`)."""
    p = stage.plant
    m = p.motor
    kf = float(m.kf)
    viscous = float(m.viscous)
    coulomb = 0.0
    pitch = None
    amp = None
    for t in p.forces:
        kind = type(t).__name__
        if kind in ("Friction", "LuGre"):
            coulomb += float(getattr(t, "fc", 0.0))
            viscous += float(getattr(t, "b", 0.0) or 0.0)
        elif kind == "CoggingHarmonics":
            a = max((abs(float(x)) for x in t.amplitudes), default=0.0)
            if pitch is None or a > (amp or 0.0):
                pitch, amp = float(t.pitch), a
    u_max = float(stage.actuator.u_max)
    return Nominal(M=m.total_mass / kf, B=viscous / kf, Af=coulomb / kf, kf=kf, pitch=pitch,
                   cogging=None if amp is None else amp / kf, u_max=u_max,
                   Ts=None if options is None else float(options.Ts),
                   delay=0 if options is None else int(options.delay), source=source or "the scenario's plant")


def _number(rec: dict, key: str, where: str, positive: bool = False) -> float:
    v = rec.get(key)
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and (v > 0 or not positive)
    if not ok:
        raise ValueError(f"{where}: {key} = {v!r} is invalid: accepted is a finite number"
                         + (" > 0" if positive else "") + " (the JSON of linmotor identify motion --json)")
    return float(v)


def from_estimate(rec: dict, where: str = "estimate") -> Nominal:
    """The nominal plant of an identification record (``linmotor identify motion --json``): in
    ``units`` N the estimates are SI and divided by its ``kf``; in V they are per volt already.
    A negative viscous or Coulomb estimate is taken as 0 (and noted)."""
    if not isinstance(rec, dict):
        raise ValueError(f"{where}: a {type(rec).__name__} is invalid: accepted is the JSON object of "
                         "linmotor identify motion --json")
    units = rec.get("units")
    if units not in ("N", "V"):
        raise ValueError(f"{where}: units = {units!r} is invalid: accepted is 'N' or 'V'")
    kf = _number(rec, "kf", where, positive=True) if "kf" in rec else 1.0
    to_in = 1.0 / kf if units == "N" else 1.0
    mass = _number(rec, "mass", where, positive=True)
    notes = []
    vals = {}
    for key in ("viscous", "coulomb"):
        v = _number(rec, key, where)
        if v < 0:
            notes.append(f"{where}: the {key} estimate {v:.4g} is negative; the design takes 0")
            v = 0.0
        vals[key] = v * to_in
    pitch = amp = None
    cog = rec.get("cogging")
    if cog:
        if not isinstance(cog, dict) or "pitch" not in cog or not cog.get("amplitudes"):
            raise ValueError(f"{where}: cogging = {cog!r} is invalid: accepted is null or an object with pitch "
                             "and amplitudes")
        pitch = _number(cog, "pitch", f"{where}: cogging", positive=True)
        amp = max(abs(float(a)) for a in cog["amplitudes"]) * to_in
    Ts = rec.get("Ts")
    return Nominal(M=mass * to_in, B=vals["viscous"], Af=vals["coulomb"], kf=kf, pitch=pitch, cogging=amp,
                   Ts=float(Ts) if isinstance(Ts, (int, float)) else None, source=where, notes=tuple(notes),
                   units=units)


def with_estimate(base: Nominal, est: Nominal) -> Nominal:
    """``base`` (a scenario's: input limit, sample period, delay, kf) with the plant values of an
    estimate (M, B, Af, cogging). An estimate in units N (SI values divided by its kf) is converted
    to the base's input unit with the base's kf; one in units V is per volt, the base's unit."""
    scale = est.kf / base.kf if est.units == "N" else 1.0
    return replace(base, M=est.M * scale, B=est.B * scale, Af=est.Af * scale,
                   pitch=est.pitch if est.pitch is not None else base.pitch,
                   cogging=(est.cogging * scale) if est.cogging is not None else base.cogging,
                   source=est.source, notes=base.notes + est.notes)
