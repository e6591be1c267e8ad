"""The true plant of a DCARC scenario in the paper's normalized units, and DCARC's theta of it:
what the reproduction (parameter-estimate figures, the identification section) compares the
estimates with."""

from __future__ import annotations

import math

from .. import scenarios
from ..plant import CoggingHarmonics, Friction


def true_plant(sc) -> dict:
    """The true plant of a DCARC scenario (a loaded Scenario or a scenario name) in the paper's
    normalized units, every force-like value divided by the force constant kf: ``M`` [V/(m/s^2)]
    (mover and payload), ``B`` [V/(m/s)], ``Af`` [V] (Coulomb level), the cogging series
    ``pitch`` [m], ``harmonics``, ``amplitudes`` [V] and ``phases`` [rad], and ``d`` [V] (the
    constant external force). Read from the scenario's Stage (docs/assumptions.md (DCARC section)).

    M is mass/kf + payload/kf, the paper's 0.1 + 5/69: the Stage holds the file's normalized values
    times kf, and each of them divided by kf gives the file's value back, whereas total_mass/kf
    would round the SI sum (6.9 + 5 kg) first and differ from 0.1 + 5/69 in the last bit.
    """
    if isinstance(sc, str):
        sc = scenarios.load(sc)
    plant = sc.stage.plant
    m = plant.motor
    kf = m.kf
    cog = next((f for f in plant.forces if isinstance(f, CoggingHarmonics)), None)
    amps = () if cog is None else tuple(a / kf for a in cog.amplitudes)
    return {
        "M": m.mass / kf + m.payload / kf, "B": m.viscous / kf,
        "Af": sum(f.fc for f in plant.forces if isinstance(f, Friction)) / kf,
        "pitch": None if cog is None else cog.pitch,
        "harmonics": () if cog is None else tuple(cog.harmonics or range(1, len(amps) + 1)),
        "amplitudes": amps,
        "phases": () if cog is None else tuple(cog.phases or (0.0,) * len(amps)),
        "d": plant.external.bias / kf,
    }


def true_theta(sc, q: int = 3) -> dict:
    """The true plant's theta (DCARC's parameter vector) in normalized units: M, B, Af (= Fc), Ar
    (harmonics 1..q of the cogging, 0 where the plant has none), d; from :func:`true_plant`."""
    t = true_plant(sc)
    out = {"M": t["M"], "B": t["B"], "Af": t["Af"]}
    for h in range(1, q + 1):
        i = t["harmonics"].index(h) if h in t["harmonics"] else None
        a, ph = (0.0, 0.0) if i is None else (t["amplitudes"][i], t["phases"][i])
        out[f"Ar{h}s"] = a * math.cos(ph)
        out[f"Ar{h}c"] = a * math.sin(ph)
    out["dn"] = t["d"]
    return out
