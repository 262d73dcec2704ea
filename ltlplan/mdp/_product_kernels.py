"""Compiled loops of the product of a grid MDP with a deterministic automaton ([PPFM §5.2], [spec §6]).

:func:`product_search` finds the reachable (cell, memory) pairs and :func:`product_transitions` fills the
product's CSR arrays; :mod:`ltlplan.mdp.product` calls them (and argues the construction) and imports this
module lazily, inside the function that builds the product; small products run the loops as Python, large
ones compiled (:mod:`ltlplan._jit`).
Both are right by construction: the automaton is deterministic, so the product successor of (cell,
memory) through an MDP entry into cell t is the single pair (t, δ(memory, label(t))), and a breadth-first
search over those pairs from the start pairs visits exactly the reachable ones; the rows are the MDP's rows
with every successor renumbered, so the probabilities are copied, never recomputed.
"""

from __future__ import annotations

import numpy as np

from ltlplan._jit import kernel


@kernel
def product_search(indptr, indices, num_actions, label_index, successors, start_memory,
                   num_memory):  # pragma: no cover - compiled
    """The (cell, memory) pairs reachable from every cell's start pair, as an (S·Q,) bool mask indexed
    ``cell * Q + memory``: a breadth-first search over the MDP's entries (the automaton being
    deterministic, a product successor is fixed by the successor cell)."""
    n_cells = label_index.size
    seen = np.zeros(n_cells * num_memory, dtype=np.bool_)
    queue = np.empty(n_cells * num_memory, dtype=np.int64)
    tail = 0
    for c in range(n_cells):
        pair = c * num_memory + start_memory[c]
        if not seen[pair]:
            seen[pair] = True
            queue[tail] = pair
            tail += 1
    head = 0
    while head < tail:
        pair = queue[head]
        head += 1
        c = pair // num_memory
        q = pair - c * num_memory
        for r in range(c * num_actions, (c + 1) * num_actions):
            for e in range(indptr[r], indptr[r + 1]):
                t = indices[e]
                nxt = t * num_memory + successors[label_index[t], q]
                if not seen[nxt]:
                    seen[nxt] = True
                    queue[tail] = nxt
                    tail += 1
    return seen


@kernel
def product_transitions(indptr, indices, data, num_actions, label_index, successors, cell, memory,
                        flat_index, num_memory, out_indptr, out_indices, out_data):  # pragma: no cover
    """Fill the product's CSR arrays: row ``i·A + a`` of product state ``i = (cell, memory)`` is row
    ``cell·A + a`` of the MDP with each successor cell ``t`` replaced by ``(t, δ(memory, K(t)))``."""
    k = 0
    out_indptr[0] = 0
    for i in range(cell.size):
        c = cell[i]
        q = memory[i]
        for a in range(num_actions):
            r = c * num_actions + a
            for e in range(indptr[r], indptr[r + 1]):
                t = indices[e]
                out_indices[k] = flat_index[t * num_memory + successors[label_index[t], q]]
                out_data[k] = data[e]
                k += 1
            out_indptr[i * num_actions + a + 1] = k
