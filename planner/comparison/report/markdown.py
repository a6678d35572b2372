"""Markdown rendering of a comparison report (figures linked from ``figures/``)."""

from __future__ import annotations

from planner.comparison.report.blocks import Report, Table


def _escape(text: str) -> str:
    return text.replace("|", "\\|")


def table_markdown(table: Table) -> str:
    """A GitHub-flavoured Markdown table; bold cells are wrapped in ``**``."""
    lines = [
        "| " + " | ".join(_escape(h) for h in table.header) + " |",
        "|" + "|".join(" --- " for _ in table.header) + "|",
    ]
    for row in table.rows:
        cells = [f"**{_escape(c.text)}**" if c.bold else _escape(c.text) for c in row]
        lines.append("| " + " | ".join(cells) + " |")
    if table.note:
        lines += ["", f"_{table.note}_"]
    return "\n".join(lines)


def render_markdown(report: Report) -> str:
    """The whole report as Markdown."""
    parts = [f"# {report.title}"]
    for b in report.blocks:
        if b.kind in ("h1", "h2", "h3"):
            parts.append("#" * int(b.kind[1]) + " " + b.text)
        elif b.kind == "p":
            parts.append(b.text)
        elif b.kind == "table" and b.table is not None:
            parts.append(table_markdown(b.table))
        elif b.kind == "figure" and b.figure is not None:
            parts.append(f"![{b.text}](figures/{b.figure.filename})")
        elif b.kind == "pre":
            parts.append(f"```json\n{b.text}\n```")
    return "\n\n".join(parts) + "\n"
