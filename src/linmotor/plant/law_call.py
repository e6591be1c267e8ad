"""The kernel's call of a registered force law (:class:`linmotor.plant.forces.ForceLaw`).

``call(address, x, v, pf, o)`` calls the C function at ``address`` (a float holding the address
of the law compiled with :data:`linmotor.plant.forces.LAW_SIGNATURE`) with ``x``, ``v`` and a
pointer to ``pf[o]``. It is a numba intrinsic: one indirect call in the compiled code, so a
plugin's force law runs inside the compiled kernel without a branch of its own and without the
kernel (or the cached loop) being compiled again. The intrinsic is made on first access
(``law_call.call``, which numba resolves when it compiles the kernel), so importing this module
does not import numba.

:func:`call_py` makes the same call from Python (the engine asks a law why a run diverged), and
:func:`reason` picks, out of numba's message about a plugin's function that does not compile, the
line that says what is wrong.
"""

from __future__ import annotations

import re

from linmotor import jit

__all__ = ["call", "call_py", "reason"]

_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_WHERE = re.compile(r'File "([^"]+)", line (\d+)')
#: numba's lines that say where it was, not what is wrong
_NOISE = ("Failed in ", "During:", "There are ", "- Of which", "Overload of function", "With argument",
          "No match", "<source elided>", "File ", "^", "raised from ", "This error may have been",
          "For more information", "Hint:")


def reason(exc: BaseException) -> str:
    """The useful line of numba's message (``Unknown attribute 'ki' of type PDVParams``), with the
    signature it tried and the file and line it points at when it gives them."""
    text = _ANSI.sub("", str(exc))
    lines = [ln.strip() for ln in text.splitlines()]
    found = [ln for ln in lines if ln and not ln.startswith(_NOISE)]
    if not found:
        return f"{type(exc).__name__}: {lines[0] if lines else ''}".rstrip(": ")
    line = found[0]
    i = lines.index(line)
    nxt = next((ln for ln in lines[i + 1:] if ln), "")
    if line.endswith(":") and nxt.startswith(">>>"):
        line = f"{line} {nxt[3:].strip()}"
    where = _WHERE.search(text)
    if where and where.group(1) not in line:
        line += f" ({where.group(1).rsplit('/', 1)[-1]}, line {where.group(2)})"
    return line


def call_py(address: float, x: float, v: float, pf, o: int) -> float:
    """The law at ``address`` called from Python with ``x``, ``v`` and a pointer to ``pf[o]``
    (``pf`` a contiguous float64 array that outlives the call)."""
    import ctypes

    dbl = ctypes.c_double
    fn = ctypes.CFUNCTYPE(dbl, dbl, dbl, ctypes.POINTER(dbl))(int(address))
    return float(fn(float(x), float(v), ctypes.cast(pf.ctypes.data + 8 * int(o), ctypes.POINTER(dbl))))


def _make():
    from llvmlite import ir
    from numba.core import types
    from numba.extending import intrinsic

    @intrinsic
    def call(typingctx, address, x, v, pf, o):
        if not (isinstance(pf, types.Array) and pf.dtype == types.float64 and pf.ndim == 1):
            return None
        sig = types.float64(types.float64, types.float64, types.float64, pf, types.int64)

        def codegen(context, builder, signature, args):
            addr, xv, vv, arr, off = args
            dbl = ir.DoubleType()
            fnty = ir.FunctionType(dbl, [dbl, dbl, dbl.as_pointer()])
            data = context.make_array(signature.args[3])(context, builder, arr).data
            fn = builder.inttoptr(builder.fptoui(addr, ir.IntType(64)), fnty.as_pointer())
            return builder.call(fn, [xv, vv, builder.gep(data, [off])])

        return sig, codegen

    return call


def _made() -> None:
    globals().setdefault("call", _make())


# made as numba is imported, before a kernel that calls it is compiled (not while numba types that kernel)
jit.when_loaded(_made)


def __getattr__(name: str):
    if name == "call":
        fn = _make()
        globals()["call"] = fn
        return fn
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
