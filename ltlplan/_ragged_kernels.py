"""Compiled loop behind :func:`ltlplan.ragged.sorted_rows`: an edge list sorted into CSR rows.

A counting sort by tail (one pass to count, one to place, both over the edges in their given order), then
each row sorted by head: insertion sort for the short rows of roadmaps and products (about 17 entries at
any m), a merge sort for long ones, so a vertex of huge degree costs n log n, not n². The same keys give
the same order as a lexicographic sort of (tail, head); equal pairs keep their given order (with both
directions, edge e's reverse counts as listed at e).

Why compiled: sorting the 8.5 million edges of a roadmap at a million samples by one int64 key took 0.6 s
in numpy (the sort, then splitting the keys); the counting sort is linear and takes a fraction of that.
Run as Python on small inputs, compiled by numba on large ones (:mod:`ltlplan._jit`).
"""

from __future__ import annotations

import numpy as np

from ltlplan._jit import kernel

# Rows longer than this are sorted with a merge sort (insertion sort is quadratic).
_SHORT_ROW = 32


@kernel
def sorted_rows(n, tails, heads, values, both_directions, index_sample):  # pragma: no cover - compiled
    """(ptr, heads, values) of the edges ``tails[e] → heads[e]`` (and back when ``both_directions``)
    as rows by tail, heads increasing within a row; ``index_sample`` is a zero-size array of the output
    heads' dtype."""
    m = tails.size
    total = 2 * m if both_directions else m
    ptr = np.zeros(n + 1, dtype=np.int64)
    for e in range(m):
        ptr[tails[e] + 1] += 1
        if both_directions:
            ptr[heads[e] + 1] += 1
    for v in range(n):
        ptr[v + 1] += ptr[v]
    out_heads = np.empty(total, dtype=index_sample.dtype)
    out_values = np.empty(total, dtype=values.dtype)
    fill = ptr[:-1].copy()
    for e in range(m):
        a, b, w = tails[e], heads[e], values[e]
        out_heads[fill[a]] = b
        out_values[fill[a]] = w
        fill[a] += 1
        if both_directions:
            out_heads[fill[b]] = a
            out_values[fill[b]] = w
            fill[b] += 1
    for v in range(n):
        lo, hi = ptr[v], ptr[v + 1]
        if hi - lo > _SHORT_ROW:
            order = np.argsort(out_heads[lo:hi], kind="mergesort")  # stable
            out_heads[lo:hi] = out_heads[lo:hi][order]
            out_values[lo:hi] = out_values[lo:hi][order]
            continue
        for k in range(lo + 1, hi):
            h, w = out_heads[k], out_values[k]
            j = k - 1
            while j >= lo and out_heads[j] > h:
                out_heads[j + 1] = out_heads[j]
                out_values[j + 1] = out_values[j]
                j -= 1
            out_heads[j + 1] = h
            out_values[j + 1] = w
    return ptr, out_heads, out_values
