"""Compiled numerical loops of the sound reachability solve: the Bellman products with the best choice per
state, and a policy's chain solved one strongly connected component at a time.

:mod:`ltlplan.mdp.reachability` (policy iteration and the certificates) calls these, importing this module
lazily inside its functions; they run as Python on small inputs and compiled by numba on large ones
(:mod:`ltlplan._jit`). The graph loops that come before them, up to the sub-MDP of the maybe-states, are in
:mod:`ltlplan.mdp._graph_kernels`.

Why the results are right:

* :func:`group_best` is the Bellman product ``A x + b`` with the best row of every state, summed in the
  order of scipy's matrix-vector product, so policy iteration sees the numbers numpy would give it.
* :func:`chain_solve` solves a policy's system ``(I - A) x = b``. Numbered so that every entry leads to
  the same or an earlier strongly connected component, the matrix is block lower triangular: solving the
  components in order, everything a component's rows refer to outside it is known, and what is left is
  that component's own small system, solved by Gaussian elimination with partial pivoting (a singleton is
  one division). This is the exact solution, as LU's is, up to rounding: the certificates that follow
  check the bounds built from it, not trust it. The kernel verifies the order at every entry rather than
  rely on how scipy numbers components, and reports a broken order, a component too large to solve
  densely, or a zero pivot, instead of guessing. :func:`chain_solve_part` stops at a component too large
  for dense elimination and resumes after it: the caller solves that one block with a sparse LU (its
  references outside are all solved by then, by the same triangular order), so one large component no
  longer sends the whole chain to a general solver.
"""

from __future__ import annotations

import numpy as np

from ltlplan._jit import kernel


@kernel
def chain_order(label, n_labels):  # pragma: no cover - compiled
    """Members of every component, contiguous: (start (n_labels + 1,), members (n,)), in state order."""
    n = label.size
    start = np.zeros(n_labels + 1, dtype=np.int64)
    for s in range(n):
        start[label[s] + 1] += 1
    for c in range(n_labels):
        start[c + 1] += start[c]
    members = np.empty(n, dtype=np.int64)
    fill = start[:-1].copy()
    for s in range(n):
        members[fill[label[s]]] = s
        fill[label[s]] += 1
    return start, members


@kernel
def chain_solve(indptr, indices, data, rhs, label, n_labels, max_block):  # pragma: no cover - compiled
    """Solve ``(I - A) x = rhs`` (``rhs`` (n, k)) one strongly connected component of A at a time.

    ``label`` numbers the components so that every entry of A leads to a component of the same or a
    smaller number (sinks first), which makes ``I - A`` block triangular: taking the components in
    order, each block's outside entries are already solved and move to its right-hand side. A singleton
    divides by ``1 - A_ss``; a larger block (at most ``max_block`` states) is solved densely by Gaussian
    elimination with partial pivoting. Returns (x, status): 0 solved; 1 an entry breaks the order or a
    block is larger than ``max_block`` (nothing is claimed: use a general solver); 2 a pivot is 0 (the
    system is singular in floating point). :func:`chain_solve_part` is the same loop, resumable after a
    large block solved elsewhere.
    """
    start, members = chain_order(label, n_labels)
    x = np.zeros((label.size, rhs.shape[1]), dtype=np.float64)
    status, _ = chain_solve_part(indptr, indices, data, rhs, label, start, members, x, 0, max_block)
    return x, 1 if status == 3 else status


@kernel
def chain_solve_part(indptr, indices, data, rhs, label, start, members, x, c0,
                     max_block):  # pragma: no cover - compiled
    """The loop of :func:`chain_solve` from component ``c0`` on, writing ``x`` in place; returns (status,
    component): status 0, 1 and 2 as there (1 only for a broken order), or 3 when component ``c`` is larger
    than ``max_block``: the caller solves that block (everything it refers to outside is in ``x`` by then)
    and resumes at ``c + 1``."""
    n = label.size
    n_labels = start.size - 1
    k = rhs.shape[1]
    pos = np.full(n, -1, dtype=np.int64)
    acc = np.empty(k, dtype=np.float64)
    for c in range(c0, n_labels):
        size = start[c + 1] - start[c]
        if size == 1:
            s = members[start[c]]
            diag = 0.0
            for j in range(k):
                acc[j] = rhs[s, j]
            for e in range(indptr[s], indptr[s + 1]):
                t = indices[e]
                if t == s:
                    diag += data[e]
                elif label[t] > c:
                    return 1, c
                else:
                    for j in range(k):
                        acc[j] += data[e] * x[t, j]
            denom = 1.0 - diag
            if not denom > 0.0:
                return 2, c
            for j in range(k):
                x[s, j] = acc[j] / denom
            continue
        if size > max_block:
            return 3, c
        M = np.zeros((size, size), dtype=np.float64)
        r = np.empty((size, k), dtype=np.float64)
        for i in range(size):
            pos[members[start[c] + i]] = i
        for i in range(size):
            s = members[start[c] + i]
            M[i, i] = 1.0
            for j in range(k):
                r[i, j] = rhs[s, j]
            for e in range(indptr[s], indptr[s + 1]):
                t = indices[e]
                if label[t] == c:
                    M[i, pos[t]] -= data[e]
                elif label[t] > c:
                    return 1, c
                else:
                    for j in range(k):
                        r[i, j] += data[e] * x[t, j]
        for i in range(size):                       # elimination with partial pivoting
            p = i
            for h in range(i + 1, size):
                if abs(M[h, i]) > abs(M[p, i]):
                    p = h
            if M[p, i] == 0.0:
                return 2, c
            if p != i:
                for h in range(size):
                    M[i, h], M[p, h] = M[p, h], M[i, h]
                for j in range(k):
                    r[i, j], r[p, j] = r[p, j], r[i, j]
            for h in range(i + 1, size):
                f = M[h, i] / M[i, i]
                if f != 0.0:
                    for g in range(i, size):
                        M[h, g] -= f * M[i, g]
                    for j in range(k):
                        r[h, j] -= f * r[i, j]
        for i in range(size - 1, -1, -1):           # back substitution
            for j in range(k):
                total = r[i, j]
                for h in range(i + 1, size):
                    total -= M[i, h] * r[h, j]
                r[i, j] = total / M[i, i]
        for i in range(size):
            s = members[start[c] + i]
            pos[s] = -1
            for j in range(k):
                x[s, j] = r[i, j]
    return 0, n_labels


@kernel
def group_best(indptr, indices, data, b, group, x, sigma):  # pragma: no cover - compiled
    """For every row group c of the matrix (rows ``group[c] .. group[c+1] - 1``): the largest
    ``Q_r = (A x)_r + b_r``, the first row attaining it, and ``Q`` at row ``sigma[c]`` (when ``sigma`` has
    an entry per group). Each ``(A x)_r`` is summed in entry order from 0, as scipy's matrix-vector
    product does, so the values are those of ``A @ x + b``."""
    nc = group.size - 1
    best = np.empty(nc, dtype=np.float64)
    arg = np.empty(nc, dtype=np.int64)
    current = np.empty(nc if sigma.size == nc else 0, dtype=np.float64)
    for c in range(nc):
        top = -np.inf
        at = group[c]
        for r in range(group[c], group[c + 1]):
            total = 0.0
            for e in range(indptr[r], indptr[r + 1]):
                total += data[e] * x[indices[e]]
            value = total + b[r]
            if value > top:
                top = value
                at = r
            if current.size and r == sigma[c]:
                current[c] = value
        best[c] = top
        arg[c] = at
    return best, arg, current


@kernel(inline=True)
def _reverse(indptr, indices, n, kept):  # pragma: no cover - compiled
    """The rows with an entry into each of the n columns, in increasing row order, by a counting sort:
    (start (n + 1,), rows) with column t's rows ``rows[start[t]:start[t + 1]]``; only the rows r with
    ``kept[r]`` when ``kept`` is not empty. The reverse graph of the backward searches below."""
    every = kept.size == 0
    start = np.zeros(n + 1, dtype=np.int64)
    for r in range(indptr.size - 1):
        if every or kept[r]:
            for e in range(indptr[r], indptr[r + 1]):
                start[indices[e] + 1] += 1
    for t in range(n):
        start[t + 1] += start[t]
    rows = np.empty(start[n], dtype=np.int64)
    fill = start[:-1].copy()
    for r in range(indptr.size - 1):
        if every or kept[r]:
            for e in range(indptr[r], indptr[r + 1]):
                t = indices[e]
                rows[fill[t]] = r
                fill[t] += 1
    return start, rows


@kernel
def walk_rows(indptr, indices, row_local, internal, seeds, n):  # pragma: no cover - compiled
    """For every state that a backward breadth-first search from ``seeds`` reaches over internal rows: the
    first internal row (in the search's order) with an entry into a state found before it; -1 elsewhere
    and at the seeds.

    An internal row's successors all lie in its state's own end component, so the search never leaves the
    component of the seed it started from, and every state it picks a row for moves with positive
    probability one step closer (in the search's distance) to a seed: the walk of
    :func:`ltlplan.mdp.reachability._lift_policy`, which reaches a seed almost surely.
    """
    count, rev = _reverse(indptr, indices, n, internal)  # reverse graph of the internal rows' entries
    pick = np.full(n, -1, dtype=np.int64)
    found = np.zeros(n, dtype=np.bool_)
    queue = np.empty(n, dtype=np.int64)
    head = tail = 0
    for s in seeds:
        if not found[s]:
            found[s] = True
            queue[tail] = s
            tail += 1
    while head < tail:
        t = queue[head]
        head += 1
        for k in range(count[t], count[t + 1]):
            r = rev[k]
            s = row_local[r]
            if not found[s]:
                found[s] = True
                pick[s] = r
                queue[tail] = s
                tail += 1
    return pick


@kernel
def reach_count(indptr, indices, seeds):  # pragma: no cover - compiled
    """Number of states of the chain (CSR rows ``indptr``, ``indices``; n = ``seeds.size``) that reach a
    state with ``seeds`` True along its entries, the seeds included: a backward breadth-first search."""
    n = seeds.size
    count, rev = _reverse(indptr, indices, n, np.zeros(0, dtype=np.bool_))
    found = seeds.copy()
    queue = np.flatnonzero(seeds)
    queue = np.concatenate((queue, np.empty(n - queue.size, dtype=queue.dtype)))
    head, tail = 0, int(seeds.sum())
    while head < tail:
        t = queue[head]
        head += 1
        for k in range(count[t], count[t + 1]):
            s = rev[k]
            if not found[s]:
                found[s] = True
                queue[tail] = s
                tail += 1
    return tail


@kernel
def layered_policy(indptr, indices, data, b, group):  # pragma: no cover - compiled
    """A first policy for policy iteration: per state (row group), the row with the most probability into
    states strictly nearer to the target, by the layers of a backward breadth-first search (layer 0:
    a row moves into the target, ``b > 0``); the first row where no layer reaches. Any policy would do
    (every one is proper on the quotient); this one follows the passages, so few improvements remain."""
    nc = group.size - 1
    m = b.size
    owner = np.empty(m, dtype=np.int64)
    for c in range(nc):
        for r in range(group[c], group[c + 1]):
            owner[r] = c
    count, rev = _reverse(indptr, indices, nc, np.zeros(0, dtype=np.bool_))
    unset = np.iinfo(np.int64).max
    layer = np.full(nc, unset, dtype=np.int64)
    queue = np.empty(nc, dtype=np.int64)
    tail = 0
    for r in range(m):
        c = owner[r]
        if b[r] > 0 and layer[c] == unset:
            layer[c] = 0
            queue[tail] = c
            tail += 1
    head = 0
    while head < tail:
        t = queue[head]
        head += 1
        for k in range(count[t], count[t + 1]):
            c = owner[rev[k]]
            if layer[c] == unset:
                layer[c] = layer[t] + 1
                queue[tail] = c
                tail += 1
    sigma = np.empty(nc, dtype=np.int64)
    for c in range(nc):
        best = -1.0
        sigma[c] = group[c]
        for r in range(group[c], group[c + 1]):
            mass = b[r]
            for e in range(indptr[r], indptr[r + 1]):
                if layer[indices[e]] < layer[c]:
                    mass += data[e]
            if mass > best:
                best = mass
                sigma[c] = r
    return sigma
