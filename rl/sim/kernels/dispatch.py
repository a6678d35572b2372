"""Calling a compiled kernel without numba's per-call type dispatch.

A numba dispatcher works out the numba type of every argument on every call (recursively
through the tuples of arrays the step and observation kernels take) before it picks the
compiled version; for the step kernel's ~45 arrays that is about 5 us of a 20 us call on a
4-drone stop. A simulation passes arguments of the same types on every call (its own state
arrays, contiguous action arrays it makes itself), so it resolves the compiled version once,
with :func:`entry`, and calls that directly; the compiled code, and so every result, is the
one the dispatcher would have run.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def entry(dispatcher: Any, args: tuple[Any, ...]) -> Callable[..., Any]:
    """The compiled entry point of ``dispatcher`` for arguments of the types of ``args``.

    Compiles (or loads from numba's cache) that version when needed. Call it only with
    arguments of exactly these types: it does not check them.
    """
    types = tuple(dispatcher.typeof_pyval(a) for a in args)
    fn: Callable[..., Any] = dispatcher.compile(types)
    return fn
