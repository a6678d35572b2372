"""``planner schema`` prints the packaged JSON Schemas; a bad kind is exit 2, one line."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from planner.io.schema import load_schema
from tests.helpers import ROOT


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "planner.cli.main", *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=60)


@pytest.mark.parametrize("kind", ["instance", "solution"])
def test_schema_prints_the_packaged_schema(kind: str) -> None:
    res = _run("schema", kind)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout) == load_schema(kind)  # type: ignore[arg-type]


def test_schema_rejects_an_unknown_kind() -> None:
    res = _run("schema", "route")
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "route" in lines[0] and "Traceback" not in res.stderr
