"""What a comparison hands back: the rows it ran or reused and the files it wrote."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass
class Comparison:
    """The outcome of :func:`compare`.

    Attributes
    ----------
    out_dir
        Where everything was written.
    rows
        One row per job of this comparison (reused or computed), see
        :mod:`planner.comparison.rows`.
    computed, reused
        How many jobs ran now and how many were taken from an earlier run.
    files
        The written files by role (``csv``, ``json``, ``markdown``, ``html``).
    bounds
        A proven upper bound on the optimal score of each instance (by name), from
        :func:`planner.bounds.upper_bound`, when the comparison computed them.
    """

    out_dir: Path
    rows: list[dict[str, Any]]
    computed: int
    reused: int
    files: dict[str, Path] = field(default_factory=dict)
    bounds: dict[str, float] = field(default_factory=dict)

    def scores(self) -> dict[tuple[str, str], list[float]]:
        """Scores per ``(instance, method)`` over seeds."""
        out: dict[tuple[str, str], list[float]] = {}
        for r in self.rows:
            if r.get("score") is not None:
                out.setdefault((r["instance"], r["method"]), []).append(float(r["score"]))
        return out
