"""Writing a comparison's report: its figures, ``report.md`` and ``report.html``."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from planner.comparison.outcome import Comparison
from planner.comparison.report.content import build_report
from planner.comparison.report.html import render_html
from planner.comparison.report.markdown import render_markdown
from planner.io.files import write_text_atomic


def write_reports(comparison: Comparison, meta: Mapping[str, Any]) -> dict[str, Path]:
    """Write the figures, ``report.md`` and the self-contained ``report.html``."""
    rep, figures = build_report(comparison, meta)
    out = comparison.out_dir
    for f in figures:
        write_text_atomic(out / "figures" / f.filename, f.png)
    write_text_atomic(out / "report.md", render_markdown(rep))
    write_text_atomic(out / "report.html", render_html(rep))
    return {"markdown": out / "report.md", "html": out / "report.html", "figures": out / "figures"}
