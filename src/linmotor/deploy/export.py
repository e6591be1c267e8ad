"""``export_c``: a scenario's controller as the C99 module ``NAME.h`` / ``NAME.c`` in a directory."""

from __future__ import annotations

import tempfile
from pathlib import Path

from ..codegen import CModule, generate
from ..codegen.build import CFLAGS, CompilerMissing, compile_check, compiler
from ..files import atomic_write
from ..sim.engine import prepare

__all__ = ["compiled_here", "export_c", "module_of"]


def compiled_here() -> bool:
    """Whether a C compiler is on this machine to check an exported module with."""
    try:
        compiler()
    except CompilerMissing:
        return False
    return True


def module_of(scenario, controller: str, precision: str = "float64") -> CModule:
    """The C module of ``controller`` as ``scenario`` configures it (its values compiled for a run
    of the scenario: sample period, filters designed at it, the first measured position)."""
    c = scenario.controller(controller)
    prep = prepare(scenario.stage, c, scenario.reference, scenario.duration, scenario.options, sample=False)
    return generate(c, prep.cc, precision=precision, origin=f" from scenario {scenario.name!r}")


def export_c(scenario, controller: str, out, precision: str = "float64", check: bool = True) -> list[Path]:
    """Write ``NAME.h`` and ``NAME.c`` of ``controller`` into the directory ``out``; returns their paths.

    ``scenario``: a :class:`linmotor.Scenario` or the name or path of one. With ``check`` and a C
    compiler on the machine (:func:`compiled_here` says whether there is one) the module is first
    compiled with :data:`linmotor.codegen.build.CFLAGS` (strict C99, warnings as errors); a module
    that does not compile is not written.
    """
    if isinstance(scenario, (str, Path)):
        from ..scenarios import load

        scenario = load(str(scenario))
    m = module_of(scenario, controller, precision)
    if check and compiled_here():
        with tempfile.TemporaryDirectory() as tmp:
            for name, text in m.files.items():
                (Path(tmp) / name).write_text(text, encoding="utf-8")
            compile_check(m, Path(tmp), CFLAGS)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in m.files.items():
        with atomic_write(out / name) as f:
            f.write(text)
        paths.append(out / name)
    return paths
