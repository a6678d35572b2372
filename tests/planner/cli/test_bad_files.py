"""Every command that reads a file: exit 2 and one stderr line for a file it cannot use.

Undecodable bytes (binary, UTF-16), a directory, an empty file and a top-level JSON array
are each one clean line naming the file, never a traceback.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import ROOT

PAPER_S = ROOT / "instances" / "paper-s.json"


def _bad_files(tmp: Path) -> dict[str, Path]:
    files = {
        "binary": b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe",
        "utf16": json.dumps({"name": "x"}).encode("utf-16"),
        "empty": b"",
        "array": b"[1, 2, 3]\n",
    }
    out = {}
    for name, content in files.items():
        path = tmp / f"{name}.json"
        path.write_bytes(content)
        out[name] = path
    folder = tmp / "folder.json"
    folder.mkdir()
    out["directory"] = folder
    return out


def _run(*args: object) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "planner.cli.main", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120)


def _assert_one_line(res: subprocess.CompletedProcess[str], path: Path) -> None:
    assert res.returncode == 2, (res.returncode, res.stderr)
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr
    assert str(path) in lines[0] or path.name in lines[0], lines[0]


@pytest.fixture(scope="module")
def bad(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return _bad_files(tmp_path_factory.mktemp("bad"))


KINDS = ("binary", "utf16", "empty", "array", "directory")


@pytest.mark.parametrize("kind", KINDS)
def test_validate_rejects(bad: dict[str, Path], kind: str) -> None:
    _assert_one_line(_run("validate", bad[kind]), bad[kind])


@pytest.mark.parametrize("kind", KINDS)
def test_solve_rejects(bad: dict[str, Path], kind: str) -> None:
    _assert_one_line(_run("solve", bad[kind], "-m", "greedy"), bad[kind])


@pytest.mark.parametrize("kind", KINDS)
def test_evaluate_rejects_bad_solution(bad: dict[str, Path], kind: str) -> None:
    _assert_one_line(_run("evaluate", PAPER_S, bad[kind]), bad[kind])


@pytest.mark.parametrize("kind", ("binary", "empty", "directory"))
def test_evaluate_rejects_bad_instance(bad: dict[str, Path], kind: str, tmp_path: Path) -> None:
    _assert_one_line(_run("evaluate", bad[kind], PAPER_S), bad[kind])


@pytest.mark.parametrize("kind", ("binary", "utf16", "array"))
def test_place_rejects(bad: dict[str, Path], kind: str, tmp_path: Path) -> None:
    _assert_one_line(_run("place", bad[kind], "-o", tmp_path / "out.json"), bad[kind])


@pytest.mark.parametrize("kind", ("binary", "empty", "directory"))
def test_import_tsplib_rejects(bad: dict[str, Path], kind: str, tmp_path: Path) -> None:
    _assert_one_line(_run("import-tsplib", bad[kind], "-o", tmp_path / "out.json"), bad[kind])


@pytest.mark.parametrize("kind", ("binary", "array"))
def test_compare_rejects(bad: dict[str, Path], kind: str, tmp_path: Path) -> None:
    res = _run(
        "compare", bad[kind], "--methods", "greedy", "-o", tmp_path / "cmp", "--time-limit", 1
    )
    _assert_one_line(res, bad[kind])
