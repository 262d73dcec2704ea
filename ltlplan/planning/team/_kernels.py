"""Compiled construction of the joint product of a team of point robots ([spec §11]).

Two passes, as for one robot (:mod:`ltlplan.planning._kernels`). :func:`joint_reach` walks the reachable
product breadth first from the initial states, marking reached states in a bitmap and recording the length
of every reached state's row; :func:`joint_rows` then writes each row, for the reached states in increasing
order, straight into CSR arrays. Both enumerate a state's edges with :func:`_row`, the one definition of
a joint product edge: for product state (x, q), every combination of the robots' options (each robot's
out-edges and its stay, in increasing order of the vertex it leads to) counted in mixed radix with robot 0
fastest, the all-stay combination left out; a combination whose letter no move of q reads is dropped
first; then the separation of every pair of robots along the step (the exact closed form of
:func:`ltlplan.planning.team.separation.segment_pair_min_sq`, the same arithmetic); then one product edge
per move q → q2 reading the target's letter, in increasing q2. The target of a combination is
Σ head_r · M_r with robot k − 1's digit the most significant, so counting with robot 0 fastest over
options sorted by head visits the targets in increasing order, and the product numbers x · Q + q2
increase along a row: the rows come out sorted, the matrix is canonical CSR without a sort, and the edge
set is the array code's (:func:`ltlplan.planning.team.product._expand`, which a test compares with it).
The step costs are summed in robot order, as there.

The separation closed form is skipped for a pair whose start points are more than the separation plus
the lengths of both steps apart: along a step the two positions are a + s(b − a) and c + s(d − c), so
their distance is at least |a − c| − s|b − a| − s|d − c| ≥ |a − c| − |b − a| − |d − c| (triangle
inequality), and that exceeds the separation. The test uses the separation enlarged by 10⁻⁹ times the
separation plus the largest coordinate, far above the rounding of these sums, so where it skips, the
closed form would have found the pair apart too: the decision is the same, only cheaper.

Why compiled: the array code builds a temporary of several 8-byte entries per candidate joint step and
robot; on 2 robots × 300 samples (15 million product edges) it took about 8 s of a 10 s plan. A layered
version of this kernel still kept every edge as (source, target, two weights) and built the CSR matrix by
a sort (2.9 s there); the two passes keep 12 bytes per edge and no sort. Small products run as Python
(:mod:`ltlplan._jit`).
"""

from __future__ import annotations

import numpy as np

from ltlplan._jit import kernel


@kernel(inline=True)
def _pair_min_sq(v_pos, opt_pos, i, di, j, dj):  # pragma: no cover - compiled
    """min over s of |(a + s(b − a)) − (c + s(d − c))|² for robot i's step a → b (``v_pos[i]`` to its
    option ``di``, ``opt_pos[i, di]``) and robot j's step c → d."""
    dim = v_pos.shape[1]
    dd = 0.0
    rd = 0.0
    for t in range(dim):
        r0 = v_pos[i, t] - v_pos[j, t]
        dr = (opt_pos[i, di, t] - v_pos[i, t]) - (opt_pos[j, dj, t] - v_pos[j, t])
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
        r0 = v_pos[i, t] - v_pos[j, t]
        dr = (opt_pos[i, di, t] - v_pos[i, t]) - (opt_pos[j, dj, t] - v_pos[j, t])
        c = r0 + s * dr
        near += c * c
        start += r0 * r0
        e = r0 + dr
        end += e * e
    return min(near, min(start, end))


@kernel(inline=True)
def _option(r, n, h, w, label_off, labels, strides, radix, positions, pos_off, v_pos, opt_w, opt_combo,
            opt_target, opt_pos, opt_len):  # pragma: no cover - compiled
    """Option n of robot r: to vertex h at cost w, with what a combination adds for it (its share of the
    letter's combination and of the target's number), h's position and the step's length."""
    opt_w[r, n] = w
    opt_combo[r, n] = labels[label_off[r] + h] * strides[r]
    opt_target[r, n] = h * radix[r]
    length = 0.0
    for t in range(positions.shape[1]):
        x = positions[pos_off[r] + h, t]
        opt_pos[r, n, t] = x
        length += (x - v_pos[r, t]) ** 2
    opt_len[r, n] = np.sqrt(length)


@kernel(inline=True)
def _options(r, vr, ptr_off, ptrs, edge_off, heads, weights, label_off, labels, strides, radix, positions,
             pos_off, v_pos, opt_w, opt_combo, opt_target, opt_pos, opt_len):  # pragma: no cover - compiled
    """Robot r's options at its vertex vr, in increasing order of the vertex they lead to: its out-edges
    (heads ascending in CSR) with the stay (cost 0) inserted where vr falls. Returns (number of options,
    position of the stay)."""
    p = ptr_off[r] + vr
    n = 0
    stay = -1
    for e in range(edge_off[r] + ptrs[p], edge_off[r] + ptrs[p + 1]):
        h = heads[e]
        if stay < 0 and vr < h:
            _option(r, n, vr, 0.0, label_off, labels, strides, radix, positions, pos_off, v_pos, opt_w,
                    opt_combo, opt_target, opt_pos, opt_len)
            stay = n
            n += 1
        _option(r, n, h, weights[e], label_off, labels, strides, radix, positions, pos_off, v_pos, opt_w,
                opt_combo, opt_target, opt_pos, opt_len)
        n += 1
    if stay < 0:
        _option(r, n, vr, 0.0, label_off, labels, strides, radix, positions, pos_off, v_pos, opt_w,
                opt_combo, opt_target, opt_pos, opt_len)
        stay = n
        n += 1
    return n, stay


@kernel(inline=True)
def _row(g, n_automaton, radix, sizes, ptr_off, ptrs, edge_off, heads, weights, label_off, labels, strides,
         moves, succ, positions, pos_off, pairs, sep_sq, sep_far, scratch, row_t, row_s,
         row_m):  # pragma: no cover - compiled
    """The product edges out of state ``g`` (module docstring), in increasing target order, into
    ``row_t`` (targets), ``row_s`` (summed step costs) and ``row_m`` (largest step cost); returns their
    number. ``scratch`` is :func:`_scratch`'s."""
    v, opts, stays, digit, v_pos, opt_w, opt_combo, opt_target, opt_pos, opt_len, pair_far = scratch
    k = len(sizes)
    joint = g // n_automaton
    q = g % n_automaton
    for r in range(k):
        v[r] = (joint // radix[r]) % sizes[r]
        for t in range(positions.shape[1]):
            v_pos[r, t] = positions[pos_off[r] + v[r], t]
        opts[r], stays[r] = _options(r, v[r], ptr_off, ptrs, edge_off, heads, weights, label_off, labels,
                                     strides, radix, positions, pos_off, v_pos, opt_w, opt_combo, opt_target,
                                     opt_pos, opt_len)
        digit[r] = 0
    for t in range(pairs.shape[0]):
        # Two robots that start a step this far apart, less the lengths of their steps, stay apart
        # (module docstring): the closed form is needed only when they might come closer.
        d = 0.0
        for a in range(positions.shape[1]):
            d += (v_pos[pairs[t, 0], a] - v_pos[pairs[t, 1], a]) ** 2
        pair_far[t] = np.sqrt(d) - sep_far
    n = 0
    while True:
        all_stay = True
        for r in range(k):
            if digit[r] != stays[r]:
                all_stay = False
                break
        if not all_stay:
            combo = 0
            for r in range(k):
                combo += opt_combo[r, digit[r]]
            n_moves = succ[combo, q]
            ok = n_moves > 0
            if ok:
                for t in range(pairs.shape[0]):
                    i = pairs[t, 0]
                    j = pairs[t, 1]
                    if opt_len[i, digit[i]] + opt_len[j, digit[j]] <= pair_far[t]:
                        continue
                    if _pair_min_sq(v_pos, opt_pos, i, digit[i], j, digit[j]) < sep_sq:
                        ok = False
                        break
            if ok:
                target = 0
                w_sum = 0.0
                w_max = 0.0
                for r in range(k):
                    target += opt_target[r, digit[r]]
                    w = opt_w[r, digit[r]]
                    w_sum += w
                    w_max = max(w_max, w)
                for rank in range(n_moves):
                    row_t[n] = target * n_automaton + moves[combo, q, rank]
                    row_s[n] = w_sum
                    row_m[n] = w_max
                    n += 1
        r = 0
        while r < k:  # the next combination: robot 0's digit fastest
            digit[r] += 1
            if digit[r] < opts[r]:
                break
            digit[r] = 0
            r += 1
        if r == k:
            return n


@kernel(inline=True)
def _scratch(k, max_options, dim, n_pairs):  # pragma: no cover - compiled
    """The per-state scratch of :func:`_row`: each robot's vertex, option count, stay, digit, position,
    per option its cost, combination share, target share, position and step length, and per pair of
    robots the distance beyond which their steps cannot bring them closer than the separation."""
    return (np.empty(k, dtype=np.int64), np.empty(k, dtype=np.int64), np.empty(k, dtype=np.int64),
            np.empty(k, dtype=np.int64), np.empty((k, dim), dtype=np.float64),
            np.empty((k, max_options), dtype=np.float64), np.empty((k, max_options), dtype=np.int64),
            np.empty((k, max_options), dtype=np.int64), np.empty((k, max_options, dim), dtype=np.float64),
            np.empty((k, max_options), dtype=np.float64), np.empty(max(n_pairs, 1), dtype=np.float64))


@kernel
def joint_reach(initial, n_automaton, radix, sizes, ptr_off, ptrs, edge_off, heads, weights, label_off,
                labels, strides, moves, succ, positions, pos_off, pairs, sep_sq, sep_far, reached,
                max_options, max_row):  # pragma: no cover - compiled
    """Breadth-first search of the reachable product from ``initial``, marking ``reached`` (the bitmap over
    every joint vertex × automaton state): the reached states in the order found and each one's number of
    edges."""
    scratch = _scratch(len(sizes), max_options, positions.shape[1], pairs.shape[0])
    row_t = np.empty(max_row, dtype=np.int64)
    row_s = np.empty(max_row, dtype=np.float64)
    row_m = np.empty(max_row, dtype=np.float64)
    capacity = max(1024, 4 * len(initial))
    queue = np.empty(capacity, dtype=np.int64)
    length = np.empty(capacity, dtype=np.int64)
    tail = 0
    for s in initial:
        if not reached[s]:
            reached[s] = True
            queue[tail] = s
            tail += 1
    at = 0
    while at < tail:
        n = _row(queue[at], n_automaton, radix, sizes, ptr_off, ptrs, edge_off, heads, weights, label_off,
                 labels, strides, moves, succ, positions, pos_off, pairs, sep_sq, sep_far, scratch, row_t,
                 row_s, row_m)
        length[at] = n
        for e in range(n):
            t = row_t[e]
            if not reached[t]:
                reached[t] = True
                if tail == capacity:  # grow both arrays (doubling: amortised constant per state)
                    capacity *= 2
                    grown = np.empty(capacity, dtype=np.int64)
                    grown[:tail] = queue[:tail]
                    queue = grown
                    grown_length = np.empty(capacity, dtype=np.int64)
                    grown_length[:tail] = length[:tail]
                    length = grown_length
                queue[tail] = t
                tail += 1
        at += 1
    return queue[:tail].copy(), length[:tail].copy()


@kernel
def joint_rows(states, n_automaton, radix, sizes, ptr_off, ptrs, edge_off, heads, weights, label_off, labels,
               strides, moves, succ, positions, pos_off, pairs, sep_sq, sep_far, max_options, max_row, rank,
               indptr, out_indices, out_sum, out_max, with_max):  # pragma: no cover - compiled
    """Write the rows of the reached ``states`` (increasing) into CSR arrays: columns are local numbers
    (``rank[t]`` when ``rank`` is not empty, else t's position in ``states``), weights the summed and, with
    ``with_max``, the largest step cost. Returns the number of rows whose length differs from ``indptr``
    (0: the two passes agree)."""
    scratch = _scratch(len(sizes), max_options, positions.shape[1], pairs.shape[0])
    row_t = np.empty(max_row, dtype=np.int64)
    row_s = np.empty(max_row, dtype=np.float64)
    row_m = np.empty(max_row, dtype=np.float64)
    use_rank = len(rank) > 0
    wrong = 0
    for s in range(len(states)):
        n = _row(states[s], n_automaton, radix, sizes, ptr_off, ptrs, edge_off, heads, weights, label_off,
                 labels, strides, moves, succ, positions, pos_off, pairs, sep_sq, sep_far, scratch, row_t,
                 row_s, row_m)
        at = indptr[s]
        if at + n != indptr[s + 1]:
            wrong += 1
            continue
        for e in range(n):
            t = row_t[e]
            out_indices[at + e] = rank[t] if use_rank else np.searchsorted(states, t)
            out_sum[at + e] = row_s[e]
            if with_max:
                out_max[at + e] = row_m[e]
    return wrong
