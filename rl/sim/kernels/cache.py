"""Keeping numba's on-disk cache of the environment's kernels in step with their sources."""

from __future__ import annotations

import hashlib
from itertools import chain
from pathlib import Path


def drop_stale_caches() -> None:
    """Delete the cached kernels of this package when any module of this package changed.

    numba keys each cached function on its own source file only, but the step and
    observation kernels compile the geometry functions of :mod:`rl.sim.kernels.geometry` into
    themselves: editing that file alone would leave them running the old code. Every
    kernel module calls this at import, before any kernel runs; it is idempotent. Best
    effort (read-only installs keep their caches; numba then recompiles into its user
    cache as usual).
    """
    here = Path(__file__).resolve().parent
    cache = here / "__pycache__"
    try:
        stamp = hashlib.sha1(b"".join(p.read_bytes() for p in sorted(here.glob("*.py"))))
        marker = cache / "kernels.stamp"
        if marker.exists() and marker.read_text() == stamp.hexdigest():
            return
        for f in chain(cache.glob("*.nbi"), cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        marker.write_text(stamp.hexdigest())
    except OSError:
        pass
