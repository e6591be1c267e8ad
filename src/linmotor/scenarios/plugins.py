"""The ``plugins`` entries of a scenario and of the files it extends: which modules, declared by
which file, looked for in which directory (the import itself is
:func:`linmotor.scenarios.build.import_plugins`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Plugin:
    """A ``plugins`` entry: the module, the file that declared it and the directory it is looked for
    in first (that file's)."""

    module: str
    declared_in: str
    directory: str


def chain_plugins(files: list) -> tuple[list, list, list[Plugin]] | None:
    """The ``plugins`` lists of an ``extends`` chain (``files``: (data, source, directory), the base
    first) concatenated, each module once; the file that declared each; and the entries to import
    (none when an entry is not a string). None when a list is not a list (the validation reports
    either)."""
    names, declared, entries = [], [], []
    for data, source, here in files:
        lst = data.get("plugins", [])
        if not isinstance(lst, list):
            return None
        for m in lst:
            if m in names:
                continue
            names.append(m)
            declared.append(source)
            entries.append(Plugin(m, source, here))
    if not all(isinstance(m, str) for m in names):
        entries = []  # a malformed list: nothing is imported
    return names, declared, entries
