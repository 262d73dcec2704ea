"""Compiled loops of the roadmap product: its reachable part in one breadth-first pass, then its CSR rows.

The product T × B of :mod:`ltlplan.planning.product` is never built in full. :func:`reachable_states`
walks it implicitly from the initial states, reading T's adjacency and the automaton's move table; the
reached set is then numbered in increasing (vertex, automaton state) order and :func:`product_rows`
writes each reached row (x, q) directly: for every T edge x → y in increasing y, the moves q → q2 reading
J(y) in increasing q2. The columns of a row therefore increase (the numbering is increasing and the
reached set is closed under successors, so every column is a reached state), and the matrix comes out in
canonical CSR form. Each pass looks at every reached (state, T edge) pair once; the numpy formulation
this replaces built the whole N × Q product first and filtered it, with several 8-byte arrays per edge.

Compiled with numba, imported lazily (``import ltlplan`` stays light); ``cache=True`` keeps the machine
code between runs.
"""

from __future__ import annotations

import numba as nb
import numpy as np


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

