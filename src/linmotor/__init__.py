"""linmotor: precision motion control of permanent-magnet linear motors.

``import linmotor as lm`` gives the whole public API by name (loaded on first use, so that the
import itself stays light)::

    stage = lm.Stage(lm.Plant(lm.Motor(3.0), (lm.Friction(fc=6.0),)), lm.Encoder(1e-7))
    res = lm.simulate(stage, lm.PIDFF(kp=36000, kd=112), lm.Sinusoid(0.05, 6.0), duration=1.0)
    sc = lm.load_scenario("dcarc-case1-set1"); r = sc.run("DCARC1")
    df = r.to_pandas(); fig = r.plot(); r.save("run.npz"); r = lm.load_result("run.npz")
    d = lm.design.pid(sc, bandwidth=60.0); d.params["kp"]; ctrl = d.build()
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: public name -> module that defines it
_EXPORTS = {
    # the world
    "Motor": "linmotor.plant", "Plant": "linmotor.plant", "CoggingHarmonics": "linmotor.plant",
    "CoggingTable": "linmotor.plant", "Friction": "linmotor.plant", "LuGre": "linmotor.plant",
    "ExternalForce": "linmotor.plant", "SineStep": "linmotor.plant", "FlexibleMode": "linmotor.plant",
    "CurrentLoop": "linmotor.plant", "Encoder": "linmotor.plant.sensors", "Actuator": "linmotor.plant.actuator",
    "Stage": "linmotor.plant.stage", "ForceTerm": "linmotor.plant", "ForceLaw": "linmotor.plant.forces",
    # references
    "Sinusoid": "linmotor.reference", "Cosine": "linmotor.reference.sinusoid", "PointToPoint": "linmotor.reference",
    "InitializationFilter": "linmotor.reference", "Reference": "linmotor.reference",
    "TableReference": "linmotor.reference",
    "Window": "linmotor.reference.base",
    # controllers
    "Controller": "linmotor.control.base", "ControlContext": "linmotor.control.base",
    "CompiledController": "linmotor.control.base", "PIDFF": "linmotor.control.pid",
    "ARC": "linmotor.control.arc", "DCARC": "linmotor.control.arc", "DOBController": "linmotor.control.dob",
    "QFilter": "linmotor.control.dob", "PADOB": "linmotor.control.padob",
    "make_controller": ("linmotor.control.registry", "make"),
    "presets": ("linmotor.control.registry", "presets"),
    # running
    "simulate": "linmotor.sim", "prepare": "linmotor.sim", "SimOptions": "linmotor.sim",
    "Result": "linmotor.sim", "SimulationDiverged": "linmotor.sim", "RunInfo": "linmotor.sim.run_info",
    "Failure": "linmotor.sim.run_info", "load_result": "linmotor.sim.result",
    # declaring components: named array layouts, registered types and their field specs
    "Layout": "linmotor.layout", "Block": "linmotor.layout", "block": "linmotor.layout",
    "register": "linmotor.components", "spec": "linmotor.components", "check_fields": "linmotor.components",
    # scenarios
    "load_scenario": ("linmotor.scenarios", "load"), "Scenario": "linmotor.scenarios",
    "ScenarioError": "linmotor.errors", "builtin_scenarios": ("linmotor.scenarios", "builtin_names"),
    # deployment: the C export, software and hardware in the loop
    "export_c": "linmotor.deploy.export", "runtime": "linmotor.deploy.runtime", "Runtime": "linmotor.deploy.runtime",
    # sweeps: many runs of one scenario with key paths varied
    "Sweep": "linmotor.sweeps",
    # controllers designed from the plant: lm.design.pid(stage, bandwidth=50), ...
    "design": ("linmotor.design", None),
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    where = _EXPORTS.get(name)
    if where is None:
        raise AttributeError(f"module 'linmotor' has no attribute {name!r}")
    mod, attr = where if isinstance(where, tuple) else (where, name)
    module = importlib.import_module(mod)
    value = module if attr is None else getattr(module, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted({n for n in globals() if not n.startswith("_") and n not in ("annotations", "importlib")}
                  | set(_EXPORTS))
