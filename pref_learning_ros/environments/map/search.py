"""
Exact shortest paths on a map lattice, compiled with numba (the same loop in Python without).

``search`` is one best-first search over a CSR graph with non-negative edge costs. With
``h = 0`` it is Dijkstra from many sources; with a lower bound ``h`` of the cost to the goal and
a goal node it is A*, stopping when the first state of the goal node leaves the queue, which is
then a cheapest one. Stale queue entries are skipped, and a state whose cost improves after it
was expanded is queued again, so the result is exact for any admissible ``h`` (the planner's is
also consistent, so nothing is expanded twice but for rounding). ``limit`` prunes states whose
``g + h`` exceeds the cost of a known path (no optimal path passes there). Compiled once per
process (``kernel()``), with numba's disk cache when it can write one; ``PREF_LEARNING_ROS_JIT=0``
or a missing numba runs the same loop in Python, which is exact but slow (the tests run both).
"""

from __future__ import annotations

import functools
import logging
import math
import os
from typing import Callable

import numpy as np

__all__ = ['kernel', 'search']

log = logging.getLogger(__name__)


def _push(hk, hv, n, key, val):
    """Add ``(key, val)`` to the binary min-heap of ``n`` entries; return the new size."""
    i = n
    hk[i] = key
    hv[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] <= hk[i]:
            break
        hk[p], hk[i] = hk[i], hk[p]
        hv[p], hv[i] = hv[i], hv[p]
        i = p
    return n + 1


def _pop(hk, hv, n):
    """Drop the heap's top (read ``hk[0]``, ``hv[0]`` first); return the new size."""
    n -= 1
    hk[0] = hk[n]
    hv[0] = hv[n]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= n:
            break
        b = a + 1
        m = a if (b >= n or hk[a] <= hk[b]) else b
        if hk[i] <= hk[m]:
            break
        hk[m], hk[i] = hk[i], hk[m]
        hv[m], hv[i] = hv[i], hv[m]
        i = m
    return n


def _search(indptr, indices, cost, h, sources, goal_node, headings, limit):
    """Return ``(g, pred, found)``: costs, predecessors, the goal state reached (or -1)."""
    n = indptr.size - 1
    g = np.full(n, np.inf)
    pred = np.full(n, -1, np.int64)
    hk = np.empty(indices.size + sources.size)
    hv = np.empty(indices.size + sources.size, np.int64)
    size = 0
    for s in sources:
        g[s] = 0.0
        size = _push(hk, hv, size, h[s], s)
    found = -1
    while size > 0:
        f = hk[0]
        s = hv[0]
        size = _pop(hk, hv, size)
        gs = g[s]
        if f > gs + h[s]:                       # stale: the state was reached cheaper since
            continue
        if goal_node >= 0 and s // headings == goal_node:
            found = s
            break
        for e in range(indptr[s], indptr[s + 1]):
            t = indices[e]
            gt = gs + cost[e]
            if gt < g[t]:
                ft = gt + h[t]
                if ft > limit or not ft < math.inf:   # no optimal path (or none) goes there
                    continue
                g[t] = gt
                pred[t] = s
                size = _push(hk, hv, size, ft, t)
    return g, pred, found


@functools.lru_cache(maxsize=None)
def kernel() -> Callable:
    """Return the compiled search, or the Python one without numba / with the JIT off."""
    if os.environ.get('PREF_LEARNING_ROS_JIT', '1') == '0':
        return _search
    try:
        import numba
    except ImportError:
        return _search
    for cache in (True, False):
        try:
            opts = {'cache': cache, 'nogil': True}
            push, pop = numba.njit(**opts)(_push), numba.njit(**opts)(_pop)
            compiled = numba.njit(**opts)(_with(push, pop))
            compiled(np.array([0, 1, 1], np.int32), np.array([1], np.int32), np.ones(1),
                     np.zeros(2), np.zeros(1, np.int64), 1, 1, math.inf)
            return compiled
        except Exception as exc:      # noqa: B902 - any numba failure: next option
            log.warning('numba could not compile the map search (cache=%s): %s', cache, exc)
    return _search


def _with(push, pop) -> Callable:
    """Return ``_search`` calling the given heap functions (numba needs compiled callees)."""
    glb = dict(_search.__globals__, _push=push, _pop=pop)
    fn = type(_search)(_search.__code__, glb, '_search_compiled')
    fn.__doc__ = _search.__doc__
    return fn


def search(indptr: np.ndarray, indices: np.ndarray, cost: np.ndarray, h: np.ndarray,
           sources: np.ndarray, goal_node: int = -1, headings: int = 1,
           limit: float = math.inf, compiled: bool = True
           ) -> tuple[np.ndarray, np.ndarray, int]:
    """Search from ``sources`` (module docstring); ``compiled=False`` runs the Python loop."""
    fn = kernel() if compiled else _search
    return fn(indptr, indices, np.ascontiguousarray(cost, dtype=float),
              np.ascontiguousarray(h, dtype=float), np.asarray(sources, np.int64),
              int(goal_node), int(headings), float(limit))
