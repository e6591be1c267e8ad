"""The package's source read as syntax trees, for the tests that check its structure from the source
(test_import_graph, test_compiled_key, test_registries): each distinct file text is parsed once per
test process, whichever test asks first, so a copy of the tree with one file changed re-parses that
file only."""

from __future__ import annotations

import ast
from functools import lru_cache
from pathlib import Path


@lru_cache(maxsize=None)
def _parse(text: str) -> ast.Module:
    return ast.parse(text)


def parse(path: Path) -> ast.Module:
    """The syntax tree of ``path`` (the same object for the same text: callers must not change it)."""
    return _parse(Path(path).read_text(encoding="utf-8"))


def modules(src: Path) -> dict[str, Path]:
    """dotted name -> file of every module of ``src/linmotor`` (``linmotor.plant`` is its ``__init__.py``),
    in the order of the sorted file paths."""
    out = {}
    for f in sorted((Path(src) / "linmotor").rglob("*.py")):
        parts = list(f.relative_to(src).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out
