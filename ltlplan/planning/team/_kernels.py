"""Compiled expansion of the joint product's layers, for teams of point robots ([spec §11]).

:func:`expand_points` does what :func:`ltlplan.planning.team.product._expand` does with arrays, state by
state and joint step by joint step, in the same order: for every product state (x, q) of the layer, every
combination of the robots' options (option 0 a stay, option c the c-th out-edge of the robot's vertex)
counted in mixed radix with robot 0 fastest, the all-stay combination left out; a combination whose
letter no move of q reads is dropped first; then the separation of every pair of robots along the step
(the exact closed form of :func:`ltlplan.planning.team.separation.segment_pair_min_sq`, the same
arithmetic in the same order); then one product edge per move q → q2 reading the target's letter, in the
automaton's order. The edge list is therefore the numpy expansion's, element for element (a test compares
them). It runs twice over a layer: once to count each state's edges, once to write them, so that it
allocates only its outputs.

Why compiled: the numpy expansion builds a temporary of several 8-byte entries per candidate joint step
and robot (the decoding, the heads, the label combination, the separation's four end points); on 2 robots
× 300 samples (15 million product edges) it took about 8 s of a 10 s plan. It always runs compiled (a
layer's joint steps are many times its arrays' size), so numba is imported when the first team product
of point robots is built; numba's cache keeps the machine code between runs.
"""

from __future__ import annotations

import numpy as np

from ltlplan._jit import kernel


@kernel(inline=True)
def _pair_min_sq(pos_i, vi, hi, pos_j, vj, hj):  # pragma: no cover - compiled
    """min over s of |(a + s(b − a)) − (c + s(d − c))|² for a, b = robot i's step, c, d = robot j's."""
    dim = pos_i.shape[1]
    dd = 0.0
    rd = 0.0
    for t in range(dim):
        r0 = pos_i[vi, t] - pos_j[vj, t]
        dr = (pos_i[hi, t] - pos_i[vi, t]) - (pos_j[hj, t] - pos_j[vj, t])
        dd += dr * dr
        rd += r0 * dr
    s = 0.0
    if dd > 0:
        s = -rd / dd
    s = min(max(s, 0.0), 1.0)
    near = 0.0
    start = 0.0
    end = 0.0
    for t in range(dim):
        r0 = pos_i[vi, t] - pos_j[vj, t]
        dr = (pos_i[hi, t] - pos_i[vi, t]) - (pos_j[hj, t] - pos_j[vj, t])
        c = r0 + s * dr
        near += c * c
        start += r0 * r0
        e = r0 + dr
        end += e * e
    return min(near, min(start, end))


@kernel
def expand_points(glob, n_automaton, radix, sizes, ptr_off, ptrs, edge_off, heads, weights, label_off,
                  labels, strides, moves, succ, positions, pos_off, pairs, sep_sq, count_only, counts,
                  out_src, out_dst, out_sum, out_max):  # pragma: no cover - compiled
    """One layer's product edges (module docstring). With ``count_only`` fill ``counts`` (edges per state)
    and return their total; otherwise write the edges at the offsets ``counts`` gives (its cumulative sum)
    into ``out_*`` and return the total written. Robot r's arrays are the slices ``*_off[r]:*_off[r+1]``
    of the concatenated ``ptrs``, ``heads``/``weights``, ``labels`` and ``positions``."""
    k = len(sizes)
    v = np.empty(k, dtype=np.int64)
    opt = np.empty(k, dtype=np.int64)
    head = np.empty(k, dtype=np.int64)
    length = np.empty(k, dtype=np.float64)
    total = 0
    for n in range(len(glob)):
        g = glob[n]
        joint = g // n_automaton
        q = g % n_automaton
        combos = 1
        for r in range(k):
            v[r] = (joint // radix[r]) % sizes[r]
            p = ptr_off[r] + v[r]
            opt[r] = ptrs[p + 1] - ptrs[p] + 1
            combos *= opt[r]
        written = 0
        if not count_only:
            written = counts[n]
        edges_here = 0
        for m in range(1, combos):
            rest = m
            combo = 0
            target = 0
            w_sum = 0.0
            w_max = 0.0
            for r in range(k):
                choice = rest % opt[r]
                rest //= opt[r]
                if choice == 0:
                    head[r] = v[r]
                    length[r] = 0.0
                else:
                    e = edge_off[r] + ptrs[ptr_off[r] + v[r]] + choice - 1
                    head[r] = heads[e]
                    length[r] = weights[e]
                combo += labels[label_off[r] + head[r]] * strides[r]
            n_moves = succ[combo, q]
            if n_moves == 0:
                continue
            ok = True
            for t in range(pairs.shape[0]):
                i = pairs[t, 0]
                j = pairs[t, 1]
                d2 = _pair_min_sq(positions[pos_off[i]:pos_off[i + 1]], v[i], head[i],
                                  positions[pos_off[j]:pos_off[j + 1]], v[j], head[j])
                if d2 < sep_sq:
                    ok = False
                    break
            if not ok:
                continue
            for r in range(k):
                target += head[r] * radix[r]
                w_sum += length[r]
                w_max = max(w_max, length[r])
            if count_only:
                edges_here += n_moves
                continue
            for rank in range(n_moves):
                out_src[written] = g
                out_dst[written] = target * n_automaton + moves[combo, q, rank]
                out_sum[written] = w_sum
                out_max[written] = w_max
                written += 1
                edges_here += 1
        if count_only:
            counts[n] = edges_here
        total += edges_here
    return total
