"""The kernel's call of a registered force law (:class:`linmotor.plant.forces.ForceLaw`).

``call(address, x, v, pf, o)`` calls the C function at ``address`` (a float holding the address
of the law compiled with :data:`linmotor.plant.forces.LAW_SIGNATURE`) with ``x``, ``v`` and a
pointer to ``pf[o]``. It is a numba intrinsic: one indirect call in the compiled code, so a
plugin's force law runs inside the compiled kernel without a branch of its own and without the
kernel (or the cached loop) being compiled again. The intrinsic is made on first access
(``law_call.call``, which numba resolves when it compiles the kernel), so importing this module
does not import numba.
"""

from __future__ import annotations

__all__ = ["call"]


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


def __getattr__(name: str):
    if name == "call":
        fn = _make()
        globals()["call"] = fn
        return fn
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
