"""The comparison report: blocks, their content, and the Markdown and HTML renderers.

``blocks`` (headings, tables, figures), ``content`` (what the report says, built from a
comparison's rows), ``markdown`` and ``html`` (the same blocks rendered twice) and
``write`` (figures, ``report.md`` and the self-contained ``report.html`` on disk).
"""
