"""Where a comparison's numbers come from: packages, machine, settings and instance hashes."""

from __future__ import annotations

import datetime as dt
import os
import platform
import subprocess
import sys
from collections.abc import Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

#: Distributions whose versions are recorded (missing ones are reported as such).
PACKAGES = (
    "truckdrone-planner",
    "numpy",
    "scipy",
    "shapely",
    "ortools",
    "cvxpy",
    "matplotlib",
    "torch",
    "stable-baselines3",
    "gymnasium",
    "pettingzoo",
    "rich",
    "typer",
    "ray",
)


def package_versions(names: Sequence[str] = PACKAGES) -> dict[str, str]:
    """Installed version of each distribution, ``'not installed'`` when absent."""
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def machine() -> dict[str, Any]:
    """The machine and interpreter, via :mod:`platform`."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or "unknown",
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "implementation": platform.python_implementation(),
    }


def git_commit(cwd: str | Path | None = None) -> str | None:
    """The current git commit of the working tree, when there is one."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=cwd or Path(__file__).resolve().parents[2],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def provenance(meta: Mapping[str, Any], rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Everything needed to tell how the reported numbers were produced."""
    hashes: dict[str, dict[str, str]] = {}
    for r in rows:
        hashes.setdefault(
            str(r["instance_file"]),
            {"instance": str(r["instance"]), "sha256": str(r["instance_sha256"])},
        )
    return {
        "generated_utc": dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "git_commit": git_commit(),
        "settings": {
            "methods": list(meta.get("methods", [])),
            "time_limit_s": meta.get("time_limit"),
            "seeds": list(range(int(meta.get("seeds", 0)))),
            "workers": meta.get("workers"),
            "ray_address": meta.get("ray_address"),
            "jobs_computed": meta.get("computed"),
            "jobs_reused": meta.get("reused"),
        },
        "instances": hashes,
        "machine": machine(),
        "packages": package_versions(),
    }
