"""A compiled controller as a self-contained C99 module: ``NAME.h`` and ``NAME.c``.

The structs are generated from the controller's own layouts (:class:`linmotor.layout.Layout`),
the declarations its numba step reads: every slot of the parameter and state arrays is a member
of ``NAME_params`` / ``NAME_state`` in the array's order (a block's two header slots, its start
and length, as ``<block>_start`` and ``<block>_len``, then its data as ``<block>[len]``), so a
struct has exactly the bytes of the array (all members one type, no padding). The state struct
ends with ``sig[NAME_N_SIGNALS]``, the signals the step writes (``NAME_SIG_<name>`` their
indices, ``NAME_signal_names`` their recorded names). ``NAME_params_default`` holds the values the
scenario compiled, ``NAME_init`` puts the state the run starts from.

The step's C body is written beside each built-in step (``codegen/c/*.c``, :data:`BODIES`), in
the same order of operations as the numba step, with these names defined by the module:
``real`` (double or float), ``params_t``, ``state_t``, ``LM_R(x)`` (a constant of type real),
``LM_ATAN``, ``LM_TANH``, ``LM_SIN``, ``LM_COS``, ``LM_SQRT``, ``LM_FABS``, ``LM_EXP``,
``LM_ERR(a, b)`` (the difference of two positions, formed in double), ``RF_pos`` .. ``RF_jerk``
(the reference row), ``G(name)`` (a signal's index), ``PLEN(block)`` / ``SLEN(block)`` (a
block's length), macros ``<prefix>_<slot>`` of further layouts the body names, and
``LM_STEP_SIGNATURE``. A plugin controller gives its own body as the class attribute
``c_body`` (a :class:`CBody`).

Positions stay double at the interface (``y`` and the reference row): a position of 0.1 m held
in a float has a resolution of 7.5 nm, coarser than the tracking errors the controllers work on.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from ..layout import Layout
from ..reference.base import ROW

__all__ = ["BODIES", "CBody", "CModule", "PRECISIONS", "c_identifier", "generate"]

#: the arithmetic of the exported module
PRECISIONS = ("float64", "float32")
_REAL = {"float64": "double", "float32": "float"}
_MATH = ("ATAN", "TANH", "SIN", "COS", "SQRT", "FABS", "EXP")


@dataclass(frozen=True)
class CBody:
    """The C of a step: files of :mod:`linmotor.codegen` (``c/<file>``) or its own ``text``, and the
    further layouts it names, as ``{prefix: Layout}`` (macros ``<prefix>_<slot>``)."""

    files: tuple = ()
    text: str = ""
    layouts: dict = field(default_factory=dict)
    #: a ``static void NAME(const params_t *p, state_t *s)`` of the body that ``NAME_init`` calls after
    #: putting the initial state
    init: str = ""

    def source(self) -> str:
        parts = [resources.files(__package__).joinpath("c", f).read_text(encoding="utf-8") for f in self.files]
        return "\n".join(parts + ([self.text] if self.text else []))


def _bodies() -> dict:
    from ..control import arc, dob

    filt = {"F": dob.FILTER, "FS": dob.FILTER_STATE}
    return {
        "linmotor.control.pid.pid_step": CBody(("pid.c",)),
        "linmotor.control.arc.arc_step": CBody(("arc.c",), layouts={"TH": arc.THETA}),
        "linmotor.control.dob.dob_step": CBody(("dob_block.c", "dob.c"), layouts=filt, init="lm_init"),
        "linmotor.control.padob.padob_step": CBody(("dob_block.c", "padob.c"), layouts=filt, init="lm_init"),
    }


#: the C bodies of linmotor's own steps, by the step's qualified name
BODIES = _bodies()


def c_identifier(name: str) -> str:
    """A controller's name as a C identifier (``DCARC1-fast`` -> ``DCARC1_fast``)."""
    ident = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not ident or ident[0].isdigit():
        ident = "c_" + ident
    return ident


def step_name(step) -> str:
    """``module.name`` of a step function (a numba dispatcher's or placeholder's Python function)."""
    fn = getattr(step, "py_func", step)
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', getattr(fn, '__name__', '?'))}"


def body_of(controller, step) -> CBody:
    """The C body of a controller's step: its class's ``c_body``, else linmotor's own; ValueError
    naming the step when there is none."""
    own = getattr(type(controller), "c_body", None)
    if own is not None:
        if not isinstance(own, CBody):
            raise ValueError(f"controller {controller.name!r}: c_body = {own!r} is invalid: accepted is a "
                             "linmotor.codegen.CBody")
        return own
    name = step_name(step)
    if name not in BODIES:
        raise ValueError(f"controller {controller.name!r}: its step {name} has no C body: accepted is a built-in "
                         "controller or a class with a c_body attribute (a linmotor.codegen.CBody)")
    return BODIES[name]


def _number(x: float) -> str:
    x = float(x)
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    return repr(x)


def _members(layout: Layout | None, arr: np.ndarray, what: str, controller: str) -> list:
    """(member name, length or None for a scalar, values) of an array laid out by ``layout``."""
    if layout is None:
        raise ValueError(f"controller {controller!r}: its {what} array has no layout: accepted is a controller "
                         f"compiled with CompiledController(..., {what}_layout=...) to export it to C")
    arr = np.asarray(arr, dtype=np.float64)
    if layout.fixed == 0 and not layout.blocks:
        return [("unused", None, arr[:1])]  # an empty array is held as one zero (CompiledController)
    out = [(nm, None, arr[i:i + 1]) for i, nm in enumerate(layout.scalars)]
    names = set(layout.scalars) | set(layout.blocks)
    for b in layout.blocks:
        i = getattr(layout.at, b)
        for suffix, j in (("start", i), ("len", i + 1)):
            nm = f"{b}_{suffix}"
            if nm in names:
                raise ValueError(f"{layout.name}: slot {nm!r} is the name of block {b}'s header in C: accepted is "
                                 "a layout whose slots do not end in _start or _len after a block's name")
            out.append((nm, None, arr[j:j + 1]))
    end = layout.fixed
    for b in layout.blocks:
        i = getattr(layout.at, b)
        start, n = int(arr[i]), int(arr[i + 1])
        if start != end:
            raise ValueError(f"{layout.name}: block {b} starts at {start}, not {end}: accepted is an array "
                             f"{layout.name}.pack made")
        if n == 0:
            raise ValueError(f"controller {controller!r}: block {b} of {layout.name} is empty: accepted for a C "
                             "export is a block of at least one entry (C has no empty arrays)")
        out.append((b, n, arr[start:start + n]))
        end = start + n
    if end != arr.size:
        raise ValueError(f"{layout.name}: the array has {arr.size} entries, its layout {end}")
    return out


def _initializer(members) -> str:
    parts = []
    for nm, n, vals in members:
        if n is None:
            parts.append(f"    .{nm} = {_number(vals[0])}")
        elif not np.any(vals):
            parts.append(f"    .{nm} = {{0}}")
        else:
            rows = [", ".join(_number(v) for v in vals[i:i + 4]) for i in range(0, len(vals), 4)]
            parts.append(f"    .{nm} = {{\n        " + ",\n        ".join(rows) + "\n    }")
    return "{\n" + ",\n".join(parts) + "\n}"


def _struct(tag: str, members, real: str, tail: str = "") -> str:
    lines = [f"typedef struct {{"]
    for nm, n, _ in members:
        lines.append(f"    {real} {nm};" if n is None else f"    {real} {nm}[{n}];")
    if tail:
        lines.append(tail)
    lines.append(f"}} {tag};")
    return "\n".join(lines)


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


@dataclass(frozen=True)
class CModule:
    """An exported controller: its C identifier, precision, ``NAME.h`` and ``NAME.c`` texts, and the
    sizes of its structs in entries (parameters; state without and with the signals)."""

    name: str
    precision: str
    header: str
    source: str
    n_params: int
    n_state: int
    n_signals: int
    signal_names: tuple

    @property
    def files(self) -> dict:
        """``{file name: text}``: ``NAME.h`` and ``NAME.c``."""
        return {f"{self.name}.h": self.header, f"{self.name}.c": self.source}

    @property
    def digest(self) -> str:
        return hashlib.sha256((self.header + "\0" + self.source).encode()).hexdigest()[:16]


def generate(controller, cc, *, precision: str = "float64", name: str | None = None, origin: str = "") -> CModule:
    """The C module of the compiled controller ``cc`` of ``controller`` (its parameter and state
    values as compiled for one run); ``origin`` says where they come from (the scenario)."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision = {precision!r} is invalid: accepted is one of {', '.join(PRECISIONS)}")
    body = body_of(controller, cc.step)
    N = c_identifier(name or controller.name)
    real = _REAL[precision]
    pm = _members(cc.params_layout, cc.params, "params", controller.name)
    sm = _members(cc.state_layout, cc.state, "state", controller.name)
    sig_names = tuple(cc.signal_names)
    nsig = max(len(sig_names), 1)
    U = N.upper()
    h = [f"/* {N}: the controller {controller.name!r} as a C99 module, generated by linmotor{origin}.",
         f" * Arithmetic: {real}. No allocation; only <math.h>. The structs mirror the controller's",
         " * parameter and state arrays slot for slot (linmotor.layout). */",
         f"#ifndef LINMOTOR_{U}_H", f"#define LINMOTOR_{U}_H", "",
         f"typedef {real} {N}_real;", f'#define {N}_PRECISION "{precision}"',
         f"#define {N}_N_SIGNALS {nsig}"]
    lay = cc.signals_layout
    if lay is not None:
        for i, nm in enumerate(lay.scalars):
            h.append(f"#define {N}_SIG_{nm} {i}")
        for b in lay.blocks:
            h.append(f"#define {N}_SIG_{b} {lay.fixed}")
            h.append(f"#define {N}_SIG_{b}_LEN {len(sig_names) - lay.fixed}")
    else:
        for i, nm in enumerate(sig_names):
            if nm.isidentifier():
                h.append(f"#define {N}_SIG_{nm} {i}")
    for tag, members in (("PARAMS", pm), ("STATE", sm)):
        for nm, n, _ in members:
            if n is not None:
                h.append(f"#define {N}_{tag}_{nm}_LEN {n}")
    h += ["", _struct(f"{N}_params", pm, real), "",
          _struct(f"{N}_state", sm, real, f"    {real} sig[{N}_N_SIGNALS]; /* the signals of the last step */"), "",
          f"/* the parameters as the scenario compiled them */",
          f"extern const {N}_params {N}_params_default;",
          f"/* the recorded names of sig[] */",
          f"extern const char *const {N}_signal_names[{N}_N_SIGNALS];", "",
          f"/* the state a run starts from */",
          f"void {N}_init(const {N}_params *p, {N}_state *s);",
          f"/* one sample: k, t_k = k Ts [s], measured position y [m] and velocity v [m/s], the reference row",
          f" * [y_d, y_d', y_d'', y_d'''] at t_k, the input applied over the last interval; returns u_k */",
          f"{real} {N}_step(const {N}_params *p, {N}_state *s, long k, {real} t, double y, {real} v,",
          f"    const double ref[4], {real} u_prev);", "", "#endif", ""]
    f32 = precision == "float32"
    c = [f"/* {N}: generated by linmotor{origin}; see {N}.h. */", "#include <math.h>", f'#include "{N}.h"', "",
         f"typedef {N}_real real;", f"typedef {N}_params params_t;", f"typedef {N}_state state_t;",
         f"#define LM_FLOAT32 {int(f32)}", "#define LM_R(x) ((real)(x))", "#define LM_ERR(a, b) ((real)((a) - (b)))"]
    c += [f"#define LM_{m} {m.lower()}{'f' if f32 else ''}" for m in _MATH]
    c += [f"#define RF_{nm} {i}" for i, nm in enumerate(ROW.scalars)]
    c += [f"#define G(x) {N}_SIG_##x", f"#define PLEN(b) {N}_PARAMS_##b##_LEN", f"#define SLEN(b) {N}_STATE_##b##_LEN"]
    for prefix, L in body.layouts.items():
        c += [f"#define {prefix}_{nm} {getattr(L.at, nm)}" for nm in L.scalars + L.blocks]
    c += [f"#define LM_STEP_SIGNATURE real {N}_step(const params_t *p, state_t *s, long k, real t, double y, real v, "
          "const double ref[4], real u_prev)", "",
          f"const {N}_params {N}_params_default = {_initializer(pm)};", "",
          f"static const {N}_state {N}_state_initial = {_initializer(sm + [('sig', nsig, np.zeros(nsig))])};", "",
          f"const char *const {N}_signal_names[{N}_N_SIGNALS] = {{"
          + ", ".join(_c_string(s) for s in (sig_names or ("unused",))) + "};", "",
          body.source(), "",
          f"void {N}_init(const {N}_params *p, {N}_state *s)", "{", f"    *s = {N}_state_initial;",
          f"    {body.init}(p, s);" if body.init else "    (void)p;", "}", ""]
    return CModule(N, precision, "\n".join(h), "\n".join(c), int(cc.params.size), int(cc.state.size), nsig,
                   sig_names)
