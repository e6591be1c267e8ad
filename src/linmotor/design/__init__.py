"""Controllers designed from the plant: ``lm.design.pid(stage, bandwidth=50)`` and one function
for each preset (``dcarc1``, ``dcarc2``, ``dcarc1_fast``, ``arc``, ``dob``, ``pi_dob``, ``padob``).

Each computes every parameter of its preset from the nominal plant (:mod:`.nominal`: a stage, a
scenario or an identification record) by the rules of :mod:`.laws` and the pole patterns of
:mod:`.pattern`, and returns a :class:`~linmotor.design.laws.Design` (``params`` by name,
``build()`` the controller); :func:`~linmotor.design.check.loop_check` measures the designed loop's
crossover and margins on the loop model as simulated. See docs/designing.md.

The names are loaded on first use (the package itself imports nothing heavy).
"""

from __future__ import annotations

import importlib

#: public name -> module of this package that defines it
_NAMES = {"Design": "laws", "CONTROLLERS": "laws", "design": "laws", "nominal_of": "laws", "pid": "laws",
          "dcarc1": "laws", "dcarc2": "laws", "dcarc1_fast": "laws", "arc": "laws", "dob": "laws",
          "pi_dob": "laws", "padob": "laws", "Nominal": "nominal", "from_stage": "nominal",
          "from_estimate": "nominal", "with_estimate": "nominal", "loop_check": "check"}

__all__ = sorted(_NAMES)


def __getattr__(name: str):
    mod = _NAMES.get(name)
    if mod is None:
        raise AttributeError(f"module 'linmotor.design' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(_NAMES) | {"laws", "nominal", "pattern", "check"})
