"""Self-contained HTML rendering of a comparison report: figures embedded as base64 PNG."""

from __future__ import annotations

import base64
from html import escape

from planner.comparison.report.blocks import Report, Table

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1400px; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0 0.3em; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 3px 7px; text-align: right; }
th { background: #f0f0f0; } td:first-child, th:first-child { text-align: left; }
td b { color: #064; } p.note { font-size: 12px; color: #555; margin-top: 0; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
pre { background: #f7f7f7; padding: 0.8em; font-size: 12px; overflow-x: auto; }
"""


def table_html(table: Table) -> str:
    """An HTML table; bold cells are wrapped in ``<b>``."""
    head = "".join(f"<th>{escape(h)}</th>" for h in table.header)
    body = []
    for row in table.rows:
        cells = "".join(
            f"<td><b>{escape(c.text)}</b></td>" if c.bold else f"<td>{escape(c.text)}</td>"
            for c in row
        )
        body.append(f"<tr>{cells}</tr>")
    note = f'<p class="note">{escape(table.note)}</p>' if table.note else ""
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>{note}"


def render_html(report: Report) -> str:
    """The whole report as one HTML page with no external resources."""
    parts = [f"<h1>{escape(report.title)}</h1>"]
    for b in report.blocks:
        if b.kind in ("h1", "h2", "h3"):
            parts.append(f"<{b.kind}>{escape(b.text)}</{b.kind}>")
        elif b.kind == "p":
            parts.append(f"<p>{escape(b.text)}</p>")
        elif b.kind == "table" and b.table is not None:
            parts.append(table_html(b.table))
        elif b.kind == "figure" and b.figure is not None:
            data = base64.b64encode(b.figure.png).decode("ascii")
            alt = escape(f"{b.text} — {b.figure.instance}")
            parts.append(
                f'<figure><img alt="{alt}" src="data:image/png;base64,{data}">'
                f"<figcaption>{alt}</figcaption></figure>"
            )
        elif b.kind == "pre":
            parts.append(f"<pre>{escape(b.text)}</pre>")
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{escape(report.title)}</title><style>{_STYLE}</style></head>"
        f"<body>{''.join(parts)}</body></html>\n"
    )
