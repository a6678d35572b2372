"""Calling a compiled kernel without numba's per-call type dispatch.

A numba dispatcher works out the numba type of every argument on every call (recursively
through the tuples of arrays the step and observation kernels take) before it picks the
compiled version; for the step kernel's ~45 arrays that is about 5 us of a 20 us call on a
4-drone stop. A simulation passes arguments of the same types on every call (its own state
arrays, contiguous action arrays it makes itself), so it resolves the compiled version once,
with :func:`entry`, and calls that directly; the compiled code, and so every result, is the
one the dispatcher would have run.

Resolving goes by numba's own argument fingerprint (its C-level type key, under 1 us for
all ~45 arrays), cached per kernel: typing the arguments in Python would cost 0.35 ms and
asking the dispatcher to ``compile`` an existing version about 1 ms, per new simulation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

_fingerprint: Callable[[Any], bytes] | None
try:  # numba's C helper behind its own dispatch cache
    from numba._dispatcher import compute_fingerprint as _fingerprint
except ImportError:  # pragma: no cover - a numba without it: type in Python every time
    _fingerprint = None

_ENTRIES: dict[tuple[Any, bytes], Callable[..., Any]] = {}


def entry(dispatcher: Any, args: tuple[Any, ...]) -> Callable[..., Any]:
    """The compiled entry point of ``dispatcher`` for arguments of the types of ``args``.

    Compiles (or loads from numba's cache) that version when needed. Call it only with
    arguments of exactly these types: it does not check them.
    """
    key = None
    if _fingerprint is not None:
        key = (dispatcher, _fingerprint(args))
        fn = _ENTRIES.get(key)
        if fn is not None:
            return fn
    types = tuple(dispatcher.typeof_pyval(a) for a in args)
    compiled = dispatcher.overloads.get(types)
    fn = compiled.entry_point if compiled is not None else dispatcher.compile(types)
    if key is not None:
        _ENTRIES[key] = fn
    return fn
