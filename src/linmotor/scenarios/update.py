"""A scenario updated from identified values: the base with only what a fit measured replaced.

:func:`with_motion` takes the estimates of ``identify motion`` (mass, viscous, Coulomb level,
bias, and the cogging series when it was fitted), :func:`with_cogging` those of ``identify
cogging`` (the cogging series); everything else of the base (reference, encoder, delay, u_max,
sim, controllers, windows, the force terms the fit does not model) is kept as the base's
validated configuration holds it. :func:`render` writes the TOML text with a header saying which
values came from which file. See docs/identify.md (*Updating a scenario*).

Units: an estimate in N (SI) written into a base whose ``plant.units`` is V is divided by the
base's ``motor.kf`` [N/V], one in V (per volt of input) written into a base in N multiplied by it;
the notes say so.
"""

from __future__ import annotations

import math

import tomli_w


def _factor(est_units: str, data: dict) -> tuple[float, str | None]:
    """(factor from the estimate's units to the base's plant units, a note or None)."""
    units, kf = data["plant"]["units"], float(data["plant"]["motor"]["kf"])
    if est_units == units:
        return 1.0, None
    if est_units == "N":   # SI estimate into a base in volts
        return 1.0 / kf, f"converted from N to the base's V with its motor.kf = {kf:g} N/V"
    return kf, f"converted from V to the base's N with its motor.kf = {kf:g} N/V"


def _cogging_entry(pitch, harmonics, amplitudes, phases, factor) -> dict:
    return {"type": "cogging_harmonics", "pitch": float(pitch), "amplitudes": [float(a) * factor for a in amplitudes],
            "phases": [float(p) for p in phases], "harmonics": [int(h) for h in harmonics]}


def _put_cogging(data: dict, entry: dict) -> str:
    """Replace the base's cogging terms by ``entry`` (at the first one's place); its key path."""
    forces = data["plant"].setdefault("forces", [])
    where = [i for i, f in enumerate(forces) if str(f.get("type", "")).startswith("cogging")]
    i = where[0] if where else 0
    kept = [f for j, f in enumerate(forces) if j not in where]
    kept.insert(i, entry)
    data["plant"]["forces"] = kept
    return f"plant.forces[{i}]"


def _clean(data: dict) -> dict:
    """Drop the empty tables the validated configuration holds (as :func:`loader.to_toml` does)."""
    if not data.get("plugins"):
        data.pop("plugins", None)
    for c in data.get("controllers", []):
        if not c.get("params"):
            c.pop("params", None)
    if not data.get("windows"):
        data.pop("windows", None)
    return data


def with_motion(cfg, est, controller: tuple | None = None) -> tuple[dict, list, list]:
    """(scenario dict, replaced values as (key path, value, unit text), notes) of the base ``cfg``
    (a validated ScenarioCfg) with the rigid-body estimates of ``est`` (a
    :class:`linmotor.identify.motion.MotionEstimate`) in place of its own.

    The mass estimate is the total the input accelerates: ``motor.mass`` gets it minus the base's
    ``payload`` (kept); the viscous estimate is every viscous part (motor, friction ``b``, the
    back-EMF ``kf ke / R``): ``motor.viscous`` gets it minus the others (kept). The Coulomb level
    goes into the first ``friction`` term's ``fc`` (a friction term is added if the base has none),
    the bias into ``external.bias``, a fitted cogging series in place of the base's cogging terms.
    ``controller`` = (name, params): that controller entry's params replaced (or the entry added).
    ValueError when a value cannot be placed (a negative mass left for the mover).
    """
    data = cfg.model_dump(mode="python", exclude_none=True)
    plant = data["plant"]
    motor = plant["motor"]
    k, note = _factor(est.units, data)
    notes = [f"the estimates are {note}"] if note else []
    if est.units == "N" and est.kf != 1.0 and not math.isclose(est.kf, motor["kf"], rel_tol=1e-9):
        notes.append(f"the fit's kf = {est.kf:g} N/V differs from the base's motor.kf = {motor['kf']:g} N/V: the "
                     "estimates are written as forces in N and the base keeps its kf")
    kf = float(motor["kf"])
    unit = {"mass": "kg" if plant["units"] == "N" else "V/(m/s^2)", "viscous": "N/(m/s)" if plant["units"] == "N"
            else "V/(m/s)", "force": plant["units"]}
    payload = float(motor.get("payload", 0.0)) * (1.0 if plant["units"] == "N" else 1.0 / kf)
    mass = est.mass * k - payload
    if not mass > 0:
        raise ValueError(f"the mass estimate {est.mass * k:.6g} {unit['mass']} minus the base's payload leaves "
                         f"{mass:.6g} for plant.motor.mass: accepted is a positive mass (lower the base's payload)")
    replaced = [("plant.motor.mass", mass, unit["mass"] + (f" (total {est.mass * k:.6g} with the base's payload)"
                                                           if payload else ""))]
    motor["mass"] = float(mass)
    forces = plant.setdefault("forces", [])
    others = sum(float(f.get("b", 0.0)) for f in forces if f.get("type") == "friction")
    if motor.get("ke") is not None and motor.get("R") is not None:
        emf = kf * float(motor["ke"]) / float(motor["R"])
        others += emf if plant["units"] == "N" else emf / kf
    viscous = est.viscous * k - others
    if viscous < 0:
        notes.append(f"the viscous estimate {est.viscous * k:.4g} is below the base's other viscous parts "
                     f"({others:.4g}); plant.motor.viscous is written as 0")
        viscous = 0.0
    motor["viscous"] = float(viscous)
    replaced.append(("plant.motor.viscous", viscous, unit["viscous"] + (" (the base's friction b and back-EMF "
                                                                        "parts kept)" if others else "")))
    fc = max(est.coulomb * k, 0.0)
    if est.coulomb < 0:
        notes.append(f"the Coulomb estimate {est.coulomb * k:.4g} is negative; the friction's fc is written as 0")
    fr = [i for i, f in enumerate(forces) if f.get("type") == "friction"]
    if fr:
        forces[fr[0]]["fc"] = float(fc)
        i = fr[0]
    else:
        forces.append({"type": "friction", "fc": float(fc)})
        i = len(forces) - 1
    replaced.append((f"plant.forces[{i}].fc", fc, unit["force"] + " (Coulomb level of the friction term)"))
    plant.setdefault("external", {})["bias"] = float(est.bias * k)
    replaced.append(("plant.external.bias", est.bias * k, unit["force"]))
    if est.cogging:
        c = est.cogging
        where = _put_cogging(data, _cogging_entry(c["pitch"], c["harmonics"], c["amplitudes"], c["phases"], k))
        replaced.append((where, "cogging_harmonics", f"pitch {c['pitch']:g} m, harmonics "
                         + ", ".join(str(h) for h in c["harmonics"]) + f", amplitudes in {unit['force']}"))
    if controller is not None:
        name, params = controller
        ctrls = data.setdefault("controllers", [])
        hit = [c for c in ctrls if c.get("name") == name]
        if hit:
            hit[0]["params"] = dict(params)
        else:
            ctrls.append({"name": name, "params": dict(params)})
        replaced.append((f"controllers[{name}].params", "theta0, theta_min, theta_max, ...",
                         "the DCARC preset's suggested theta (input units)"))
    return _clean(data), replaced, notes


def with_cogging(cfg, est) -> tuple[dict, list, list]:
    """(scenario dict, replaced values, notes) of the base ``cfg`` with its cogging terms replaced by
    the series of ``est`` (a :class:`linmotor.identify.cogging.CoggingEstimate`, forces in N)."""
    data = cfg.model_dump(mode="python", exclude_none=True)
    k, note = _factor("N", data)
    where = _put_cogging(data, _cogging_entry(est.pitch, est.harmonics, est.amplitudes, est.phases, k))
    replaced = [(where, "cogging_harmonics", f"pitch {est.pitch:.6g} m, harmonics 1..{len(est.harmonics)}, "
                 f"amplitudes in {data['plant']['units']}")]
    return _clean(data), replaced, [f"the map's forces are {note}"] if note else []


def render(data: dict, command: str, source: str, base: str, replaced: list, notes: list) -> str:
    """TOML text of ``data`` headed by comments: which values came from ``source`` by ``command``,
    the rest as in ``base``."""
    head = [f"# {base} with the values identified from {source} by linmotor {command};",
            "# every other value is the base's (defaults filled in). Check: linmotor validate FILE.", "#",
            f"# From {source}:"]
    for key, value, unit in replaced:
        v = f"{value:.9g}" if isinstance(value, float) else str(value)
        head.append(f"#   {key} = {v}  [{unit}]")
    head += [f"# Note: {n}" for n in notes]
    return "\n".join(head) + "\n" + tomli_w.dumps(data)
