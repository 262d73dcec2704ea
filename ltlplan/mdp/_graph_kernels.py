"""Compiled graph loops of the MDP precomputation: the input check, the reverse graph, Prob0, Prob1E and its
almost-sure policy, the sub-MDP of the maybe-states, the rounds of the MEC fixpoint and the attractor inside
accepting end components.

These are the loops of :mod:`ltlplan.mdp.qualitative` (Q^no, Q^yes, the almost-sure policy, the sub-MDP) and
of :mod:`ltlplan.mdp.end_components` (the MEC rounds, the attractor), the stage before any number is solved
for. The module is a little longer than 500 lines because these loops share the cascade that kills choices
and the layered backward search, and keeping them together keeps one compiled copy of each.
They are imported lazily, inside the functions that call them, run as Python on small grids and
compiled by numba on large ones (:mod:`ltlplan._jit`; the first large run after an install compiles, a
few seconds; later processes load the machine code, about 0.4 s with numba's import). Each is one
pass, or a worklist, over the CSR entries; the only arrays per entry are the reverse graph's row numbers
and a likely-outcome flag (5 bytes per transition), where the numpy/scipy formulation needed several 8-byte
arrays per transition and a fresh search graph per round. The strongly connected components stay with scipy
(its iterative Pearce algorithm in C beat a compiled Tarjan here by 4x on the cache misses of a deep
search). The loops of the product construction are in :mod:`ltlplan.mdp._product_kernels`, those of the
numerical solve in :mod:`ltlplan.mdp._solve_kernels`.

Why the results are right (the same fixpoints as [PPFM §5.2], in the textbook form):

* :func:`prob0`: a state can reach the target with positive probability under some policy iff it is a target
  or has a choice with an entry into a state that can, and is not an (absorbing) avoid state. Backward
  breadth-first search from the targets over the reverse graph computes exactly that least fixpoint.
* :func:`prob1`: Prob1E, ``νX. μY. target ∪ {s : ∃a. post(s, a) ⊆ X ∧ post(s, a) ∩ Y ≠ ∅}``. A choice is
  *alive* while its state is in X and all its successors are; ``open_rows[s]`` counts the alive choices of
  s. Removing a state from X kills every choice into it (the reverse graph lists them), and a non-target
  state left with no alive choice cannot be in the greatest fixpoint, so it is removed too (a worklist:
  each state is removed once, each reverse entry looked at once per removal). Then the inner least
  fixpoint μY is one backward search from the targets over alive choices (:func:`ranked_search`); states
  of X it does not reach leave X and the cascade resumes. When the search reaches all of X, X is the
  fixpoint: every state of X has an alive choice (so post ⊆ X) with an entry into the search tree.
* The almost-sure policy inside Q^yes: the last search ranks the final alive choices in two layers of
  breadth-first search (likely outcomes, probability ≥ 1/2, first; then all outcomes, ranked after all
  likely layers), so every non-target state of X has a rank one above a state it can move to by an alive
  choice. Each state takes the alive choice
  with the largest probability of moving to a strictly lower rank, which is positive; the chain stays in X
  and from every state has a positive-probability path down the ranks to a target (rank 0), so it reaches
  the target with probability 1.
* :func:`sub_rows` copies the rows of the maybe-states with their entries split by where they lead: among
  the maybe-states (renumbered), into Q^yes (summed into ``b``), elsewhere (only flagged as an exit).
* :func:`check_rows` reads every entry once and reports the first bad one, so that the input check costs a
  few scalars instead of temporaries of the matrix's size.
"""

from __future__ import annotations

import numpy as np

from ltlplan._jit import kernel


@kernel
def row_states(row_start, out):  # pragma: no cover - compiled
    """Fill ``out`` (R,) with the state owning each row."""
    for s in range(row_start.size - 1):
        for r in range(row_start[s], row_start[s + 1]):
            out[r] = s


@kernel
def reverse_rows(indptr, indices, data, n_states, rev_row, rev_likely):  # pragma: no cover - compiled
    """The reverse graph: ``rev_row[rev_ptr[t]:rev_ptr[t+1]]`` are the rows with an entry into state t
    (ascending), ``rev_likely`` whether that entry's probability is at least 1/2; fills both (nnz,) and
    returns ``rev_ptr`` (S + 1,)."""
    rev_ptr = np.zeros(n_states + 1, dtype=np.int64)
    for e in range(indices.size):
        rev_ptr[indices[e] + 1] += 1
    for s in range(n_states):
        rev_ptr[s + 1] += rev_ptr[s]
    fill = rev_ptr[:-1].copy()
    for r in range(indptr.size - 1):
        for e in range(indptr[r], indptr[r + 1]):
            t = indices[e]
            rev_row[fill[t]] = r
            rev_likely[fill[t]] = data[e] >= 0.5
            fill[t] += 1
    return rev_ptr


@kernel
def _enqueue(mask, queue):  # pragma: no cover - compiled
    """Write the states where ``mask`` holds to the front of ``queue``, ascending; returns how many."""
    tail = 0
    for s in range(mask.size):
        if mask[s]:
            queue[tail] = s
            tail += 1
    return tail


@kernel
def prob0(rev_ptr, rev_row, row_state, target, avoid):  # pragma: no cover - compiled
    """Q^no: the states a backward search from ``target`` never reaches, never passing ``avoid``."""
    n = target.size
    reached = target.copy()
    queue = np.empty(n, dtype=np.int64)
    tail = _enqueue(target, queue)
    head = 0
    while head < tail:
        t = queue[head]
        head += 1
        for k in range(rev_ptr[t], rev_ptr[t + 1]):
            s = row_state[rev_row[k]]
            if not reached[s] and not avoid[s]:
                reached[s] = True
                queue[tail] = s
                tail += 1
    return ~reached


@kernel
def _backward_layers(rev_ptr, rev_row, rev_likely, row_state, alive, inside, rank, queue, head, tail, near,
                     likely_only):  # pragma: no cover - compiled
    """Backward breadth-first search from ``queue[head:tail]`` over the ``alive`` rows into unranked
    (``rank < 0``) states within ``inside``, ranking each one above the state it was reached from (the
    layers of :func:`ranked_search` and :func:`attractor_choice`). With ``likely_only`` an unlikely entry
    only marks its state in ``near``. Returns (tail, deepest rank)."""
    top = 0
    while head < tail:
        t = queue[head]
        head += 1
        for k in range(rev_ptr[t], rev_ptr[t + 1]):
            r = rev_row[k]
            if not alive[r]:
                continue
            s = row_state[r]
            if rank[s] >= 0 or not inside[s]:
                continue
            if likely_only and not rev_likely[k]:
                near[s] = True
            else:
                rank[s] = rank[t] + 1
                top = max(top, rank[s])
                queue[tail] = s
                tail += 1
    return tail, top


@kernel
def ranked_search(rev_ptr, rev_row, rev_likely, row_state, alive, inside, seeds, rank, queue,
                   near):  # pragma: no cover - compiled
    """Backward search from ``seeds`` (rank 0) over alive rows within ``inside``, ranking by two layers of
    breadth-first search: first over likely entries only (rank = layer), then over all entries from what
    the first reached (rank = the first search's deepest layer + distance). Ranks are breadth-first
    distances, so they do not depend on the order of discovery; the second search's first layer (states
    one unlikely entry from the first search's set) is collected while the first scans, so every reverse
    entry of a reached state is looked at once. ``near`` (S,) bool is scratch space, left all False."""
    tail = 0
    for s in seeds:
        rank[s] = 0
        queue[tail] = s
        tail += 1
    tail, top = _backward_layers(rev_ptr, rev_row, rev_likely, row_state, alive, inside, rank, queue, 0,
                                 tail, near, True)
    first = tail
    for s in range(rank.size):
        if near[s]:
            near[s] = False
            if rank[s] < 0:
                rank[s] = top + 1
                queue[tail] = s
                tail += 1
    tail, _ = _backward_layers(rev_ptr, rev_row, rev_likely, row_state, alive, inside, rank, queue, first,
                               tail, near, False)
    return tail


@kernel
def progress_choice(indptr, indices, data, row_start, alive, states, rank, choice):  # pragma: no cover
    """For each of ``states``: the alive row with the largest probability of moving to a strictly lower
    rank (the first on ties), written to ``choice`` where that probability is positive."""
    for s in range(row_start.size - 1):
        if not states[s]:
            continue
        best = 0.0
        for r in range(row_start[s], row_start[s + 1]):
            if not alive[r]:
                continue
            score = 0.0
            for e in range(indptr[r], indptr[r + 1]):
                if rank[indices[e]] < rank[s]:
                    score += data[e]
            if score > best:
                best = score
                choice[s] = r


@kernel
def _open_rows(indptr, indices, row_start, owners, choices, inside, alive, count):  # pragma: no cover
    """Mark alive every row of a state in ``owners`` that is allowed (``choices``, or every row when it is
    empty) and has all its successors in ``inside``, counting them in ``count``."""
    every = choices.size == 0
    for s in range(row_start.size - 1):
        if not owners[s]:
            continue
        for r in range(row_start[s], row_start[s + 1]):
            if not (every or choices[r]):
                continue
            stays = True
            for e in range(indptr[r], indptr[r + 1]):
                if not inside[indices[e]]:
                    stays = False
                    break
            if stays:
                alive[r] = True
                count[s] += 1


@kernel
def _drain(rows, n_rows, stack, depth, rev_ptr, rev_row, row_state, alive, count, member):  # pragma: no cover
    """Kill the alive rows among ``rows[:n_rows]``, then, for each state popped off ``stack[:depth]``,
    every alive row into it: the cascade of a removal through the reverse graph. A state whose count of
    alive rows drops to 0 leaves ``member`` and is pushed, so each row dies once and each state is pushed
    once. One loop, with the kill written once in it: a compiled helper called per entry instead made the
    MEC rounds six times slower (the calls were not inlined)."""
    i = 0
    k = 0
    end = 0
    while True:
        if i < n_rows:
            r = rows[i]
            i += 1
        elif k < end:
            r = rev_row[k]
            k += 1
        elif depth > 0:
            depth -= 1
            t = stack[depth]
            k = rev_ptr[t]
            end = rev_ptr[t + 1]
            continue
        else:
            return
        if alive[r]:
            alive[r] = False
            s = row_state[r]
            count[s] -= 1
            if count[s] == 0 and member[s]:
                member[s] = False
                stack[depth] = s
                depth += 1


@kernel
def prob1(indptr, indices, data, row_start, rev_ptr, rev_row, rev_likely, row_state, target,
          no):  # pragma: no cover - compiled
    """Prob1E (module docstring). Returns (Q^yes (S,) bool, chosen global row per state (-1: none),
    outer rounds). ``no`` is Q^no (it contains the avoid states that are not targets)."""
    n = target.size
    n_rows = indptr.size - 1
    X = ~no
    alive = np.zeros(n_rows, dtype=np.bool_)
    open_rows = np.zeros(n, dtype=np.int64)
    _open_rows(indptr, indices, row_start, X & ~target, alive[:0], X, alive, open_rows)
    stack = np.empty(n, dtype=np.int64)
    depth = 0
    for s in range(n):
        if X[s] and not target[s] and open_rows[s] == 0:
            X[s] = False
            stack[depth] = s
            depth += 1
    seeds = np.flatnonzero(target)
    queue = np.empty(n, dtype=np.int64)
    rank = np.full(n, -1, dtype=np.int64)
    near = np.zeros(n, dtype=np.bool_)
    outer = 0
    while True:
        outer += 1
        # Only non-target states of X own alive rows, so a state the cascade removes is one of them.
        _drain(stack[:0], 0, stack, depth, rev_ptr, rev_row, row_state, alive, open_rows, X)
        depth = 0
        # The inner least fixpoint: one search over the alive choices, ranked for the policy below.
        rank[:] = -1
        ranked_search(rev_ptr, rev_row, rev_likely, row_state, alive, X, seeds, rank, queue, near)
        for s in range(n):
            if X[s] and rank[s] < 0:
                X[s] = False
                stack[depth] = s
                depth += 1
        if depth == 0:
            break
    # The last round's ranks are those of the final alive choices.
    choice = np.full(n, -1, dtype=np.int64)
    inner = X & ~target
    progress_choice(indptr, indices, data, row_start, alive, inner, rank, choice)
    for s in range(n):
        if inner[s] and choice[s] < 0:
            raise RuntimeError("a Q^yes state without a progressing choice")
    return X, choice, outer


@kernel
def _kill(rows, n_rows, alive, count, row_state, rev_ptr, rev_row, stack, states):  # pragma: no cover
    """Drop the choices ``rows[:n_rows]`` and, transitively, every alive choice into a state left without
    an alive choice (such a state is in no end component). With no rows given, start from the ``states``
    that have no alive choice."""
    depth = 0
    if n_rows == 0:
        for s in range(count.size):
            if states[s] and count[s] == 0:
                stack[depth] = s
                depth += 1
    # A state's count reaches 0 once, so every state may be pushed (at most once).
    member = np.ones(count.size, dtype=np.bool_)
    _drain(rows, n_rows, stack, depth, rev_ptr, rev_row, row_state, alive, count, member)


@kernel
def mec_start(indptr, indices, data, row_start, rev_ptr, rev_row, row_state, states,
              choices):  # pragma: no cover - compiled
    """The choices an end component of the sub-MDP on ``states`` may use at first: allowed, of a state
    inside, every successor inside; then, transitively, none into a state left without one. Returns
    (alive (R,) bool, count (N,) alive choices per state)."""
    n = row_start.size - 1
    n_rows = indptr.size - 1
    alive = np.zeros(n_rows, dtype=np.bool_)
    count = np.zeros(n, dtype=np.int64)
    _open_rows(indptr, indices, row_start, states, choices, states, alive, count)
    rows = np.empty(0, dtype=np.int64)
    stack = np.empty(n, dtype=np.int64)
    _kill(rows, 0, alive, count, row_state, rev_ptr, rev_row, stack, states)
    return alive, count


@kernel
def mec_graph(indptr, indices, row_start, alive, count, g_indptr, g_indices):  # pragma: no cover
    """The state graph of the alive choices (``s -> t`` once per pair), into ``g_indptr`` (N + 1,) and
    ``g_indices`` (at least the alive entries); returns the number of edges."""
    n = row_start.size - 1
    stamp = np.full(n, -1, dtype=np.int64)
    m = 0
    g_indptr[0] = 0
    for s in range(n):
        if count[s] > 0:
            for r in range(row_start[s], row_start[s + 1]):
                if alive[r]:
                    for e in range(indptr[r], indptr[r + 1]):
                        t = indices[e]
                        if stamp[t] != s:
                            stamp[t] = s
                            g_indices[m] = t
                            m += 1
        g_indptr[s + 1] = m
    return m


@kernel
def mec_round(indptr, indices, row_start, rev_ptr, rev_row, row_state, alive, count, scc, n_scc, required,
              use_required, component, stays, found):  # pragma: no cover - compiled
    """One round of the MEC fixpoint given the SCCs ``scc`` of :func:`mec_graph`'s graph: drop the
    choices that leave their SCC (all of an SCC without a required state), settle the SCCs that lose none
    (numbered from ``found``), and drop, transitively, the choices into states left without one. Returns
    (MECs found so far, whether any state is left)."""
    n = row_start.size - 1
    wanted = np.zeros(n_scc, dtype=np.bool_)
    if use_required:
        for s in range(n):
            if count[s] > 0 and required[s]:
                wanted[scc[s]] = True
    else:
        wanted[:] = True
    broken = ~wanted
    doomed = np.empty(indptr.size - 1, dtype=np.int64)
    n_doomed = 0
    for s in range(n):
        if count[s] == 0:
            continue
        c = scc[s]
        for r in range(row_start[s], row_start[s + 1]):
            if not alive[r]:
                continue
            leaves = not wanted[c]
            if not leaves:
                for e in range(indptr[r], indptr[r + 1]):
                    if scc[indices[e]] != c:
                        leaves = True
                        break
            if leaves:
                doomed[n_doomed] = r
                n_doomed += 1
                broken[c] = True
    # An SCC that loses no choice is a MEC (every MEC lies inside one SCC of every round): settle it.
    number = np.full(n_scc, -1, dtype=np.int64)
    for s in range(n):
        if count[s] > 0 and not broken[scc[s]]:
            c = scc[s]
            if number[c] < 0:
                number[c] = found
                found += 1
            component[s] = number[c]
            for r in range(row_start[s], row_start[s + 1]):
                if alive[r]:
                    stays[r] = True
                    alive[r] = False
            count[s] = 0
    stack = np.empty(n, dtype=np.int64)
    _kill(doomed, n_doomed, alive, count, row_state, rev_ptr, rev_row, stack, count >= 0)
    left = False
    for s in range(n):
        if count[s] > 0:
            left = True
            break
    return found, left


@kernel
def attractor_choice(indptr, indices, data, row_start, rev_ptr, rev_row, row_state, stays, goals,
                     accepted):  # pragma: no cover - compiled
    """Layers of a backward search from ``goals`` over the ``stays`` rows, and for each ``accepted`` state
    the staying row (offset in its group) that is *good* (on a goal, or with a successor one layer closer)
    with the least expected next layer, the first on ties; -1 where none."""
    n = row_start.size - 1
    dist = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int64)
    tail = _enqueue(goals, queue)
    for i in range(tail):
        dist[queue[i]] = 0
    unused = np.zeros(0, dtype=np.bool_)  # no likely-first layering: neither read nor written
    _backward_layers(rev_ptr, rev_row, unused, row_state, stays, np.ones(n, dtype=np.bool_), dist, queue, 0,
                     tail, unused, False)
    choice = np.full(n, -1, dtype=np.int64)
    for s in range(n):
        if not accepted[s]:
            continue
        best = np.inf
        for r in range(row_start[s], row_start[s + 1]):
            if not stays[r]:
                continue
            good = dist[s] == 0
            score = 0.0
            for e in range(indptr[r], indptr[r + 1]):
                t = indices[e]
                score += data[e] * max(dist[t], 0)
                if dist[t] == dist[s] - 1:
                    good = True
            if good and score < best:
                best = score
                choice[s] = r - row_start[s]
    return dist, choice


@kernel
def check_rows(indptr, data):  # pragma: no cover - compiled
    """One pass over a CSR matrix's rows without temporaries: (whether an entry is negative or not
    finite, whether one is 0, the first row without entries or -1, the row whose sum is farthest from 1
    and that sum). Each row is summed in order from 0, as scipy's matrix-vector product does."""
    bad = False
    zero = False
    empty = -1
    worst = -1
    worst_sum = 1.0
    worst_gap = -1.0
    for r in range(indptr.size - 1):
        if indptr[r + 1] == indptr[r] and empty < 0:
            empty = r
        total = 0.0
        for e in range(indptr[r], indptr[r + 1]):
            v = data[e]
            if not (v >= 0.0) or not np.isfinite(v):
                bad = True
            elif v == 0.0:
                zero = True
            total += v
        gap = abs(total - 1.0)
        if gap > worst_gap:
            worst_gap = gap
            worst = r
            worst_sum = total
    return bad, zero, empty, worst, worst_sum


@kernel
def sub_rows(indptr, indices, data, row_start, states, local, yes, index_dtype):  # pragma: no cover
    """The rows of ``states`` (ascending global numbers; ``local`` (S,) their local numbers, -1 elsewhere)
    as a local MDP in one pass: (global row per local row, group starts, local state per row, the CSR
    arrays of the entries among ``states`` renumbered locally, the probability of moving into ``yes`` in
    one step (summed in entry order from 0), whether the row has an entry outside ``states``)."""
    n = states.size
    m = 0
    inner = 0
    for i in range(n):
        s = states[i]
        m += row_start[s + 1] - row_start[s]
        for e in range(indptr[row_start[s]], indptr[row_start[s + 1]]):
            if local[indices[e]] >= 0:
                inner += 1
    rows = np.empty(m, dtype=np.int64)
    group = np.empty(n + 1, dtype=np.int64)
    row_local = np.empty(m, dtype=np.int64)
    a_indptr = np.empty(m + 1, dtype=index_dtype)
    a_indices = np.empty(inner, dtype=index_dtype)
    a_data = np.empty(inner, dtype=data.dtype)
    b = np.empty(m, dtype=data.dtype)
    exits = np.zeros(m, dtype=np.bool_)
    j = 0
    k = 0
    group[0] = 0
    a_indptr[0] = 0
    for i in range(n):
        s = states[i]
        for r in range(row_start[s], row_start[s + 1]):
            rows[j] = r
            row_local[j] = i
            into_yes = 0.0
            for e in range(indptr[r], indptr[r + 1]):
                t = indices[e]
                if local[t] >= 0:
                    a_indices[k] = local[t]
                    a_data[k] = data[e]
                    k += 1
                else:
                    exits[j] = True
                    if yes[t]:
                        into_yes += data[e]
            b[j] = into_yes
            j += 1
            a_indptr[j] = k
        group[i + 1] = j
    return rows, group, row_local, a_indptr, a_indices, a_data, b, exits
