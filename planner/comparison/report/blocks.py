"""The report as a list of blocks, shared by the Markdown and HTML renderers.

Blocks are headings, paragraphs, tables (cells carry a bold flag: the best value of a
column), figures and preformatted text.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from planner.comparison.figures import FigureFile


@dataclass(frozen=True)
class Cell:
    text: str
    bold: bool = False


@dataclass(frozen=True)
class Table:
    header: list[str]
    rows: list[list[Cell]]
    note: str = ""


@dataclass(frozen=True)
class Block:
    kind: str  # "h1" | "h2" | "h3" | "p" | "table" | "figure" | "pre"
    text: str = ""
    table: Table | None = None
    figure: FigureFile | None = None


@dataclass
class Report:
    title: str
    blocks: list[Block] = field(default_factory=list)

    def add(self, kind: str, text: str = "", **kw: Any) -> None:
        self.blocks.append(Block(kind, text, **kw))
