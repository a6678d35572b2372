"""Route moves as piece lists (see :mod:`planner.routing.state`).

Each function returns the :data:`~planner.routing.state.Changes` of one move on the
current routes, to be priced with :meth:`RouteState.price` and made current with
:meth:`RouteState.apply`. Positions are indices in the current routes; ``n`` and ``m``
are the lengths of the routes involved.
"""

from __future__ import annotations

from planner.routing.state import Changes, Piece


def relocate(
    ru: int, i: int, length: int, n: int, rv: int, k: int, m: int, rev: bool = False
) -> Changes:
    """Move stops ``i .. i+length-1`` of route ``ru`` before position ``k`` of route ``rv``.

    With ``ru == rv``, ``k`` is a position of the current route outside ``(i, i+length)``
    (``k == i`` or ``k == i + length`` leaves it in place, reversed when ``rev``: Or-opt).
    ``rev`` inserts the segment reversed.
    """
    seg: Piece = (ru, i, i + length, rev)
    if ru != rv:
        return (
            (ru, ((ru, 0, i, False), (ru, i + length, n, False))),
            (rv, ((rv, 0, k, False), seg, (rv, k, m, False))),
        )
    if k <= i:
        return ((ru, ((ru, 0, k, False), seg, (ru, k, i, False), (ru, i + length, n, False))),)
    return ((ru, ((ru, 0, i, False), (ru, i + length, k, False), seg, (ru, k, n, False))),)


def exchange(ru: int, i: int, lu: int, n: int, rv: int, k: int, lv: int, m: int) -> Changes:
    """Swap stops ``i .. i+lu-1`` of route ``ru`` with ``k .. k+lv-1`` of route ``rv``.

    Within one route the two segments must not overlap.
    """
    if ru != rv:
        return (
            (ru, ((ru, 0, i, False), (rv, k, k + lv, False), (ru, i + lu, n, False))),
            (rv, ((rv, 0, k, False), (ru, i, i + lu, False), (rv, k + lv, m, False))),
        )
    if k < i:
        i, lu, k, lv = k, lv, i, lu
    return (
        (
            ru,
            (
                (ru, 0, i, False),
                (ru, k, k + lv, False),
                (ru, i + lu, k, False),
                (ru, i, i + lu, False),
                (ru, k + lv, n, False),
            ),
        ),
    )


def two_opt(r: int, i: int, j: int, n: int) -> Changes:
    """Reverse stops ``i .. j-1`` of route ``r``."""
    return ((r, ((r, 0, i, False), (r, i, j, True), (r, j, n, False))),)


def two_opt_star(ru: int, i: int, n: int, rv: int, k: int, m: int) -> Changes:
    """Exchange the tails: ``ru`` keeps stops ``< i`` then drives ``rv``'s from ``k``, and back."""
    return (
        (ru, ((ru, 0, i, False), (rv, k, m, False))),
        (rv, ((rv, 0, k, False), (ru, i, n, False))),
    )
