"""What a paper's reproduction hands to the report writer: sections of tables and figures."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Figure:
    caption: str
    png: Path          # the SVG lies beside it with the same stem


@dataclass
class Table:
    caption: str
    frame: object      # a pandas DataFrame (ours beside the paper's numbers)


@dataclass
class Section:
    """One case of a paper: a title, a paragraph (assumptions, remarks), tables, figures."""

    title: str
    text: str = ""
    tables: list = field(default_factory=list)
    figures: list = field(default_factory=list)


@dataclass
class PaperReport:
    paper: str                     # 'dcarc' or 'padob'
    title: str
    sections: list = field(default_factory=list)
    records: list = field(default_factory=list)   # one metrics record per (scenario, controller)
