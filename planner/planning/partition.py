"""Splits of a large stop's jobs over its drones: short makespans and trade-offs.

A stop with too many set partitions to enumerate (:data:`~planner.planning.scheduling.
MAX_PARTITIONS`) used to get LPT's split and one-job moves of it only, whose makespan can
be minutes longer than the shortest (LPT is only within 4/3 of optimal). Here:

* :func:`min_makespan_partition` solves identical parallel machines (P||Cmax): the best
  of LPT and Karmarkar–Karp's largest differencing, each improved by re-dealing every
  two drones' jobs as evenly as possible, then a depth-first branch and bound below
  that with a node limit. Pure Python with a node count, not a clock, so that the same
  stop always gets the same split. Summed over paper-l's 30 large stops (8 drones):
  LPT 210.11 min, this 200.64 (2 ms a stop), CP-SAT's best after 20 s a stop 199.99;
  on paper-m's 6 (4 drones) it is optimal (57.35 -> 54.68).
* :func:`tradeoff_partitions` descends on ``lam * makespan + sum_k w_k C_k`` (each queue
  in Smith order) for a few ``lam``, giving splits between the shortest stop and the
  earliest weighted deliveries; the Pareto filter keeps those that are not dominated.
  Started from the shortest split, its first descent also shortens it further (paper-l:
  200.07 min for the shortest candidates).

Jobs are indices into ``busy`` (handling + round trip, minutes); a partition is a list
of blocks, one per drone at most; the public results are :func:`canonical`.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np

from planner.model.lpt import lpt_assignment

Partition = list[list[int]]

#: Branch-and-bound nodes per stop (a count, not a clock: results are reproducible).
NODE_LIMIT = 1_000
#: Largest pair of queues re-split exactly (2^(n-1) subsets).
MAX_PAIR_JOBS = 14
#: Improvement passes of the trade-off descent per ``lam``.
MAX_PASSES = 30
#: ``lam`` of the trade-off descents, as multiples of the stop's total job weight.
TRADEOFF_LAMBDAS = (2.0, 0.5, 0.0)
_EPS = 1e-9


def canonical(part: Sequence[Sequence[int]]) -> Partition:
    """Blocks sorted inside and among themselves, empty ones dropped (a set key)."""
    return sorted(sorted(b) for b in part if b)


def _loads(busy: Sequence[float], part: Sequence[Sequence[int]]) -> list[float]:
    return [float(sum(busy[j] for j in b)) for b in part]


def lpt_partition(busy: Sequence[float], machines: int) -> Partition:
    """LPT's split (the default schedule's), padded to ``machines`` blocks."""
    return [list(q) for q in lpt_assignment(busy, machines)]


def kk_partition(busy: Sequence[float], machines: int) -> Partition:
    """Karmarkar–Karp largest differencing: often far better than LPT on few jobs per drone.

    Each job starts as an ``machines``-tuple (its load on one machine); the two tuples
    with the largest spread are merged, the largest part of one with the smallest of the
    other, until one tuple (the split) is left. Ties go by creation order.
    """
    heap: list[tuple[float, int, list[tuple[float, list[int]]]]] = []
    for j in sorted(range(len(busy)), key=lambda j: (-busy[j], j)):
        parts = [(float(busy[j]), [j])] + [(0.0, []) for _ in range(machines - 1)]
        heapq.heappush(heap, (-float(busy[j]), len(heap), parts))
    serial = len(heap)
    while len(heap) > 1:
        _, _, a = heapq.heappop(heap)
        _, _, b = heapq.heappop(heap)
        a_desc = sorted(a, key=lambda t: -t[0])
        b_asc = sorted(b, key=lambda t: t[0])
        merged = [(x[0] + y[0], x[1] + y[1]) for x, y in zip(a_desc, b_asc, strict=True)]
        low = min(t[0] for t in merged)
        merged = [(t[0] - low, t[1]) for t in merged]
        spread = max(t[0] for t in merged)
        heapq.heappush(heap, (-spread, serial, merged))
        serial += 1
    return [list(t[1]) for t in heap[0][2]] if heap else [[] for _ in range(machines)]


def _subset_sums(p: Sequence[float]) -> np.ndarray:
    """Sum of every subset of ``p``; subset ``s`` holds job ``t`` when bit ``t`` is set."""
    sums = np.zeros(1)
    for x in p:
        sums = np.concatenate([sums, sums + x])
    return sums


def _split_two(busy: Sequence[float], jobs: list[int]) -> tuple[list[int], list[int]]:
    """The most even split of ``jobs`` over two drones (exact up to MAX_PAIR_JOBS, else LPT)."""
    if len(jobs) > MAX_PAIR_JOBS:
        a, b = lpt_assignment([busy[j] for j in jobs], 2)
        return [jobs[t] for t in a], [jobs[t] for t in b]
    sums = _subset_sums([busy[j] for j in jobs[:-1]])  # the last job stays on side two
    total = float(sum(busy[j] for j in jobs))
    best = int(np.argmin(np.maximum(sums, total - sums)))
    one = [jobs[t] for t in range(len(jobs) - 1) if (best >> t) & 1]
    return one, [j for j in jobs if j not in one]


def improve_makespan(
    busy: Sequence[float],
    part: Partition,
    memo: dict[tuple[int, ...], tuple[list[int], list[int]]] | None = None,
) -> Partition:
    """Re-split every pair of queues as evenly as possible until no pair gets shorter.

    Each accepted re-split lowers the longer queue of its pair, so the sorted loads fall
    lexicographically and it ends; a local optimum of this neighbourhood (all of two
    drones' jobs re-dealt) is much stronger than single moves and swaps. Pairs already
    found even are not looked at again (whether a pair improves depends on it alone);
    ``memo`` keeps the even split of each job set across calls.
    """
    memo = {} if memo is None else memo
    part = [list(b) for b in part]
    loads = _loads(busy, part)
    even: set[tuple[tuple[int, ...], tuple[int, ...]]] = set()
    for _ in range(MAX_PASSES):
        changed = False
        for a in range(len(part)):
            for b in range(a + 1, len(part)):
                key = (tuple(sorted(part[a])), tuple(sorted(part[b])))
                if len(part[a]) + len(part[b]) < 2 or key in even:
                    continue
                jobs = tuple(sorted(part[a] + part[b]))
                if jobs not in memo:
                    memo[jobs] = _split_two(busy, list(jobs))
                one, two = memo[jobs]
                new = _loads(busy, [one, two])
                if max(new) < max(loads[a], loads[b]) - _EPS:
                    part[a], part[b] = one, two
                    loads[a], loads[b] = new
                    changed = True
                else:
                    even.add(key)
        if not changed:
            break
    return part


def makespan_lower_bound(busy: Sequence[float], machines: int) -> float:
    """Average load, longest job, and the two shortest of the ``machines + 1`` longest."""
    p = sorted((float(x) for x in busy), reverse=True)
    bound = max(sum(p) / machines, p[0] if p else 0.0)
    if len(p) > machines:
        bound = max(bound, p[machines - 1] + p[machines])
    return bound


def _branch_and_bound(
    busy: Sequence[float], machines: int, incumbent: Partition, node_limit: int
) -> Partition:
    """Depth-first search for a split shorter than ``incumbent`` (longest jobs first).

    Machines with equal loads are interchangeable, so only one of them is tried; a job
    goes to machines by increasing load and the loop stops at the first that reaches the
    incumbent. Stops at ``node_limit`` nodes or when the incumbent meets the lower bound.
    """
    order = sorted(range(len(busy)), key=lambda j: (-busy[j], j))
    p = [float(busy[j]) for j in order]
    lower = makespan_lower_bound(busy, machines)
    best_top = [max(_loads(busy, incumbent))]
    found: list[list[int]] = []  # the best leaf's machine per job (in ``order``)
    loads = [0.0] * machines
    where = [0] * len(p)
    nodes = 0

    def rec(i: int, top: float) -> bool:
        """True when the search should stop (limit reached or optimum proven)."""
        nonlocal nodes
        if i == len(p):
            best_top[0] = top
            found[:] = [list(where)]
            return top <= lower + _EPS
        nodes += 1
        if nodes > node_limit:
            return True
        tried: set[float] = set()
        for k in sorted(range(machines), key=loads.__getitem__):  # stable: ties by index
            old = loads[k]
            new = old + p[i]
            if new >= best_top[0] - _EPS:
                break
            if old in tried:
                continue
            tried.add(old)
            loads[k], where[i] = new, k
            stop = rec(i + 1, max(top, new))
            loads[k] = old
            if stop:
                return True
        return False

    if best_top[0] > lower + _EPS:
        rec(0, 0.0)
    if not found:
        return incumbent
    out: Partition = [[] for _ in range(machines)]
    for i, k in enumerate(found[0]):
        out[k].append(order[i])
    return out


def min_makespan_partition(
    busy: Sequence[float], machines: int, *, node_limit: int = NODE_LIMIT
) -> Partition:
    """A shortest (or, past ``node_limit``, a short) split of the jobs into ``machines``."""
    machines = max(1, machines)
    if len(busy) <= machines:
        return canonical([[j] for j in range(len(busy))])
    starts = [lpt_partition(busy, machines), kk_partition(busy, machines)]
    memo: dict[tuple[int, ...], tuple[list[int], list[int]]] = {}
    improved = [improve_makespan(busy, s, memo) for s in starts]
    best = min(improved, key=lambda s: max(_loads(busy, s)))
    return canonical(_branch_and_bound(busy, machines, best, node_limit))


def _smith_cost(busy: Sequence[float], w: Sequence[float], block: Sequence[int]) -> float:
    """``sum_k w_k C_k`` of one queue in Smith order (optimal for that queue)."""
    clock = cost = 0.0
    for j in sorted(block, key=lambda j: (-w[j] / max(busy[j], 1e-12), j)):
        clock += busy[j]
        cost += w[j] * clock
    return cost


def _pair_costs(
    busy: Sequence[float], w: Sequence[float], jobs: list[int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every split of ``jobs`` (bit ``t`` set: Smith-ordered job ``t`` on side one):
    both loads and the summed Smith cost, ``sum_k w_k C_k = x U x`` per side with
    ``U[i, j] = p_i w_j`` for ``i <= j`` (job ``i`` is done before ``j`` completes)."""
    order = sorted(jobs, key=lambda j: (-w[j] / max(busy[j], 1e-12), j))
    k = len(order)
    if k not in _BITS:
        _BITS[k] = ((np.arange(1 << k)[:, None] >> np.arange(k)) & 1).astype(float)
        _TRI[k] = np.triu(np.ones((k, k)))
    one = _BITS[k]
    two = 1.0 - one
    p = np.array([busy[j] for j in order])
    u = _TRI[k] * np.outer(p, [w[j] for j in order])
    cost = ((one @ u) * one).sum(axis=1) + ((two @ u) * two).sum(axis=1)
    return one @ p, two @ p, cost


#: Subset indicators and upper triangles of ones by job count (read-only once built).
_BITS: dict[int, np.ndarray] = {}
_TRI: dict[int, np.ndarray] = {}


_PairMemo = dict[tuple[int, ...], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _descend_tradeoff(
    busy: Sequence[float], w: Sequence[float], part: Partition, lam: float, memo: _PairMemo
) -> Partition:
    """Re-split pairs of queues while ``lam * makespan + sum_k w_k C_k`` falls.

    ``memo`` keeps each pair's split table (it depends on the jobs only, not on ``lam``),
    so that the later descents of :func:`tradeoff_partitions` mostly look them up.
    """
    part = [list(b) for b in part]
    loads = _loads(busy, part)
    costs = [_smith_cost(busy, w, b) for b in part]
    settled: set[tuple[tuple[int, ...], tuple[int, ...], float]] = set()
    for _ in range(MAX_PASSES):
        changed = False
        for a in range(len(part)):
            for b in range(a + 1, len(part)):
                jobs = part[a] + part[b]
                rest = max([x for i, x in enumerate(loads) if i not in (a, b)], default=0.0)
                seen = (tuple(sorted(part[a])), tuple(sorted(part[b])), rest)
                if len(jobs) < 2 or len(jobs) > MAX_PAIR_JOBS or seen in settled:
                    continue
                key = tuple(sorted(jobs))
                if key not in memo:
                    memo[key] = _pair_costs(busy, w, jobs)
                l1, l2, cost = memo[key]
                total = lam * np.maximum(rest, np.maximum(l1, l2)) + cost
                old = lam * max(rest, loads[a], loads[b]) + costs[a] + costs[b]
                s = int(np.argmin(total))
                if total[s] < old - _EPS * max(1.0, abs(old)):
                    order = sorted(jobs, key=lambda j: (-w[j] / max(busy[j], 1e-12), j))
                    part[a] = [order[t] for t in range(len(order)) if (s >> t) & 1]
                    part[b] = [j for j in order if j not in part[a]]
                    loads[a], loads[b] = _loads(busy, [part[a], part[b]])
                    costs[a], costs[b] = (_smith_cost(busy, w, q) for q in (part[a], part[b]))
                    changed = True
                else:
                    settled.add(seen)
        if not changed:
            break
    return part


def tradeoff_partitions(
    busy: Sequence[float], machines: int, weights: Sequence[float], start: Partition
) -> list[Partition]:
    """Splits between the shortest stop and the earliest weighted deliveries.

    From ``start`` (a short split) a descent on ``lam * makespan + sum_k w_k C_k`` per
    ``lam`` in :data:`TRADEOFF_LAMBDAS` (times the stop's total weight, so that a minute of
    stop is worth that many minutes of the average delivery), each from the previous
    one's result: a path from the shortest split towards the earliest deliveries.
    """
    scale = float(sum(weights))
    part = [list(b) for b in start] + [[] for _ in range(machines - len(start))]
    out = []
    memo: _PairMemo = {}
    for lam in TRADEOFF_LAMBDAS:
        part = _descend_tradeoff(busy, weights, part, lam * scale, memo)
        out.append(canonical(part))
    return out
