"""Files on disk: reading JSON with clean errors, and atomic writes.

A file that cannot be read, is not UTF-8, is empty or is not JSON is an
:class:`~planner.model.errors.InputError` naming the file. Writes go to a temporary file
beside the target and are renamed over it, so readers never see a half-written file.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from planner.model.errors import InputError


def read_json(path: str | os.PathLike[str]) -> Any:
    """Decode a JSON file, turning I/O and syntax problems into :class:`InputError`."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except IsADirectoryError:
        raise InputError("is a directory, not a JSON file", file=name) from None
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror}", file=name) from None
    except UnicodeDecodeError as err:
        raise InputError(
            f"not UTF-8 text (byte {err.start}: {err.reason}); JSON files must be UTF-8",
            file=name,
        ) from None
    if not text.strip():
        raise InputError("empty file, expected a JSON object", file=name)
    try:
        # NaN and Infinity parse here and are rejected with their field by _number.
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(
            f"invalid JSON at line {err.lineno} column {err.colno}: {err.msg}", file=name
        ) from None


def write_json_atomic(path: str | os.PathLike[str], data: Mapping[str, Any] | list[Any]) -> None:
    """Write JSON to ``path`` so that readers never see a half-written file."""
    write_text_atomic(path, json.dumps(data, indent=1, allow_nan=False) + "\n")


def write_text_atomic(path: str | os.PathLike[str], text: str | bytes) -> None:
    """Write text or bytes to ``path`` through a temporary file and a rename."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(text.encode("utf-8") if isinstance(text, str) else text)
        # mkstemp creates 0600 files; give the result the usual umask-based mode.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
