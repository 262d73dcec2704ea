"""Compiled loops of the roadmap product: T's adjacency, the reachable part in one breadth-first pass, then
the product's CSR rows.

The product T × B of :mod:`ltlplan.planning.product` is never built in full. :func:`adjacency` sorts T's
edges into rows (a counting sort by tail, then each short row by head); :func:`reachable_states` walks the
product implicitly from the initial states, reading that adjacency and the automaton's move table; the
reached set is numbered in increasing (vertex, automaton state) order and :func:`product_rows` writes each
reached row (x, q) directly: for every T edge x → y in increasing y, the moves q → q2 reading J(y) in
increasing q2. The columns of a row therefore increase (the numbering is increasing and the reached set is
closed under successors, so every column is a reached state), and the matrix comes out in canonical CSR
form. Each pass looks at every reached (state, T edge) pair once and allocates only its outputs.

Why compiled: the same construction in numpy (one masked pass per automaton state and per move) took 5.2
of the 21 seconds of a plan at a million samples, mostly in temporaries of one 8-byte entry per T edge;
these loops take about a second. numba is imported lazily, when the first product is built (``import
ltlplan`` stays light), and ``cache=True`` keeps the machine code between runs, as for
:mod:`ltlplan.mdp._kernels`.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def adjacency(n, first, second, weight, directed, index_type_sample):  # pragma: no cover - compiled
    """T's directed adjacency as CSR (ptr, head, weight): rows by tail, heads increasing within a row.

    The edges are ``first[e] → second[e]``, and also ``second[e] → first[e]`` unless ``directed``.
    ``index_type_sample`` is a zero-size array of the head array's dtype. T has each edge once, so the
    rows hold no repeated head.
    """
    m = first.size
    total = m if directed else 2 * m
    ptr = np.zeros(n + 1, dtype=np.int64)
    for e in range(m):
        ptr[first[e] + 1] += 1
        if not directed:
            ptr[second[e] + 1] += 1
    for v in range(n):
        ptr[v + 1] += ptr[v]
    head = np.empty(total, dtype=index_type_sample.dtype)
    out_weight = np.empty(total)
    fill = ptr[:-1].copy()
    for e in range(m):
        a, b, w = first[e], second[e], weight[e]
        head[fill[a]] = b
        out_weight[fill[a]] = w
        fill[a] += 1
        if not directed:
            head[fill[b]] = a
            out_weight[fill[b]] = w
            fill[b] += 1
    # Rows are short (the roadmap's degree): insertion sort, in place.
    for v in range(n):
        lo = ptr[v]
        for k in range(lo + 1, ptr[v + 1]):
            h, w = head[k], out_weight[k]
            j = k - 1
            while j >= lo and head[j] > h:
                head[j + 1] = head[j]
                out_weight[j + 1] = out_weight[j]
                j -= 1
            head[j + 1] = h
            out_weight[j + 1] = w
    return ptr, head, out_weight


@nb.njit(cache=True)
def reachable_states(t_ptr, t_head, label, moves, succ_count, initial, n_automaton):  # pragma: no cover
    """Mark the product states (x * Q + q) reachable from ``initial``; returns the (N * Q,) bool mask.

    ``t_ptr``/``t_head`` are T's directed adjacency (CSR), ``label`` each vertex's label index,
    ``moves[l, q, :succ_count[l, q]]`` the automaton's successors of q reading label l.
    """
    Q = n_automaton
    n = t_ptr.size - 1
    reached = np.zeros(n * Q, dtype=np.bool_)
    queue = np.empty(n * Q, dtype=np.int64)
    tail = 0
    for s in initial:
        if not reached[s]:
            reached[s] = True
            queue[tail] = s
            tail += 1
    head = 0
    while head < tail:
        s = queue[head]
        head += 1
        x = s // Q
        q = s % Q
        for e in range(t_ptr[x], t_ptr[x + 1]):
            y = t_head[e]
            lab = label[y]
            for k in range(succ_count[lab, q]):
                t = y * Q + moves[lab, q, k]
                if not reached[t]:
                    reached[t] = True
                    queue[tail] = t
                    tail += 1
    return reached


@nb.njit(cache=True)
def product_rows(t_ptr, t_head, t_weight, label, moves, succ_count, states, local, n_automaton,
                 indptr, indices, data):  # pragma: no cover - compiled
    """Write the CSR rows of the reached product: ``indptr`` (K + 1,), then ``indices`` and ``data``.

    ``states`` lists the reached states in increasing order and ``local`` maps each to its row. Called
    first with empty ``indices`` and ``data``, it fills ``indptr`` only; then again with arrays of size
    ``indptr[-1]``, it writes the rows.
    """
    Q = n_automaton
    fill = indices.size > 0
    at = 0
    indptr[0] = 0
    for i in range(states.size):
        s = states[i]
        x = s // Q
        q = s % Q
        for e in range(t_ptr[x], t_ptr[x + 1]):
            y = t_head[e]
            lab = label[y]
            count = succ_count[lab, q]
            if fill:
                w = t_weight[e]
                for k in range(count):
                    indices[at + k] = local[y * Q + moves[lab, q, k]]
                    data[at + k] = w
            at += count
        indptr[i + 1] = at
