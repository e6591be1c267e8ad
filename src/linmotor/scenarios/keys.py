"""What a key path of a scenario is, as an axis says it: its name and unit (``payload [kg]`` for
``plant.motor.payload``, ``friction fc [V]`` for ``plant.forces[1].fc`` in a scenario in volts).

The units come from the components' field specs (:mod:`linmotor.components`): a field declared
``force=True`` is in V in a scenario with ``plant.units = "V"``. A controller parameter has no
declared unit (its preset's documentation gives it): its label is the controller and the name.
"""

from __future__ import annotations

import re

from .. import components as C
from ..sim.result import pretty_unit

#: the hand-written tables' fields: (name, unit in N units, unit in V units)
MOTOR = {"mass": ("mass", "kg", "V/(m/s^2)"), "viscous": ("viscous", "N/(m/s)", "V/(m/s)"),
         "payload": ("payload", "kg", "kg"), "kf": ("force constant kf", "N/V", "N/V"),
         "ke": ("back-EMF constant ke", "V/(m/s)", "V/(m/s)"), "R": ("resistance R", "ohm", "ohm")}
PLANT = {"x0": ("initial position x0", "m"), "v0": ("initial velocity v0", "m/s")}
TOP = {"duration": ("duration", "s")}
#: the fixed tables by their key path, and their component kinds
TABLES = {"sim": "sim", "encoder": "encoder", "actuator": "actuator", "plant.flexible": "flexible",
          "plant.amplifier": "amplifier", "plant.external": "external", "reference.init_filter": "init_filter"}


def _field_unit(cls, name: str, volts: bool) -> str | None:
    for f, s in C.field_specs(cls):
        if f.name == name:
            if s.unit and s.force and volts:
                return s.unit.replace("N", "V", 1)
            return s.unit
    return None


def name_and_unit(cfg, path: str) -> tuple[str, str | None]:
    """``(name, unit)`` of a scenario's key path: ``("payload", "kg")``; the unit is None where none
    is declared (a controller's parameter, a key of a plugin's component without a unit)."""
    volts = getattr(getattr(cfg, "plant", None), "units", "N") == "V"
    if path in TOP:
        return TOP[path]
    m = re.fullmatch(r"plant\.motor\.(\w+)", path)
    if m and m.group(1) in MOTOR:
        name, n_unit, v_unit = MOTOR[m.group(1)]
        return name, v_unit if volts else n_unit
    m = re.fullmatch(r"plant\.(x0|v0)", path)
    if m:
        return PLANT[m.group(1)]
    m = re.fullmatch(r"plant\.forces\[(-?\d+)\]\.(\w+)", path)
    if m:
        i, field = int(m.group(1)), m.group(2)
        forces = cfg.plant.forces
        if -len(forces) <= i < len(forces):
            tag = forces[i].type
            entry = C.entries("force").get(tag)
            unit = _field_unit(entry.cls, field, volts) if entry else None
            return f"{tag.replace('_', ' ')} {field}", unit
    m = re.fullmatch(r"reference\.(\w+)", path)
    if m and m.group(1) != "init_filter":
        entry = C.entries("reference").get(cfg.reference.type)
        unit = _field_unit(entry.cls, m.group(1), False) if entry else None
        return f"reference {m.group(1)}", unit
    for table, kind in TABLES.items():
        if path.startswith(table + ".") and "." not in path[len(table) + 1:]:
            field = path[len(table) + 1:]
            return f"{table.split('.')[-1].replace('_', ' ')} {field}", _field_unit(C.entry(kind).cls, field, volts)
    m = re.fullmatch(r"controllers\[([^\]]+)\]\.params\.(\w+)", path)
    if m:
        return f"{m.group(1).strip(chr(39) + chr(34))} {m.group(2)}", None
    return path, None


def label(cfg, path: str) -> str:
    """The axis label of a key path: ``payload [kg]``, ``friction fc [V]``, ``PID kp`` (no unit
    declared)."""
    name, unit = name_and_unit(cfg, path)
    return f"{name} [{pretty_unit(unit)}]" if unit else name
