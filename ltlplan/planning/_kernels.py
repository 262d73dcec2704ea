"""Compiled loops of the roadmap product and its search: the product's reachable part and CSR rows, and
Dijkstra's algorithm.

The product
-----------
The product T × B of :mod:`ltlplan.planning.product` is never built in full. T's edges are sorted into
rows first (:func:`ltlplan.ragged.sorted_rows`); :func:`reachable_states` walks the product implicitly
from the initial states, reading that adjacency and the automaton's move table; the
reached set is numbered in increasing (vertex, automaton state) order and :func:`product_rows` writes each
reached row (x, q) directly: for every T edge x → y in increasing y, the moves q → q2 reading J(y) in
increasing q2. The columns of a row therefore increase (the numbering is increasing and the reached set is
closed under successors, so every column is a reached state), and the matrix comes out in canonical CSR
form. Each pass looks at every reached (state, T edge) pair once and allocates only its outputs.

Shortest paths
--------------
:func:`shortest_paths` is Dijkstra's algorithm from a set of sources (the distance to the nearest one, or
the least start distance plus the distance from a source, for a search that enters states at given
distances), with scipy's ``limit`` semantics (a state is reached iff its distance is at most the limit)
and optional predecessors. It keeps a 4-ary heap with decrease-key (a position per state), which is
correct for the non-negative weights of every graph the search builds: a state leaves the heap at its
final distance, so each row is scanned once. The distances are the same sums in the same order of
relaxation as any label-setting Dijkstra, so they equal scipy's bit for bit; where two paths are equally
short, the predecessor may name either (both are shortest paths).

The search is bound by memory latency (40 million edges at a million samples, visited in a
data-dependent order). When a state first enters the heap, the kernel asks the processor to fetch its
row (``llvm.prefetch``, a hint that never faults); it is scanned much later, by which time the row is in
cache. With the hint one search takes about half of scipy's time on that graph (0.51 s against 0.97 s),
without it about three quarters (0.72 s). The hint is emitted through a small numba intrinsic; if the
installed llvmlite cannot compile it, the module falls back to the same kernel without it. (A search of
a small graph runs as Python, :mod:`ltlplan._jit`, where the hint is a no-op.)

A search can also stop and go on (:class:`SearchInProgress`, :func:`_resume`): the caller keeps the
heap between calls, stops when a chosen state is settled and goes on within a limit, and the distances
are those of one search (the lasso search cuts its prefix distances so, at the cost of a first lasso).
:func:`induced_rows` copies the rows of a set of states, keeping the edges among them, for the search's
components.

This module is long because its searches (plain, guided, resumable) must agree to the bit, and keeping
them beside the one heap they inline (:func:`_sift_up`, :func:`_sift_down`) and the product loops whose
rows they read lets one read check that they relax in the same order.

Why compiled: the same product construction in numpy (one masked pass per automaton state and per move)
took 5.2 of the 21 seconds of a plan at a million samples, mostly in temporaries of one 8-byte entry per
T edge; these loops take about a second. numba is imported only when a product too large for
plain Python is built (:mod:`ltlplan._jit`), and numba's cache keeps the machine code between runs, as
for the MDP loops (:mod:`ltlplan.mdp._graph_kernels`).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ltlplan._jit import kernel, substitute

NO_PREDECESSOR = -9999  # scipy.sparse.csgraph's marker, which the search's path walks also read
_HEAP_ARITY = 4  # a 4-ary heap beat 2-, 8- and 16-ary ones and lazy deletion on the product at 10⁶


@kernel
def reachable_states(t_ptr, t_head, label, moves, succ_count, initial, n_automaton):  # pragma: no cover
    """Mark the product states (x * Q + q) reachable from ``initial``: the (N * Q,) bool mask, and the
    length of each reached state's product row (its edges), 0 elsewhere.

    ``t_ptr``/``t_head`` are T's directed adjacency (CSR), ``label`` each vertex's label index,
    ``moves[l, q, :succ_count[l, q]]`` the automaton's successors of q reading label l.
    """
    Q = n_automaton
    n = t_ptr.size - 1
    reached = np.zeros(n * Q, dtype=np.bool_)
    row_length = np.zeros(n * Q, dtype=np.int64)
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
        length = 0
        for e in range(t_ptr[x], t_ptr[x + 1]):
            y = t_head[e]
            lab = label[y]
            length += succ_count[lab, q]
            for k in range(succ_count[lab, q]):
                t = y * Q + moves[lab, q, k]
                if not reached[t]:
                    reached[t] = True
                    queue[tail] = t
                    tail += 1
        row_length[s] = length
    return reached, row_length


@kernel
def product_rows(t_ptr, t_head, t_weight, label, moves, succ_count, states, local, n_automaton,
                 indptr, indices, data):  # pragma: no cover - compiled
    """Write the CSR rows of the reached product into ``indices`` and ``data``.

    ``states`` lists the reached states in increasing order, ``local`` maps each to its row, and
    ``indptr`` (K + 1,) holds where each row starts (from :func:`reachable_states`' row lengths).
    """
    Q = n_automaton
    for i in range(states.size):
        s = states[i]
        x = s // Q
        q = s % Q
        at = indptr[i]
        for e in range(t_ptr[x], t_ptr[x + 1]):
            y = t_head[e]
            lab = label[y]
            w = t_weight[e]
            for k in range(succ_count[lab, q]):
                indices[at] = local[y * Q + moves[lab, q, k]]
                data[at] = w
                at += 1


@kernel
def cheapest_edges_inside(indptr, indices, data, component, slot, rows):  # pragma: no cover - compiled
    """Per marked state (``slot[v]`` ≥ 0 its position), the cheapest edge out of it and into it among the
    edges that stay inside its component (``component[v]``, ≥ 0): two arrays over the positions, inf
    where there is none. One pass over the edges of ``rows``, which must hold every state of the marked
    states' components."""
    k = 0
    for v in range(slot.size):
        if slot[v] >= 0:
            k += 1
    out_min = np.full(k, np.inf)
    in_min = np.full(k, np.inf)
    for r in range(rows.size):
        u = rows[r]
        su = slot[u]
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            sv = slot[v]
            if (su >= 0 or sv >= 0) and component[u] == component[v]:
                w = data[e]
                if su >= 0 and w < out_min[su]:
                    out_min[su] = w
                if sv >= 0 and w < in_min[sv]:
                    in_min[sv] = w
    return out_min, in_min


# -- shortest paths ------------------------------------------------------------------------------------

def _build_prefetch() -> Any:  # pragma: no cover - compiled
    """The numba intrinsic ``_prefetch(arr, idx)``: hint the processor to load the cache line of
    ``arr[idx]`` (a read; keep it in every cache level)."""
    import llvmlite.binding as llvm
    import numba as nb
    from llvmlite import ir
    from numba.core import cgutils
    from numba.extending import intrinsic

    # The intrinsic's name carries its pointer type: typed pointers up to LLVM 16, opaque after.
    name = "llvm.prefetch.p0" if llvm.llvm_version_info[0] >= 17 else "llvm.prefetch.p0i8"

    def typer(typingctx, arr, idx):
        if not isinstance(arr, nb.types.Array) or not isinstance(idx, nb.types.Integer):
            return None

        def codegen(context, builder, signature, args):
            aryty = signature.args[0]
            ary = context.make_array(aryty)(context, builder, args[0])
            ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]], wraparound=False)
            i8p, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
            signature_ir = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
            fn = cgutils.get_or_insert_function(builder.module, signature_ir, name)
            builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])
            return context.get_dummy_value()

        return nb.types.void(arr, idx), codegen

    return intrinsic(typer)


def _no_prefetch(arr, idx) -> None:
    """The Python variant of the hint: nothing to do (it never changes a result)."""


_prefetch: Any = substitute(_no_prefetch, _build_prefetch)  # _prefetch(arr, idx) in the kernels


@kernel(inline=True)
def _sift_up(keys, nodes, slot, i, key, node):  # pragma: no cover - compiled
    """Put (key, node) in the hole at heap position i and move it towards the root."""
    while i > 0:
        parent = (i - 1) // _HEAP_ARITY
        if keys[parent] <= key:
            break
        keys[i] = keys[parent]
        nodes[i] = nodes[parent]
        slot[nodes[i]] = i
        i = parent
    keys[i] = key
    nodes[i] = node
    slot[node] = i


@kernel(inline=True)
def _sift_down(keys, nodes, slot, size, key, node):  # pragma: no cover - compiled
    """Put (key, node) in the hole at the root and move it down."""
    i = 0
    while True:
        child = _HEAP_ARITY * i + 1
        if child >= size:
            break
        best, best_key = child, keys[child]
        for c in range(child + 1, min(child + _HEAP_ARITY, size)):
            if keys[c] < best_key:
                best, best_key = c, keys[c]
        if best_key >= key:
            break
        keys[i] = best_key
        nodes[i] = nodes[best]
        slot[nodes[i]] = i
        i = best
    keys[i] = key
    nodes[i] = node
    slot[node] = i


@kernel(inline=True)
def _pop(keys, nodes, slot, size):  # pragma: no cover - compiled
    """Remove the heap's root (its state's ``slot`` becomes −1) and return the heap's new size."""
    slot[nodes[0]] = -1
    size -= 1
    if size > 0:
        _sift_down(keys, nodes, slot, size, keys[size], nodes[size])
    return size


@kernel(inline=True)
def _push(indptr, indices, data, keys, nodes, slot, size, key, v, prefetch):  # pragma: no cover - compiled
    """Put state v in the heap at ``key``, or lower its key there (a smaller key only moves up); return the
    heap's size. A state entering the heap has its row fetched ahead (``prefetch``): it is scanned when v
    leaves the heap, usually thousands of pops later."""
    at = slot[v]
    if at >= 0:
        _sift_up(keys, nodes, slot, at, key, v)
        return size
    if prefetch:
        first, last = indptr[v], indptr[v + 1] - 1
        _prefetch(indices, first)
        _prefetch(indices, last)
        _prefetch(data, first)
        _prefetch(data, first + 8)
        _prefetch(data, last)
    _sift_up(keys, nodes, slot, size, key, v)
    return size + 1


@kernel(inline=True)
def _search(indptr, indices, data, sources, start, limit, want_pred, prefetch):  # pragma: no cover - compiled
    """Dijkstra from ``sources`` at ``start`` within ``limit``: (dist, pred). The heap is set up by
    :func:`_begin` and run to its end by :func:`_resume`, the loop a search that stops and goes on
    (:class:`SearchInProgress`) runs in parts."""
    n = indptr.size - 1
    dist, pred, keys, nodes, slot, size = _begin(n, sources, start, want_pred, limit)
    _resume(indptr, indices, data, dist, pred, keys, nodes, slot, size, limit, np.zeros(0, dtype=np.bool_),
            want_pred, prefetch)
    return dist, pred


@kernel(inline=True)
def _resume(indptr, indices, data, dist, pred, keys, nodes, slot, size, limit, stop, want_pred,
            prefetch):  # pragma: no cover - compiled
    """:func:`_search`'s loop on a heap kept by the caller (``keys``, ``nodes``, ``slot``, ``size``): pop
    and scan until the heap is empty, or its least key exceeds ``limit`` (left in the heap), or a state u
    with ``stop[u]`` has been popped and scanned (an empty ``stop`` never stops). Returns the heap's size
    and that u (−1 when it did not stop there). Called again it goes on where it stopped, so the distances
    are those of one uninterrupted search (with the last call's limit); on ties a predecessor may name
    another equally short path than that search's, the heap having held other states."""
    stopping = stop.size > 0
    while size > 0:
        if keys[0] > limit:
            break
        u = nodes[0]
        du = keys[0]
        size = _pop(keys, nodes, slot, size)
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            nd = du + data[e]
            if nd <= limit and dist[v] > nd:
                dist[v] = nd
                if want_pred:
                    pred[v] = u
                size = _push(indptr, indices, data, keys, nodes, slot, size, nd, v, prefetch)
        if stopping and stop[u]:
            return size, u
    return size, -1


@kernel(inline=True)
def _empty_heap(n, want_pred):  # pragma: no cover - compiled
    """A search's arrays before anything is pushed: (dist, pred, keys, nodes, slot); ``slot`` is each
    state's heap position, −1 when not in the heap."""
    dist = np.full(n, np.inf)
    pred = np.full(n if want_pred else 0, NO_PREDECESSOR, dtype=np.int32)
    return dist, pred, np.empty(n), np.empty(n, dtype=np.int32), np.full(n, -1, dtype=np.int32)


@kernel
def _begin(n, sources, start, want_pred, limit):  # pragma: no cover - compiled
    """The state of a search from ``sources`` at ``start`` (those within ``limit``) before its first pop:
    (dist, pred, keys, nodes, slot, size), as :func:`_empty_heap` makes them."""
    dist, pred, keys, nodes, slot = _empty_heap(n, want_pred)
    size = 0
    for k in range(sources.size):
        s, d0 = sources[k], start[k]
        if d0 <= limit and d0 < dist[s]:
            dist[s] = d0
            size = _push(slot, slot, keys, keys, nodes, slot, size, d0, s, False)  # no row to fetch
    return dist, pred, keys, nodes, slot, size


@kernel
def _resume_prefetching(indptr, indices, data, dist, pred, keys, nodes, slot, size, limit, stop,
                        want_pred):  # pragma: no cover - compiled
    return _resume(indptr, indices, data, dist, pred, keys, nodes, slot, size, limit, stop, want_pred, True)


@kernel
def _resume_plain(indptr, indices, data, dist, pred, keys, nodes, slot, size, limit, stop,
                  want_pred):  # pragma: no cover - compiled
    return _resume(indptr, indices, data, dist, pred, keys, nodes, slot, size, limit, stop, want_pred, False)


# _guided with a zero potential is _search, but reading the potential at every relaxation costs: on fig1's
# product at m = 300,000 (12 million edges) it gave the same distances in 0.153 s against _search's 0.142 s,
# so the plain search, the one most calls make, keeps its own loop.
@kernel(inline=True)
def _guided(indptr, indices, data, at_pos, sources, start, limit, potential, key_limit, want_pred, target,
            prefetch):  # pragma: no cover - compiled
    """Dijkstra with a potential (A*): states leave the heap in order of ``dist + potential``; a state is
    kept iff its distance is at most ``limit`` and its key at most ``key_limit``.

    With a consistent potential (``potential[u] <= w(u, v) + potential[v]`` on every edge, ``inf`` allowed
    where nothing useful lies beyond) every kept state leaves the heap at its final distance, which is the
    same sum in the same order of relaxation as plain Dijkstra's. A state whose key exceeds ``key_limit``
    is reported unreached (``inf``) even when its distance is within ``limit``. A state improved after it
    left the heap (only where rounding breaks consistency) is put back and scanned again, so the distances
    are exact in any case. With ``target`` >= 0 the search stops when the target leaves the heap (its
    distance is then final; others may not be). With a non-empty ``at_pos`` the weight of entry e is
    ``data[at_pos[e]]`` (a transpose that points into the forward graph's weights, :func:`transpose`).
    """
    by_pos = at_pos.size > 0
    n = indptr.size - 1
    dist, pred, keys, nodes, slot = _empty_heap(n, want_pred)
    size = 0
    for k in range(sources.size):
        s, d0 = sources[k], start[k]
        key = d0 + potential[s]
        if d0 <= limit and key <= key_limit and d0 < dist[s]:
            dist[s] = d0
            size = _push(indptr, indices, data, keys, nodes, slot, size, key, s, False)
    while size > 0:
        u = nodes[0]
        du = dist[u]
        if u == target:
            break
        size = _pop(keys, nodes, slot, size)
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            nd = du + (data[at_pos[e]] if by_pos else data[e])
            if nd <= limit and dist[v] > nd:
                key = nd + potential[v]
                if not key <= key_limit:
                    continue
                dist[v] = nd
                if want_pred:
                    pred[v] = u
                size = _push(indptr, indices, data, keys, nodes, slot, size, key, v, prefetch)
    # States pruned by their key never got a distance; a state whose key passed is exact.
    return dist, pred


@kernel
def _guided_prefetching(indptr, indices, data, at_pos, sources, start, limit, potential, key_limit,
                        want_pred, target):  # pragma: no cover - compiled
    return _guided(indptr, indices, data, at_pos, sources, start, limit, potential, key_limit, want_pred,
                   target, True)


@kernel
def _guided_plain(indptr, indices, data, at_pos, sources, start, limit, potential, key_limit,
                  want_pred, target):  # pragma: no cover - compiled
    return _guided(indptr, indices, data, at_pos, sources, start, limit, potential, key_limit, want_pred,
                   target, False)


@kernel
def _search_prefetching(indptr, indices, data, sources, start, limit, want_pred):  # pragma: no cover
    return _search(indptr, indices, data, sources, start, limit, want_pred, True)


@kernel
def _search_plain(indptr, indices, data, sources, start, limit, want_pred):  # pragma: no cover - compiled
    return _search(indptr, indices, data, sources, start, limit, want_pred, False)


@functools.cache
def _pick_search() -> Any:
    """The compiled prefetching kernel if this llvmlite compiles and runs it, else the plain one."""
    # The types of the search's own calls (int32 CSR, int64 sources), so the probe loads that machine code.
    probe = (np.array([0, 1, 1], dtype=np.int32), np.array([1], dtype=np.int32), np.array([1.0]),
             np.array([0]), np.zeros(1), np.inf, True)
    try:
        if _search_prefetching.compiled(*probe)[0].tolist() == [0.0, 1.0]:
            return _search_prefetching.compiled
    except Exception:  # noqa: BLE001 - any compile failure of the hint means: go without it
        pass
    return _search_plain.compiled


@functools.cache
def _pick_guided() -> Any:
    """The compiled A* kernel with the hint where :func:`_pick_search` chose the hint, else without."""
    return (_guided_prefetching if _pick_search() is _search_prefetching.compiled else _guided_plain).compiled


def shortest_paths(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, sources: np.ndarray,
                   start: np.ndarray, limit: float, want_pred: bool) -> tuple[np.ndarray, np.ndarray]:
    """Dijkstra from ``sources`` on a CSR graph of non-negative weights: (dist, pred).

    ``dist[v]`` is the least ``start[k] + d(sources[k], v)`` (the distance from the nearest source when
    ``start`` is zero), ``inf`` beyond ``limit`` (reached iff at most it); ``pred[v]`` the state before v
    on a shortest path, :data:`NO_PREDECESSOR` at the states where one starts and at unreached states (an
    empty array unless ``want_pred``).
    """
    args = (indptr, indices, data, sources, start, limit, want_pred)
    if _search_plain.small(args):  # plain Python, without the hint
        return _search_plain(*args)
    return _pick_search()(*args)


class SearchInProgress:
    """A Dijkstra search that can stop at chosen states and go on later (:func:`_resume`): ``dist`` and
    ``pred`` as :func:`shortest_paths` gives them for every state popped so far; the rest tentative."""

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, sources: np.ndarray,
                 start: np.ndarray, want_pred: bool) -> None:
        self.graph = (indptr, indices, data)
        self.want_pred = want_pred
        n = indptr.size - 1
        self.dist, self.pred, self._keys, self._nodes, self._slot, self._size = _begin(
            n, sources, start, want_pred, np.inf)

    def until(self, stop: np.ndarray, limit: float = np.inf) -> int:
        """Go on until a state u with ``stop[u]`` has been popped (its distance is then final; returned),
        or no state within ``limit`` is left (−1). An empty ``stop`` never stops."""
        args = (*self.graph, self.dist, self.pred, self._keys, self._nodes, self._slot, self._size,
                float(limit), stop, self.want_pred)
        run = _resume_plain if _resume_plain.small(args) else _pick_resume()  # as shortest_paths chooses
        self._size, u = run(*args)
        return int(u)

    def finish(self, limit: float) -> tuple[np.ndarray, np.ndarray]:
        """Go on to the end within ``limit``; return (dist, pred) with ``inf`` (and no predecessor) beyond
        it: the distances :func:`shortest_paths` gives with that limit, predecessors on shortest paths."""
        self.until(np.zeros(0, dtype=np.bool_), limit)
        beyond = self.dist > limit
        self.dist[beyond] = np.inf
        if self.want_pred:
            self.pred[beyond] = NO_PREDECESSOR
        return self.dist, self.pred


@functools.cache
def _pick_resume() -> Any:
    """The compiled resumable loop with the hint where :func:`_pick_search` chose the hint, else without."""
    return (_resume_prefetching if _pick_search() is _search_prefetching.compiled else _resume_plain).compiled


def guided_shortest_paths(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, at_pos: np.ndarray,
                          sources: np.ndarray, start: np.ndarray, limit: float, potential: np.ndarray,
                          key_limit: float, want_pred: bool,
                          target: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """:func:`shortest_paths` with a potential (A*, :func:`_guided`): ``dist[v]`` as there where
    ``dist[v] <= limit`` and ``dist[v] + potential[v] <= key_limit``, ``inf`` elsewhere. ``potential`` must
    be consistent (``potential[u] <= w(u, v) + potential[v]``), a lower bound on what any useful
    continuation from each state still costs; then each kept state's distance is exact. With a ``target``
    (>= 0) the search stops once the target's distance is final. A non-empty ``at_pos`` reads the weight of
    entry e as ``data[at_pos[e]]``."""
    args = (indptr, indices, data, at_pos, sources, start, limit, potential, key_limit, want_pred, target)
    if _guided_plain.small(args):  # plain Python, without the hint
        return _guided_plain(*args)
    return _pick_guided()(*args)


@kernel
def transpose(indptr, indices, n):  # pragma: no cover - compiled
    """The transpose of an n × n CSR pattern without its values: (indptr, indices, position), where
    ``position[k]`` is the entry of the original that entry k of the transpose mirrors (so the original's
    ``data[position]`` are the transpose's values). Rows come out with increasing columns. A counting
    sort: two passes over the entries, int32 throughout (the caller checks that the entries fit)."""
    m = indices.size
    tptr = np.zeros(n + 1, dtype=np.int32)
    for e in range(m):
        tptr[indices[e] + 1] += 1
    for v in range(n):
        tptr[v + 1] += tptr[v]
    fill = tptr[:n].copy()
    tind = np.empty(m, dtype=np.int32)
    tpos = np.empty(m, dtype=np.int32)
    for u in range(n):
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            k = fill[v]
            tind[k] = u
            tpos[k] = e
            fill[v] = k + 1
    return tptr, tind, tpos


@kernel
def induced_rows(indptr, indices, data, members, labels, position):  # pragma: no cover - compiled
    """The subgraph of a CSR graph induced by ``members`` (increasing), the states whose ``labels`` entry
    is that of ``members[0]``: (indptr, indices, data) with the columns renumbered by ``position`` (each
    member's index in ``members``). Two passes over the members' rows, count then fill; an increasing
    ``position`` keeps each row's columns increasing, as they are in the graph."""
    label = labels[members[0]]
    n = members.size
    ptr = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        u = members[i]
        c = 0
        for e in range(indptr[u], indptr[u + 1]):
            if labels[indices[e]] == label:
                c += 1
        ptr[i + 1] = ptr[i] + c
    out_indices = np.empty(ptr[n], dtype=np.int32)
    out_data = np.empty(ptr[n])
    for i in range(n):
        u = members[i]
        k = ptr[i]
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            if labels[v] == label:
                out_indices[k] = position[v]
                out_data[k] = data[e]
                k += 1
    return ptr, out_indices, out_data
