"""docs/architecture.md against the code: its picture, and a docstring for every package.

The picture is regenerated from the import graph by ``tools/architecture.py``; ``--check``
fails when an import between packages was added or removed without regenerating it.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
DOC = REPO / "docs" / "architecture.md"
PACKAGES = sorted(
    init.parent for root in ("planner", "rl") for init in (REPO / root).rglob("__init__.py")
)


def test_picture_matches_the_import_graph() -> None:
    proc = subprocess.run(
        [sys.executable, str(REPO / "tools" / "architecture.py"), "--check"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.parametrize("package", PACKAGES, ids=lambda p: p.relative_to(REPO).as_posix())
def test_package_has_a_docstring_and_is_documented(package: Path) -> None:
    init = package / "__init__.py"
    doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8")))
    assert doc and doc.strip(), f"{init.relative_to(REPO)} has no module docstring"
    folder = package.relative_to(REPO).as_posix()
    text = DOC.read_text(encoding="utf-8")
    assert f"{folder}/" in text or f"`{folder}`" in text, (
        f"{folder}/ is not mentioned in docs/architecture.md"
    )
