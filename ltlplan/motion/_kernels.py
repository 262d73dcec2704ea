"""Compiled loop of the neighbour search: all pairs of points within a radius, from a grid of cells.

:func:`ltlplan.motion.base.euclidean_pairs` needs every pair (i, j), i < j, j ≥ ``start``, at distance at
most r. The points are bucketed into cells of side s ≥ r (a counting sort by cell), so the partner of a
point lies in its own cell or one of the 3^n − 1 cells around it. :func:`pairs_within` sorts the points by
cell (a counting sort, copying them so that a cell's points are contiguous in memory), then walks them in
that order and pairs each with the later points of its own cell and the points of half of the
neighbouring cells (the offsets whose first non-zero entry is positive): every pair of points in
neighbouring cells is looked at exactly once, and needs no deduplication.

Why compiled: a k-d tree (``scipy.spatial.cKDTree.query_pairs``) took 1.3 s of the roadmap's 8 s at a
million samples in 2-D (8.5 million pairs); the grid takes a fraction of that, since every point looks at
a fixed stencil of cells holding about 3^n times its expected number of neighbours.
Run as Python on small inputs, compiled by numba on large ones (:mod:`ltlplan._jit`).
"""

from __future__ import annotations

import numpy as np

from ltlplan._jit import kernel


@kernel
def pairs_within(points, lo, side, dims, half, start, r2, capacity):  # pragma: no cover - compiled
    """The pairs (i, j), i < j, j ≥ ``start``, with |p_i − p_j|² ≤ ``r2``: two arrays, in no set order.

    The grid has cells of side ``side`` from ``lo``, ``dims`` cells per axis (their product fits the
    memory of an int64 per cell); ``half`` is the half stencil (the neighbour offsets whose first non-zero
    entry is positive, so that each pair of neighbouring cells is visited once). ``capacity`` is a first
    guess of the number of pairs; the output grows when it is exceeded.
    """
    n, d = points.shape
    n_cells = 1
    for a in range(d):
        n_cells *= dims[a]
    # Each point's cell (row-major index), then a counting sort: the points copied in cell order.
    key = np.empty(n, dtype=np.int64)
    cell_start = np.zeros(n_cells + 1, dtype=np.int64)
    for t in range(n):
        k = 0
        for a in range(d):
            c = int(np.floor((points[t, a] - lo[a]) / side))
            c = min(max(c, 0), dims[a] - 1)
            k = k * dims[a] + c
        key[t] = k
        cell_start[k + 1] += 1
    for c in range(n_cells):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    index = np.empty(n, dtype=np.int64)
    sorted_points = np.empty((n, d))
    cell = np.empty((n, d), dtype=np.int64)
    for t in range(n):  # in increasing t: a cell's points stay in increasing order
        at = fill[key[t]]
        fill[key[t]] += 1
        index[at] = t
        rest = key[t]
        for a in range(d - 1, -1, -1):
            cell[at, a] = rest % dims[a]
            rest //= dims[a]
        for a in range(d):
            sorted_points[at, a] = points[t, a]
    out_i = np.empty(max(capacity, 16), dtype=np.int64)
    out_j = np.empty(max(capacity, 16), dtype=np.int64)
    count = 0
    for t in range(n):
        own = 0
        for a in range(d):
            own = own * dims[a] + cell[t, a]
        a_index = index[t]
        # The points after t in its own cell, then those of the cells of the half stencil.
        for o in range(-1, half.shape[0]):
            if o < 0:
                first, last = t + 1, cell_start[own + 1]
            else:
                other = 0
                inside = True
                for a in range(d):
                    c = cell[t, a] + half[o, a]
                    if c < 0 or c >= dims[a]:
                        inside = False
                        break
                    other = other * dims[a] + c
                if not inside:
                    continue
                first, last = cell_start[other], cell_start[other + 1]
            for u in range(first, last):
                b_index = index[u]
                if a_index < start and b_index < start:
                    continue
                dd = 0.0
                for a in range(d):
                    diff = sorted_points[t, a] - sorted_points[u, a]
                    dd += diff * diff
                if dd <= r2:
                    if count == out_i.size:
                        grown = out_i.size + out_i.size // 2
                        out_i = np.concatenate((out_i, np.empty(grown - out_i.size, dtype=np.int64)))
                        out_j = np.concatenate((out_j, np.empty(grown - out_j.size, dtype=np.int64)))
                    out_i[count] = min(a_index, b_index)
                    out_j[count] = max(a_index, b_index)
                    count += 1
    return out_i[:count], out_j[:count]  # views: the unused tail was never written, so never resident
