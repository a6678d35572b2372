"""Result rows of a comparison: one per instance x method x seed, and ``results.csv``.

A row holds the job's identity, every metric of
:meth:`planner.evaluation.evaluator.Evaluation.to_dict` (``route_min`` and ``violations`` as JSON),
the solver status, bound and gap where known, the runtime and the hybrid planner's
fallback counts. ``results.csv`` is appended one row at a time and flushed, so an
interrupted batch keeps what it finished; :func:`read_rows` reads it back typed and
skips a torn last line.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from planner.solvers.result import SolveResult

#: Columns of ``results.csv`` in order, with their types.
COLUMN_TYPES: dict[str, str] = {
    "instance": "str",
    "instance_file": "str",
    "instance_sha256": "str",
    "method": "str",
    "seed": "int",
    "time_limit": "float",
    "params": "json",
    "status": "str",
    "feasible": "bool",
    "n_violations": "int",
    "violations": "json",
    "score": "float",
    "total_reward": "float",
    "mean_delivery_min": "float",
    "max_delivery_min": "float",
    "makespan_min": "float",
    "route_min": "json",
    "balance_ratio": "float",
    "total_flight_min": "float",
    "total_delivery_min": "float",
    "truck_travel_min": "float",
    "truck_wait_min": "float",
    "served": "int",
    "bound": "float",
    "gap": "float",
    "runtime_s": "float",
    "iterations": "int",
    "fallbacks": "int",
    "rl_sorties": "int",
    "rl_extra_flight_pct": "float",
    "solution": "str",
    "error": "str",
}
COLUMNS = tuple(COLUMN_TYPES)

Key = tuple[str, str, int, float, str]


def params_id(params: Mapping[str, Any] | None) -> str:
    """The canonical text of a job's solver parameters (``""`` for none), part of its key:
    a row computed with other parameters is not reused."""
    return json.dumps(dict(params), sort_keys=True, separators=(",", ":")) if params else ""


def row_key(row: Mapping[str, Any]) -> Key:
    """What identifies a job: instance hash, method, seed, time limit and parameters."""
    return (
        str(row["instance_sha256"]),
        str(row["method"]),
        int(row["seed"]),
        float(row["time_limit"]),
        params_id(row.get("params")),
    )


def result_row(
    result: SolveResult,
    *,
    instance_file: str,
    sha256: str,
    time_limit: float,
    solution: str,
    params: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The row of one finished solve (metrics re-scored by the evaluator)."""
    metrics = result.evaluation.to_dict()
    info = result.info
    row: dict[str, Any] = {
        "instance": result.solution.instance,
        "instance_file": instance_file,
        "instance_sha256": sha256,
        "method": result.method,
        "seed": result.seed,
        "time_limit": time_limit,
        "params": dict(params) if params else None,
        "status": result.status.value,
        "n_violations": len(metrics["violations"]),
        "bound": result.bound,
        "gap": result.gap,
        "runtime_s": result.runtime_s,
        "iterations": result.iterations,
        "fallbacks": info.get("fallbacks"),
        "rl_sorties": info.get("rl_sorties"),
        "rl_extra_flight_pct": info.get("rl_extra_flight_pct"),
        "solution": solution,
        "error": "",
    }
    row.update({k: v for k, v in metrics.items() if k in COLUMN_TYPES})
    return {c: row.get(c) for c in COLUMNS}


def error_row(
    *,
    instance: str,
    instance_file: str,
    sha256: str,
    method: str,
    seed: int,
    time_limit: float,
    error: str,
    params: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The row of a job that raised; it is recomputed on the next run."""
    row: dict[str, Any] = dict.fromkeys(COLUMNS)
    row.update(
        instance=instance,
        instance_file=instance_file,
        instance_sha256=sha256,
        method=method,
        seed=seed,
        time_limit=time_limit,
        params=dict(params) if params else None,
        status="ERROR",
        feasible=False,
        error=error,
    )
    return row


def _cell(value: Any, kind: str) -> str:
    if value is None:
        return ""
    if kind == "json":
        return json.dumps(value, separators=(",", ":"))
    if kind == "float":
        return repr(float(value))
    return str(value)


def _parse(text: str, kind: str) -> Any:
    if text == "":
        return "" if kind == "str" else None
    if kind == "int":
        return int(text)
    if kind == "float":
        return float(text)
    if kind == "bool":
        return text == "True"
    if kind == "json":
        return json.loads(text)
    return text


def format_row(row: Mapping[str, Any]) -> str:
    """One CSV line (with its newline) in :data:`COLUMNS` order."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(
        [_cell(row.get(c), k) for c, k in COLUMN_TYPES.items()]
    )
    return buf.getvalue()


def header() -> str:
    """The CSV header line."""
    return ",".join(COLUMNS) + "\n"


def read_rows(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Typed rows of a ``results.csv``; malformed lines (a torn last write) are skipped."""
    p = Path(path)
    if not p.exists():
        return []
    rows = []
    with p.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        head = next(reader, None)
        if head is None or tuple(head) != COLUMNS:
            return []
        for cells in reader:
            if len(cells) != len(COLUMNS):
                continue
            try:
                rows.append(
                    {c: _parse(v, COLUMN_TYPES[c]) for c, v in zip(COLUMNS, cells, strict=True)}
                )
            except (ValueError, json.JSONDecodeError):
                continue
    return rows


class RowLog:
    """Appends rows to ``results.csv`` one at a time, flushed and synced to disk."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fresh = not self.path.exists() or self.path.stat().st_size == 0
        if not fresh and not _has_header(self.path):
            # a file from another version (other columns): its rows cannot be reused, but
            # they are kept beside it, not overwritten
            set_aside(self.path)
            fresh = True
        self._fh = self.path.open("w" if fresh else "a", encoding="utf-8", newline="")
        if fresh:
            self._write(header())
        elif not _ends_with_newline(self.path):
            self._write("\n")  # close a torn last line so the next row starts cleanly

    def _write(self, text: str) -> None:
        self._fh.write(text)
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def append(self, row: Mapping[str, Any]) -> None:
        self._write(format_row(row))

    def close(self) -> None:
        self._fh.close()


def set_aside(path: Path) -> Path:
    """Rename ``path`` to the first free ``NAME.old``, ``NAME.old2``, ...; the new name."""
    n = 1
    while (target := path.with_name(f"{path.name}.old{n if n > 1 else ''}")).exists():
        n += 1
    path.rename(target)
    return target


def _has_header(path: Path) -> bool:
    with path.open(encoding="utf-8", newline="") as fh:
        return fh.readline().rstrip("\r\n") == header().rstrip("\n")


def _ends_with_newline(path: Path) -> bool:
    with path.open("rb") as fh:
        fh.seek(-1, os.SEEK_END)
        return fh.read(1) == b"\n"


def csv_text(rows: Iterable[Mapping[str, Any]]) -> str:
    """A whole ``results.csv`` (for the final atomic rewrite in canonical order)."""
    return header() + "".join(format_row(r) for r in rows)
