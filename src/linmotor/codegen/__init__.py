"""C code of the controllers: a compiled controller as a C99 module generated from its layouts
(:mod:`.cmodule`), and its build with the system's compiler (:mod:`.build`)."""

from .cmodule import BODIES, PRECISIONS, CBody, CModule, c_identifier, generate

__all__ = ["BODIES", "PRECISIONS", "CBody", "CModule", "c_identifier", "generate"]
