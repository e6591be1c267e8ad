"""``export_c``: a scenario's controller as the C99 module ``NAME.h`` / ``NAME.c`` in a directory."""

from __future__ import annotations

import tempfile
from pathlib import Path

from ..codegen import CModule, generate
from ..codegen.build import CFLAGS, CompilerMissing, compile_check, compiler
from ..files import OutputSet, atomic_write, check_writable_dir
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


def export_c(scenario, controller, out, precision: str = "float64", check: bool = True) -> list[Path]:
    """Write ``NAME.h`` and ``NAME.c`` of ``controller`` (a name, or a list of names) into the
    directory ``out`` as one output set (:class:`linmotor.files.OutputSet`: a new directory, or one
    linmotor wrote before, whose earlier modules this set replaces); returns the paths written.

    ``scenario``: a :class:`linmotor.Scenario` or the name or path of one. With ``check`` and a C
    compiler on the machine (:func:`compiled_here` says whether there is one) each module is first
    compiled with :data:`linmotor.codegen.build.CFLAGS` (strict C99, warnings as errors); when one
    does not compile nothing is written.
    """
    if isinstance(scenario, (str, Path)):
        from ..scenarios import load

        scenario = load(str(scenario))
    names = [controller] if isinstance(controller, str) else list(controller)
    modules = [module_of(scenario, n, precision) for n in names]
    out = Path(out)
    check_writable_dir(out, "out")
    with OutputSet(out) as staged:
        for m in modules:
            for name, text in m.files.items():
                with atomic_write(staged.path / name) as f:
                    f.write(text)
        if check and compiled_here():
            with tempfile.TemporaryDirectory() as tmp:
                for m in modules:
                    compile_check(m, staged.path, CFLAGS, obj_dir=Path(tmp))
        staged.publish()
    return [out / name for m in modules for name in m.files]
