"""Compiled loop of the grid MDP's transition matrix ([spec §5]): :func:`ltlplan.mdp.grid.grid_transitions`
prepares the slots of every action (its distinct target offsets, sorted) and this fills the CSR arrays.

Why it is the matrix numpy built before: for every cell and action the outcomes are added into their slot
in the same order (an outcome outside the grid into the slot of the cell itself), so every sum is the same
floating-point sum; the slots are visited in their sorted order and the empty ones skipped, as the mask
``rows > 0`` did.
"""

from __future__ import annotations

import numpy as np

from ltlplan._jit import kernel


@kernel
def fill_transitions(nx, ny, offsets, probs, slot_key, slot_of, bounce_slot, indptr, indices,
                     data):  # pragma: no cover - compiled
    """Fill the CSR arrays of the (4 S, S) matrix, row ``4 s + a`` over the slots of ``slot_key[a]``; with
    ``indices`` and ``data`` of size 0, only count: return the number of entries either way."""
    S = nx * ny
    actions, width = slot_key.shape
    k = probs.size
    write = indices.size > 0
    val = np.zeros(width, dtype=np.float64)
    if write:
        indptr[0] = 0
    e = 0
    for s in range(S):
        i = s // ny
        j = s - i * ny
        for a in range(actions):
            for w in range(width):
                val[w] = 0.0
            for o in range(k):
                ti = i + offsets[a, o, 0]
                tj = j + offsets[a, o, 1]
                if ti >= 0 and ti < nx and tj >= 0 and tj < ny:
                    val[slot_of[a, o]] += probs[o]
                else:
                    val[bounce_slot[a]] += probs[o]
            for w in range(width):
                if val[w] > 0:
                    if write:
                        indices[e] = s + slot_key[a, w]
                        data[e] = val[w]
                    e += 1
            if write:
                indptr[s * actions + a + 1] = e
    return e
