"""Named layouts of the float arrays a compiled step reads and writes.

A compiled controller or force term keeps its parameters, states and signals in flat float64
arrays (numba compiles a step over arrays, not over objects). A :class:`Layout` declares the
names of an array's slots once; everything else is derived from it:

* ``L.at``: a named tuple of slot indices. Used as a module global in a ``@njit`` step
  (``p[P.kp]``), numba folds each index to a constant, so naming costs nothing at run time;
  a step that reads a name the layout does not declare fails to compile with numba's
  "Unknown attribute 'name' of type <layout>" (and with AttributeError in Python).
* ``L.pack(**values)``: the array, from exactly the declared names (a missing or an extra
  name is a ValueError naming it);
* ``L.unpack(array)``: back to a ``{name: value}`` dict (how a compiled controller prints
  its parameters);
* ``L.names(**block_names)``: the names of every slot (a signal layout's column names).

A layout has scalar slots and, after them, variable-length *blocks* (a cogging term's
harmonics, the adaptive parameters of ARC, the ring buffers of PADOB) whose lengths are known
only when the array is packed. With ``header=True`` (the default) each block owns two scalar
slots that :meth:`pack` fills with the block's start and length, and a step reads the block as a
view, ``block(p, P.theta)``; any number of blocks may follow one another. With ``header=False``
(a signal layout, whose every slot is recorded) a layout may end with one block, whose entry in
``at`` is its start index.
"""

from __future__ import annotations

import keyword
from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from .jit import njit

__all__ = ["Block", "Layout", "block"]


@dataclass(frozen=True)
class Block:
    """A variable-length block of a layout, named ``name``."""

    name: str


@njit(inline="always", cache=True)
def block(arr, at):
    """The view of the block whose header slots start at ``at`` (``at`` from ``Layout.at``)."""
    start = int(arr[at])
    return arr[start:start + int(arr[at + 1])]


class Layout:
    """The named slots of one float array (see the module's text).

    Parameters
    ----------
    name : str
        A name for messages and for the type numba reports (``"PIDParams"``).
    *fields : str or Block
        The slots in order: scalar names, then blocks.
    header : bool
        Whether blocks have header slots (start, length) in the array; see the module's text.
    """

    def __init__(self, name: str, *fields, header: bool = True):
        if not name.isidentifier():
            raise ValueError(f"layout name {name!r} is invalid: accepted is a Python identifier")
        scalars, blocks = [], []
        for f in fields:
            nm = f.name if isinstance(f, Block) else f
            if not isinstance(nm, str) or not nm.isidentifier() or keyword.iskeyword(nm) or nm.startswith("_"):
                raise ValueError(f"{name}: slot name {nm!r} is invalid: accepted is an identifier not starting with _")
            if nm in scalars or nm in blocks:
                raise ValueError(f"{name}: slot name {nm!r} is declared twice")
            if isinstance(f, Block):
                blocks.append(nm)
            elif blocks:
                raise ValueError(f"{name}: scalar {nm!r} follows a block; accepted is scalars first, then blocks")
            else:
                scalars.append(nm)
        if not header and len(blocks) > 1:
            raise ValueError(f"{name}: a layout without header slots may end with one block, not {len(blocks)}")
        self.name = name
        self.scalars = tuple(scalars)
        self.blocks = tuple(blocks)
        self.header = header
        index = {nm: i for i, nm in enumerate(scalars)}
        n = len(scalars)
        for b in blocks:
            index[b] = n
            if header:
                n += 2
        #: slots before the first block's data
        self.fixed = n
        #: the named tuple of slot indices (module global ``P = L.at`` in a step)
        self.at = namedtuple(name, scalars + blocks)(**index)

    def __repr__(self):
        parts = list(self.scalars) + [f"{b}[...]" for b in self.blocks]
        return f"Layout({self.name}: {', '.join(parts)})"

    @property
    def size(self) -> int:
        """The array's length when the layout has no blocks."""
        if self.blocks:
            raise ValueError(f"{self.name} has blocks ({', '.join(self.blocks)}): its size depends on their lengths")
        return self.fixed

    def _check_names(self, given, what):
        declared = self.scalars + self.blocks
        missing = [n for n in declared if n not in given]
        extra = sorted(n for n in given if n not in declared)
        if missing or extra:
            msg = []
            if missing:
                msg.append(f"missing {', '.join(missing)}")
            if extra:
                msg.append(f"not declared: {', '.join(extra)}")
            raise ValueError(f"{self.name}.{what}: {'; '.join(msg)} (declared: {', '.join(declared)})")

    def pack(self, **values) -> np.ndarray:
        """The array holding ``values``: every declared name, scalars as numbers, blocks as sequences."""
        self._check_names(values, "pack")
        data = []
        for b in self.blocks:
            v = np.asarray(values[b], dtype=np.float64).ravel()
            data.append(v)
        out = np.zeros(self.fixed + sum(v.size for v in data))
        for nm in self.scalars:
            v = values[nm]
            try:
                out[getattr(self.at, nm)] = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"{self.name}.pack: {nm} = {v!r} is invalid: accepted is a number") from None
        start = self.fixed
        for b, v in zip(self.blocks, data):
            if self.header:
                i = getattr(self.at, b)
                out[i], out[i + 1] = start, v.size
            out[start:start + v.size] = v
            start += v.size
        return out

    def check(self, arr, what: str = "array") -> None:
        """ValueError unless ``arr`` has the length and block headers :meth:`pack` gives it."""
        arr = np.asarray(arr)
        ok = arr.ndim == 1 and arr.size >= self.fixed
        end = self.fixed
        if ok and self.header:
            for b in self.blocks:
                i = getattr(self.at, b)
                start, n = arr[i], arr[i + 1]
                ok = ok and start == end and n >= 0 and n == int(n)
                end = int(start) + int(n) if ok else end
        if ok and (self.header or not self.blocks):
            ok = arr.size == end
        if not ok:
            raise ValueError(f"{what} (an array of {arr.size}) is invalid for {self!r}: accepted is an array "
                             f"packed with that layout ({self.name}.pack)")

    def zeros(self, **lengths) -> np.ndarray:
        """A zero array with blocks of the given lengths (a fresh state array)."""
        self._check_names({**{s: 0 for s in self.scalars}, **lengths}, "zeros")
        return self.pack(**{s: 0.0 for s in self.scalars}, **{b: np.zeros(int(lengths[b])) for b in self.blocks})

    def _spans(self, arr):
        arr = np.asarray(arr)
        start = self.fixed
        for b in self.blocks:
            if self.header:
                i = getattr(self.at, b)
                s, n = int(arr[i]), int(arr[i + 1])
            else:
                s, n = start, arr.shape[-1] - start
            yield b, s, n
            start = s + n

    def unpack(self, arr) -> dict:
        """``{name: value}`` of an array packed with this layout (blocks as arrays)."""
        arr = np.asarray(arr, dtype=np.float64)
        if arr.shape[-1] < self.fixed:
            raise ValueError(f"{self.name}.unpack: array of length {arr.shape[-1]} is shorter than the layout's "
                             f"{self.fixed} fixed slots")
        out = {nm: float(arr[i]) for nm, i in zip(self.scalars, range(len(self.scalars)))}
        for b, s, n in self._spans(arr):
            out[b] = arr[s:s + n].copy()
        return out

    def names(self, **block_names) -> tuple:
        """Every slot's name: scalars, then each block's element names (given, or ``block[i]``).

        Only for a layout without header slots (a signal layout), whose slots are all data.
        """
        if self.header and self.blocks:
            raise ValueError(f"{self.name}.names: a layout with header slots has no name for them")
        extra = sorted(set(block_names) - set(self.blocks))
        if extra:
            raise ValueError(f"{self.name}.names: not declared: {', '.join(extra)} (blocks: {', '.join(self.blocks)})")
        out = list(self.scalars)
        for b in self.blocks:
            if b not in block_names:
                raise ValueError(f"{self.name}.names: missing the names of block {b}")
            out.extend(str(x) for x in block_names[b])
        return tuple(out)
