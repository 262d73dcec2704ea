"""The certified cheapest accepting lasso of the product T × B ([PPFM §4.3]; [spec §4]).

The report hands T and ¬φ to NuSMV and takes the counterexample as the plan ([PPFM §4.3]). Here the same
synthesis is done directly, with a guarantee the model checker does not give: the returned lasso is the
*cheapest* accepting lasso of the product (:mod:`ltlplan.planning.product`), its cost being the length
walked ([spec §4]).

A lasso of the product is a path from an initial state to a state e and a cycle of at least one edge from
e back to e through an accepting state p. For an accepting p,

    cost(p) = min over e of  d(s, e) + d(e, p) + d(p, e),

where d(s, ·) is the distance from the initial states and e = p means the shortest cycle through p (not
"the shortest path to p, then p's shortest cycle", which is not optimal, [spec §4]). The optimum is the
least cost(p) over the *candidates*: the accepting states in non-trivial strongly connected components
(only those lie on a cycle, and e ranges over p's component). Evaluating cost(p) exactly takes a forward
search from p and one back to p (below). The search evaluates as few candidates as it can, by branch and
bound over sets of candidates with proven lower bounds:

* ``cost(p) >= d(s, p)``: the prefix and the cycle's part from e to p form a path from s to p;
* ``cost(p) >= min_C d(s, ·)`` + the cheapest edge out of p + the cheapest edge into p;
* the *group bound*: for a set S of candidates, a shortest walk in a two-layer copy of p's component
  (two Dijkstra calls on the component, one per layer, :meth:`_Component.group_bound`) gives,
  for every p in S, ``R_S(p) = min over p' in S, e of  d(p', e) + d(s, e) + d(e, p)`` (a walk of at least
  one edge from p' to p, paying d(s, e) where it switches layer at e). Taking p' = p gives cost(p)'s own
  lasso, so ``R_S(p) <= cost(p)``. The smaller S, the tighter: S = {p} gives cost(p) itself.

Candidates sit in groups, processed least bound first: a group is bounded, then split in two by the
position of its candidates' vertices (nearby candidates have similar lassos, so their group bound is
tight), until it is small enough to evaluate exactly. A candidate whose bound reaches the best cost found
is dropped; the search ends when none is left, which proves the best cost optimal. Dijkstra calls are cut
with ``limit``: nothing at or beyond the best cost found can matter. ``docs/planning.md`` has the argument
in full.

Guided searches (A*). Those limits only cut a search at a radius around its sources, and on maps whose
candidates all cost nearly the same (a patrol's accepting states all sit in its last goal, their lassos
differ by millimetres) every bound and evaluation explored most of the product: 46 searches over 4.4
million states took 74 s on a generated 16-region map at m = 10⁶. Once a first lasso is known, each
component gets one more search, backwards from all of its candidates C: d(v, C), a lower bound on what a
walk from v still costs before it can end at any candidate of any group. It is a consistent potential, so
every later search of the component (both layers of a group bound, and an evaluation's forward search) is
A* with it and a key limit: a state v is expanded only if its distance plus d(v, C) can still stay below
the best cost, i.e. only states on nearly optimal lassos. The reverse search of an evaluation becomes a
search *to* p from every entry e the forward search reached, started at d(s, e) + d(p, e) and stopped when
p is settled. Pruning then follows the lassos, not the map's shape, and each search still returns the
same distances as plain Dijkstra (:meth:`_Component.potentials` has the argument); on that map the search
takes about a quarter of the time (74 s → 19 s), with the same certified cost.

Where cycles can be. Candidates lie in non-trivial strongly connected components, and a cycle of the
product projects to a cycle of the automaton: the components are computed only on the states whose
automaton state lies in a cyclic component of B that holds an accepting state (:func:`_cyclic_components`),
the last layer of a visit's product instead of all of it.

The prefix distances are computed only as far as the cost of a first lasso found on the way
(:func:`_prefix_distances`): nothing beyond it can be on a cheaper one.

Directed roadmaps. Nothing above uses the symmetry of T: the product is a directed graph even when T is
undirected (the automaton moves one way), every d(·, ·) is a directed distance, and each bound is a walk in
the product (``docs/car_like.md`` goes through the proof again for directed T). The only change for a
directed T is that :func:`~ltlplan.planning.product.product_arrays` takes its edges one way.

Finite missions ([spec §12]). With ``--finite`` the plan is a path that stops, not a lasso:
:func:`cheapest_path` is one Dijkstra search in the product with a finite-word automaton, from the initial
states to the nearest accepting state; its docstring gives the certificate.

Dijkstra's algorithm is a compiled loop (:mod:`ltlplan.planning._kernels`; plain Python on small graphs); the
rest is numpy and scipy (strongly connected components, the transpose).

This module is long because the lasso search, its bounds and its guided searches share one certificate:
splitting them would scatter the argument that the returned cost is the optimum.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from ltlplan.planning.product import ProductGraph
from ltlplan.ragged import csr_row_entries

_NO_PREDECESSOR = -9999  # no predecessor: a source or an unreached state (scipy.sparse.csgraph's marker)
# Groups of at most this many candidates are evaluated exactly, one by one, rather than bounded and
# split: a group bound costs as much as one evaluation (two Dijkstra searches).
_LEAF = 4


@dataclass(frozen=True, eq=False)
class Lasso:
    """Result of the lasso search ([PPFM §4.3]; [spec §4]).

    Attributes
    ----------
    found
        Whether the product has an accepting lasso at all. This is exact whatever the budget: existence is
        decided before the cost search starts.
    prefix, cycle
        Local product-state indices: ``prefix`` from an initial state up to (excluding) the cycle's entry
        ``cycle[0]``; ``cycle`` is walked forever, its last state leading back to ``cycle[0]``. Empty when
        not found.
    cost
        Total edge length walked once (prefix, the edge into ``cycle[0]``, the cycle and its closing edge);
        ``inf`` when not found.
    optimal
        Whether ``cost`` is proven minimal (always when the search ran to the end; also with
        ``found=False``, there being nothing cheaper).
    lower_bound
        A certified lower bound on the cost of every accepting lasso of the product: ``cost`` when
        optimal, otherwise the least bound among the candidates the budget left open (never above
        ``cost``); ``inf`` when not found.
    stats
        Counters (candidates, evaluated, group_bounds, dijkstra_calls, product sizes) and seconds.
    """

    found: bool
    prefix: np.ndarray
    cycle: np.ndarray
    cost: float
    optimal: bool
    lower_bound: float
    stats: dict = field(default_factory=dict)


def shortest_paths(graph: sp.csr_matrix, sources: np.ndarray | int, *, start: np.ndarray | None = None,
                   limit: float = np.inf, predecessors: bool = False, potential: np.ndarray | None = None,
                   key_limit: float = np.inf, target: int = -1,
                   weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Dijkstra from ``sources`` on a CSR graph of non-negative weights: (distance, predecessor) per state.

    The distance is from the nearest source, or with ``start`` (a distance per source) the least
    ``start[k] + d(sources[k], ·)``; it is ``inf`` where it exceeds ``limit``, which is inclusive, as in
    ``scipy.sparse.csgraph.dijkstra``. With a ``potential`` (consistent: ``potential[u] <= w(u, v) +
    potential[v]`` on every edge) the search is A*: it is also ``inf`` where distance + potential exceeds
    ``key_limit``, and exact elsewhere (:func:`ltlplan.planning._kernels.guided_shortest_paths`); with a
    ``target`` it stops once the target's distance is final (only that one is then certain). With
    ``weights``, ``graph.data`` holds positions into it instead of the weights themselves (the search's
    transposes, ``_Component.reverse``, which so take 8 bytes an edge instead of 12). The predecessor is
    the state before it on a shortest path, −9999 where a path starts and where unreached (an empty array
    unless ``predecessors``). The compiled kernel
    (:func:`ltlplan.planning._kernels.shortest_paths`) gives scipy's distances bit for bit in about half its
    time on large products; on ties the predecessor may name another, equally short, path.

    Examples
    --------
    >>> g = sp.csr_matrix(np.array([[0, 1.0, 4.0], [0, 0, 2.0], [0, 0, 0]]))
    >>> d, p = shortest_paths(g, 0, predecessors=True)
    >>> d.tolist(), p.tolist()
    ([0.0, 1.0, 3.0], [-9999, 0, 1])
    >>> shortest_paths(g, [1, 2], limit=1.0)[0].tolist()
    [inf, 0.0, 0.0]
    >>> shortest_paths(g, [0, 2], start=np.array([2.0, 0.5]))[0].tolist()
    [2.0, 3.0, 0.5]
    """
    from ltlplan.planning import _kernels

    sources = np.atleast_1d(np.asarray(sources, dtype=np.int64))
    start = np.zeros(len(sources)) if start is None else np.asarray(start, dtype=np.float64)
    if weights is not None or potential is not None:
        if weights is None:
            data, at_pos = np.asarray(graph.data, dtype=np.float64), np.zeros(0, dtype=np.int32)
        else:
            data, at_pos = weights, graph.data
        if potential is None:
            potential = np.zeros(graph.shape[0])
        return _kernels.guided_shortest_paths(graph.indptr, graph.indices, data, at_pos, sources, start,
                                              float(limit), potential, float(key_limit), bool(predecessors),
                                              int(target))
    return _kernels.shortest_paths(graph.indptr, graph.indices, np.asarray(graph.data, dtype=np.float64),
                                   sources, start, float(limit), bool(predecessors))


# What an evaluation that beats the best cost returns: (p, e, forward predecessors, the path e … p (None
# when e = p), the closing state u of e = p's cycle).
_Found = tuple[int, int, np.ndarray, list[int] | None, int]


class _Component:
    """One strongly connected component of the product that holds candidates, as its own graph.

    Candidates are addressed by their position in ``candidates``; ``lower`` holds their current lower
    bounds (at first those of :func:`_initial_bounds`) and ``done`` marks the ones evaluated exactly.
    """

    def __init__(self, product: ProductGraph, members: np.ndarray, candidates_local: np.ndarray,
                 distance: np.ndarray, scc: np.ndarray, position: np.ndarray, lower: np.ndarray,
                 graph: sp.csr_matrix | None = None) -> None:
        self.members = members
        if graph is not None:
            self.graph = graph  # its induced subgraph, already built (``_cyclic_components``)
        elif len(members) == product.num_states:
            self.graph = product.graph
        else:
            self.graph = _induced(product.graph, members, scc, position)
        # The transpose holds, for each of its entries, the position of the forward entry it mirrors
        # (int32), not a copy of the weight (float64): a third less memory, and every weight read from it
        # is the forward graph's own number.
        from ltlplan.planning import _kernels

        if self.graph.nnz >= 2**31 - 1:
            raise MemoryError(f"a product component of {self.graph.nnz:,} edges is beyond the search's "
                              "int32 transpose")
        n = self.graph.shape[0]
        tptr, tind, tpos = _kernels.transpose(self.graph.indptr, self.graph.indices, n)
        self.reverse = sp.csr_matrix((tpos, tind, tptr), shape=(n, n), copy=False)
        self.weights = np.asarray(self.graph.data, dtype=np.float64)
        self.distance = distance[members]
        self.candidates = np.searchsorted(members, candidates_local)
        self.done = np.zeros(len(self.candidates), dtype=bool)
        self.lower = np.array(lower, dtype=np.float64)  # the candidates' initial bounds (_initial_bounds)
        cand = self.candidates
        self.nearest = float(self.distance.min())  # min over the component of d(s, ·)
        self._potential: np.ndarray | None = None
        if product.points is not None:
            self.coords = np.asarray(product.points)[product.ts_states[members[cand]]]
        else:
            self.coords = self.distance[cand, None]

    def potentials(self, best: float) -> np.ndarray | None:
        """The A* potential of the searches below, computed once per component (None while best is inf):
        (1 − 10⁻⁶) d(v, C), C all the component's candidates, ``inf`` where d(v, C) exceeds the best cost
        at the time.

        Every group and candidate lies in C, so d(v, C) <= d(v, p) for every p searched later: a lower
        bound on what a walk from v still costs before it can end at a candidate. A distance to a set is
        consistent (d(u, C) <= w(u, v) + d(v, C)); the factor 1 − 10⁻⁶ keeps it so by a margin far above
        rounding, so states leave the heap at their final distance, the same sums as plain Dijkstra's.
        Beyond the best cost at the time nothing is useful: an infinite potential prunes such a state and
        (consistency) everything reached only through it.
        """
        if self._potential is None:
            if not np.isfinite(best):
                return None
            to_cand = shortest_paths(self.reverse, self.candidates, limit=best * (1.0 + 1e-9),
                                     weights=self.weights)[0]
            to_cand *= 1.0 - 1e-6
            self._potential = to_cand
        return self._potential

    def open(self, positions: np.ndarray, best: float) -> np.ndarray:
        """The positions among ``positions`` still worth examining: not evaluated, bound below best."""
        return positions[~self.done[positions] & (self.lower[positions] < best)]

    def split(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Halve a group at the median of its candidates' coordinates along their widest axis."""
        xy = self.coords[positions]
        axis = int(np.argmax(np.ptp(xy, axis=0)))
        order = np.argsort(xy[:, axis], kind="stable")
        half = len(order) // 2
        return positions[order[:half]], positions[order[half:]]

    def group_bound(self, positions: np.ndarray, best: float) -> None:
        """Raise the bounds of a group S to R_S(p) (module docstring) with two Dijkstra calls on C.

        R_S(p) is a shortest walk in two copies of the component, layer 0 (before paying the prefix) and
        layer 1, joined at every state v by a switch of weight d(s, v); it starts at some p' in S in layer 0
        with at least one edge and ends at (p, 1). Rather than building that 2C-state graph it is solved
        layer by layer: D0 = the distance from S (zero at S itself), then D1 = the distance from a source
        that enters every v at D0(v) + d(s, v). A walk whose layer-1 part is not empty ends with an edge
        u -> p: D1(u) + w(u, p); one whose layer-1 part is empty switches at p after at least one edge:
        min over u -> p of D0(u) + w(u, p), plus d(s, p). R_S(p) is the smaller of the two.
        """
        C = len(self.members)
        g = self.graph
        sources = self.candidates[positions]
        # Beyond ``best`` only "R_S(p) >= best" is needed, which is all the pruning uses. So D0 beyond
        # best − min over S of d(s, ·) is not needed either: a walk that leaves layer 0 at v and ends at p
        # costs D0(v) + d(s, v) + d(v, p) >= D0(v) + d(s, p) (triangle inequality), and a walk with an
        # empty layer-1 part costs at least d(s, p) + D0 of its last layer-0 state. (The relative slack
        # covers the rounding of those sums; it only searches a little further.)
        reach = float(self.distance[sources].min())
        d0_limit = min(best, max(best - reach, 0.0) + 1e-9 * best) if np.isfinite(reach) else best
        # A* (``potentials``): a walk through v still needs d(v, S) >= d(v, C) to end at some p in S, so a
        # state whose distance plus that reaches best (less min d(s, ·) in layer 0, where d(s, ·) is still
        # to pay) cannot lower a bound below best.
        pot = self.potentials(best)
        slack = 1e-9 * best
        if pot is None:
            d0 = shortest_paths(g, sources, limit=d0_limit)[0]
        else:
            d0 = shortest_paths(g, sources, limit=d0_limit, potential=pot,
                                key_limit=best - self.nearest + slack)[0]
        enter = d0 + self.distance
        cols = np.flatnonzero(enter < best)
        # Layer 1 entered at every v at D0(v) + d(s, v): a search that starts each v at that distance.
        if pot is None:
            d1 = shortest_paths(g, cols, start=enter[cols], limit=best)[0]
        else:
            d1 = shortest_paths(g, cols, start=enter[cols], limit=best, potential=pot,
                                key_limit=best + slack)[0]
        owner, pos = csr_row_entries(self.reverse, sources)
        tails, weights = self.reverse.indices[pos], self.weights[self.reverse.data[pos]]
        last = np.minimum(d1[tails] + weights, self.distance[owner] + (d0[tails] + weights))
        bound = np.full(C, np.inf)
        np.minimum.at(bound, owner, last)
        bound = np.minimum(bound[sources], best)
        self.lower[positions] = np.maximum(self.lower[positions], bound)

    def evaluate(self, position: int, best: float) -> tuple[float, _Found | None]:
        """Evaluate cost(p) exactly for the candidate at ``position`` (one forward search, then one to p).

        Only lassos cheaper than ``best`` matter, which bounds both searches: d(p, e) < best − d(s, p)
        (since d(s, e) + d(e, p) >= d(s, p)); then, with O(p) the cost of e = p's lasso (known from the
        forward search), only entries e with d(s, e) + d(p, e) + d(e, p) < min(best, O(p)) matter. Once
        the component's potential is known (:meth:`potentials`, after the first evaluation) the forward
        search is A* with it, and the second one is a single search *to* p: from every entry e ≠ p that the
        forward search reached, started at d(s, e) + d(p, e), A* towards p with the same potential, stopped
        when p's distance is final — min over e of that lasso's cost in one search that explores only
        states on nearly optimal lassos. (The first evaluation computes the potential with O(p) as the
        bound; only when even O(p) is infinite does a reverse Dijkstra from p give d(·, p) instead.)
        So a cost below ``best`` is exact. Returns the cost found and, if it is below ``best``, (p, e,
        forward predecessors, the path e … p or None when e = p, closing state u of e = p's cycle).
        """
        p = int(self.candidates[position])
        ds = self.distance
        # A useful e has d(p, e) + d(e, p) + d(s, e) < best, d(e, p) >= d(e, C) and d(s, e) >= min d(s, ·).
        pot = self.potentials(best)
        slack = 1e-9 * best if np.isfinite(best) else 0.0
        if pot is None:
            forward, fwd_pred = shortest_paths(self.graph, p, limit=best - ds[p], predecessors=True)
        else:
            forward, fwd_pred = shortest_paths(self.graph, p, limit=best - ds[p], predecessors=True,
                                               potential=pot, key_limit=best - self.nearest + slack)
        # e = p: the shortest cycle through p, closed by an edge u → p.
        lo, hi = self.reverse.indptr[p], self.reverse.indptr[p + 1]
        around = forward[self.reverse.indices[lo:hi]] + self.weights[self.reverse.data[lo:hi]]
        j = int(np.argmin(around))
        closing = int(self.reverse.indices[lo + j])
        own = float(ds[p] + around[j])
        through = forward + ds
        # e = p's lasso is one candidate answer, so no other entry e matters unless it is cheaper still.
        bound = min(own, best)
        if pot is None:
            pot = self.potentials(bound)  # the first evaluation: its own lasso is the first finite bound
        to_p: list[int] | None = None
        if pot is None:
            limit_r = bound - float(through.min())
            backward, rev_pred = shortest_paths(self.reverse, p, limit=max(limit_r, 0.0), predecessors=True,
                                                weights=self.weights)                            # d(·, p)
            total = through + backward
            total[p] = own
            entry = int(np.argmin(total))
            cost = float(total[entry])
            if entry != p:
                to_p = _walk_back(rev_pred, entry)[::-1]                  # e … p (rev_pred points to p)
        else:
            entries = np.flatnonzero(through < bound)
            entries = entries[entries != p]
            cost, entry = own, p
            if len(entries):
                dist, pred = shortest_paths(self.graph, entries, start=through[entries], limit=bound,
                                            predecessors=True, potential=pot, key_limit=bound + slack,
                                            target=p)
                if dist[p] < own:
                    to_p = _walk_back(pred, p)                            # e … p
                    entry = to_p[0]
                    # The cost summed as a search from p backwards sums it (the reverse Dijkstra's order).
                    ptr, cols = self.graph.indptr, self.graph.indices
                    back = 0.0
                    for a, b in zip(to_p[-2::-1], to_p[:0:-1], strict=True):
                        k = ptr[a] + int(np.searchsorted(cols[ptr[a]:ptr[a + 1]], b))
                        back = back + float(self.weights[k])
                    cost = float(through[entry] + back)
        self.done[position] = True
        # Where the limits cut the search off, only cost(p) >= best is known.
        self.lower[position] = max(self.lower[position], min(cost, best))
        if not cost < best:
            return cost, None
        return cost, (p, entry, fwd_pred, to_p, closing)


def _rows_work(graph: sp.csr_matrix, rows: np.ndarray) -> float:
    """The steps of a loop over the entries of ``rows`` (their entries, plus one per row), for
    :mod:`ltlplan._jit`'s choice between the Python and the compiled loop."""
    return float(graph.indptr[rows + 1].sum() - graph.indptr[rows].sum()) + len(rows)


def _induced(graph: sp.csr_matrix, members: np.ndarray, labels: np.ndarray,
             position: np.ndarray) -> sp.csr_matrix:
    """The subgraph induced by ``members``, all the states whose entry of ``labels`` is that of
    ``members[0]``, renumbered by ``position`` (each member's index in ``members``).

    The members' rows, keeping the edges that stay among them (a compiled loop): linear in the members'
    edges, so many small components cost no more than one big one (no pass over the whole product per
    component). ``members`` is increasing and ``position`` increases along it, so the rows keep their
    columns increasing.
    """
    from ltlplan.planning import _kernels

    n = len(members)
    indptr, indices, data = _kernels.induced_rows.run(_rows_work(graph, members), graph.indptr, graph.indices,
                                                      graph.data, members, labels, position)
    if len(indices) >= 2**31 - 1:
        raise MemoryError(f"a product component of {len(indices):,} edges is beyond the search's int32 "
                          "indices")
    sub = sp.csr_matrix((data, indices, indptr.astype(np.int32)), shape=(n, n), copy=False)
    sub.has_sorted_indices = True
    return sub


def _cyclic_components(product: ProductGraph) -> tuple[np.ndarray, sp.csr_matrix | None]:
    """(K,) int64: the strongly connected component of each product state that may hold a candidate, −1
    for every other state; and the subgraph induced by the states searched when not all of them were
    (None otherwise), which is also the graph of a component that is all of them.

    A cycle of the product projects to a cycle of the automaton, so a component with a cycle has all its
    automaton states in one cyclic component of B (:attr:`ProductGraph.automaton_components`), and holds
    a candidate only if that component of B has an accepting state. The strongly connected components are
    computed on the subgraph those states induce, which has every cycle through them, hence the same
    components: for the report's visits and sequences, whose accepting state closes the automaton, that
    is the last layer of the product (an eighth of it for three goals) instead of all of it.
    """
    K = product.num_states
    b = product.automaton_components
    q = product.automaton_states
    if b is None:
        keep = np.ones(K, dtype=bool)
    else:
        useful = np.zeros(len(b) + 1, dtype=bool)              # the last slot: automaton component −1
        useful[b[q[product.accepting]]] = True
        useful[-1] = False
        keep = useful[b[q]]
    if keep.all():
        labels = csgraph.connected_components(product.graph, directed=True, connection="strong")[1]
        return labels.astype(np.int64), None
    labels = np.full(K, -1, dtype=np.int64)
    members = np.flatnonzero(keep)
    if len(members) == 0:
        return labels, None
    position = np.cumsum(keep) - 1
    sub = _induced(product.graph, members, keep, position)
    labels[members] = csgraph.connected_components(sub, directed=True, connection="strong")[1]
    return labels, sub


def _prefix_distances(product: ProductGraph, candidates: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """d(s, ·) and its predecessors from the initial states, cut beyond the cost U of a lasso found on the
    way (``inf`` there), and U (``inf`` when nothing was cut).

    The search stops at the first candidate p it settles, at d(s, p) = min over candidates of d(s, ·); a
    search from p's successors back to p gives its shortest cycle, so d(s, p) plus that cycle is the
    cost U of a lasso. No lasso that uses a state e with d(s, e) > U as its prefix's end can cost less
    than U, so beyond U the distances are not needed: the search goes on only within U (the same
    distances up to U as one search, and predecessors on shortest paths). The cycle search is itself cut at a
    tenth of d(s, p): U is worth having only when the cycle is short against the prefix, as for a visit
    or a sequence, whose accepting state closes the automaton and is kept by a step back and forth; a
    patrol's cycle is a whole round, and its distances are then all computed, as without this step.

    Why the search stays exact (docs/planning.md, "A generated family of maps"): the optimum is at most U;
    a candidate whose lasso costs less than U has all of its prefix within U, so it is evaluated exactly;
    a candidate whose evaluation missed entries beyond U costs at least U, so whatever bound it gets it
    cannot be mistaken for a lasso cheaper than the optimum.
    """
    from ltlplan.planning import _kernels

    graph = product.graph
    data = np.asarray(graph.data, dtype=np.float64)
    search = _kernels.SearchInProgress(graph.indptr, graph.indices, data, product.initial,
                                       np.zeros(len(product.initial)), True)
    stop = np.zeros(product.num_states, dtype=np.bool_)
    stop[candidates] = True
    p = search.until(stop)
    reach = np.inf
    if p >= 0:
        prefix = float(search.dist[p])
        lo, hi = graph.indptr[p], graph.indptr[p + 1]
        cycle = shortest_paths(graph, graph.indices[lo:hi], start=data[lo:hi], limit=0.1 * prefix,
                               potential=np.zeros(product.num_states), target=p)[0][p]
        if np.isfinite(cycle):
            reach = prefix + float(cycle)
    distance, predecessors = search.finish(reach)
    return distance, predecessors, reach


def _initial_bounds(product: ProductGraph, distance: np.ndarray, scc: np.ndarray, by_component: np.ndarray,
                    starts: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """Each candidate's initial lower bound: max(d(start, p), min over p's component of d(start, ·) + the
    cheapest edge out of p + the cheapest edge into p), edges counted inside p's component only.

    Every state of a non-trivial component has edges in and out inside it, and a cycle has at least two
    edges (T has no self-loops), so both cheapest edges exist and the sum bounds every lasso through p.
    ``by_component`` lists the states of the candidates' components grouped by component, component c
    at ``starts[c]:starts[c + 1]``; an edge inside a component leaves one of them, so only their rows
    are read.
    """
    from ltlplan.planning import _kernels

    graph = product.graph
    # The components listed (non-empty ranges) tile by_component in order, so one reduceat covers them.
    listed = np.flatnonzero(starts[1:] > starts[:-1])
    comp_min = np.full(len(starts) - 1, np.inf)
    comp_min[listed] = np.minimum.reduceat(distance[by_component], starts[listed])
    slot = np.full(graph.shape[0], -1, dtype=np.int64)
    slot[candidates] = np.arange(len(candidates))
    out_min, in_min = _kernels.cheapest_edges_inside.run(_rows_work(graph, by_component), graph.indptr,
                                                         graph.indices, graph.data, scc, slot, by_component)
    return np.maximum(distance[candidates], comp_min[scc[candidates]] + out_min + in_min)


def _walk_back(predecessors: np.ndarray, target: int) -> list[int]:
    """Return the tree path ending at ``target``, from the root of its shortest-path tree."""
    path = [int(target)]
    while (v := int(predecessors[path[-1]])) != _NO_PREDECESSOR:
        path.append(v)
    path.reverse()
    return path


def cheapest_lasso(product: ProductGraph, *, search_budget: float | None = None) -> Lasso:
    """Return the minimum-cost accepting lasso of the product ([PPFM §4.3]; [spec §4]).

    Parameters
    ----------
    product
        The product (:func:`build_product`).
    search_budget
        Seconds allowed for the search (None: no limit). The first candidate is always evaluated, so a
        lasso is returned whenever one exists; when the budget runs out before the optimum is proven, the
        result has ``optimal=False`` and a certified ``lower_bound``.

    Returns
    -------
    Lasso
        In local product indices; see :class:`Lasso`.

    Examples
    --------
    >>> import numpy as np
    >>> from ltlplan.planning.product import product_arrays
    >>> # T: 0 - 1 - 2 on a line, labels a, a, b; B of "G F b": reading b to 1 (accepting), else to 0.
    >>> table = np.zeros((2, 2, 2), dtype=bool)
    >>> table[0, :, 0] = True   # reading {a}: to 0
    >>> table[1, :, 1] = True   # reading {b}: to 1
    >>> product = product_arrays(3, np.array([[0, 1], [1, 2]]), np.array([1.0, 1.0]), np.array([0, 0, 1]),
    ...                          table, 0, np.array([False, True]))
    >>> lasso = cheapest_lasso(product)
    >>> lasso.cost, product.ts_states[lasso.prefix].tolist(), product.ts_states[lasso.cycle].tolist()
    (3.0, [0], [1, 2])
    """
    start = time.perf_counter()
    stats: dict[str, float] = {
        "candidates": 0, "evaluated": 0, "group_bounds": 0, "dijkstra_calls": 0, "components": 0,
        "product_states": product.num_states, "product_edges": product.num_edges}
    empty = np.zeros(0, dtype=np.int64)

    def finish(**kw) -> Lasso:
        stats["seconds"] = time.perf_counter() - start
        return Lasso(stats=stats, **kw)

    if product.num_states == 0 or len(product.initial) == 0:
        return finish(found=False, prefix=empty, cycle=empty, cost=np.inf, optimal=True, lower_bound=np.inf)
    scc, searched = _cyclic_components(product)
    # No self-loops in T, so a component of one state has no cycle.
    candidates = np.flatnonzero(product.accepting & (scc >= 0))
    size = np.bincount(scc[scc >= 0]) if len(candidates) else np.zeros(0, dtype=np.int64)
    candidates = candidates[size[scc[candidates]] >= 2]
    stats.update(candidates=len(candidates), dijkstra_calls=1)
    if len(candidates) == 0:
        return finish(found=False, prefix=empty, cycle=empty, cost=np.inf, optimal=True, lower_bound=np.inf)
    distance, predecessors, reach = _prefix_distances(product, candidates)
    if np.isfinite(reach):
        stats["prefix_limit"] = reach  # d(s, ·) computed up to the cost of the lasso found on the way
    # Group the states of the candidates' components by component once (a per-component scan would be
    # quadratic): component c is by_component[starts[c]:starts[c + 1]].
    holds = np.zeros(len(size), dtype=bool)
    holds[scc[candidates]] = True
    inside = np.flatnonzero(scc >= 0)
    inside = inside[holds[scc[inside]]]
    by_component = inside[np.argsort(scc[inside], kind="stable")]
    starts = np.searchsorted(scc[by_component], np.arange(len(size) + 1))
    position = np.full(len(scc), -1, dtype=np.int64)
    position[by_component] = np.arange(len(by_component)) - starts[scc[by_component]]
    cand_order = candidates[np.argsort(scc[candidates], kind="stable")]
    cand_comp = scc[cand_order]
    comp_ids, cand_starts = np.unique(cand_comp, return_index=True)
    cand_bounds = np.append(cand_starts, len(cand_order))
    comp_of = np.searchsorted(comp_ids, cand_comp)  # component number of each candidate in cand_order
    lower0 = _initial_bounds(product, distance, scc, by_component, starts, cand_order)
    built: dict[int, _Component] = {}

    def component(k: int) -> _Component:
        # Components are built when the search first needs them: with thousands of small accepting
        # components, most are pruned by their initial bound and never built.
        if k not in built:
            c = comp_ids[k]
            members = by_component[starts[c]:starts[c + 1]]
            # A component that is every searched state (the last layer of a visit) has that graph already.
            graph = searched if searched is not None and searched.shape[0] == len(members) else None
            built[k] = _Component(product, members, cand_order[cand_bounds[k]:cand_bounds[k + 1]], distance,
                                  scc, position, lower0[cand_bounds[k]:cand_bounds[k + 1]], graph)
        return built[k]

    stats["components"] = len(comp_ids)

    # The candidate of least bound first (ties: component, then state), to have a best cost to prune with.
    f = int(np.lexsort((cand_order, comp_of, lower0))[0])
    k0 = int(comp_of[f])
    best, found = component(k0).evaluate(f - int(cand_bounds[k0]), np.inf)
    assert found is not None  # the first evaluation has no bound to beat: it always returns its lasso
    best_at = (k0, *found)
    stats.update(evaluated=1, dijkstra_calls=3)

    # Branch and bound over groups of candidates: (least open bound, tie-break, component, positions,
    # whether the group bound is already applied).
    comp_lower = np.minimum.reduceat(lower0, cand_bounds[:-1])
    queue = [(float(comp_lower[k]), k, k, np.arange(cand_bounds[k + 1] - cand_bounds[k]), False)
             for k in range(len(comp_ids))]
    heapq.heapify(queue)
    serial = len(queue)
    while queue:
        key, _, ci, positions, bounded = heapq.heappop(queue)
        if key >= best:
            # The heap holds lower bounds: nothing left can beat the best lasso. (Put back under a fresh
            # serial: equal keys must never fall through to comparing the position arrays.)
            serial += 1
            heapq.heappush(queue, (key, serial, ci, positions, bounded))
            break
        comp = component(ci)
        positions = comp.open(positions, best)
        if len(positions) == 0:
            continue
        if search_budget is not None and time.perf_counter() - start >= search_budget:
            serial += 1
            heapq.heappush(queue, (float(comp.lower[positions].min()), serial, ci, positions, bounded))
            break
        if len(positions) <= _LEAF:
            # One candidate at a time, least bound first: each evaluation is two near-full Dijkstra
            # searches per candidate, and a cheaper lasso found by the first often prunes the rest.
            first = int(np.argmin(comp.lower[positions]))
            cost, found = comp.evaluate(int(positions[first]), best)
            stats["evaluated"] += 1
            stats["dijkstra_calls"] += 2
            if found is not None:
                best, best_at = cost, (ci, *found)
            rest = np.delete(positions, first)
            if len(rest):
                serial += 1
                heapq.heappush(queue, (float(comp.lower[rest].min()), serial, ci, rest, bounded))
            continue
        if bounded:
            parts = comp.split(positions)
        else:
            comp.group_bound(positions, best)
            stats["group_bounds"] += 1
            stats["dijkstra_calls"] += 1
            parts = (comp.open(positions, best), np.zeros(0, dtype=positions.dtype))
        for part in parts:
            if len(part):
                serial += 1
                heapq.heappush(queue, (float(comp.lower[part].min()), serial, ci, part, not bounded))
    open_lists = [component(ci).lower[component(ci).open(pos, best)] for key, _, ci, pos, _ in queue
                  if key < best]
    open_bounds = np.concatenate(open_lists) if open_lists else np.zeros(0)
    optimal = len(open_bounds) == 0
    # ``reach`` is the cost of a lasso (_prefix_distances): the optimum is at most it, and every bound
    # below it is valid, so the least of them all is a lower bound even where distances were cut at it.
    lower_bound = best if optimal else float(min(best, open_bounds.min(), reach))

    ci, p, e, fwd_pred, to_p, closing = best_at
    members = component(ci).members
    prefix = _walk_back(predecessors, int(members[e]))[:-1]
    if to_p is None:
        cycle = _walk_back(fwd_pred, closing)                 # p … u; the edge u → p closes it
    else:
        from_p = _walk_back(fwd_pred, e)                      # p … e
        cycle = to_p[:-1] + from_p[:-1]
    return finish(found=True, prefix=np.asarray(prefix, dtype=np.int64),
                  cycle=members[np.asarray(cycle, dtype=np.int64)], cost=best, optimal=optimal,
                  lower_bound=lower_bound)


def cheapest_path(product: ProductGraph, *, search_budget: float | None = None) -> Lasso:
    """Return the cheapest finite path of the product to an accepting state ([spec §12], LTLf).

    For a product with a finite-word automaton (:func:`ltlplan.automata.finite_automaton`), whose
    accepting states mean "the word read so far satisfies the formula, the robot may stop here".

    Certificate. A path x0 … xk of T satisfies the LTLf formula iff the automaton has a run on its word
    J(x0) … J(xk) that ends in an accepting state ([spec §4]'s reading convention: x0's label is the first
    letter), i.e. iff the product has a path from an initial state (x0, q), q ∈ δ(q_init, J(x0)), to some
    accepting (xk, q'), of the same cost (each product edge costs its T edge). So the optimum is
    ``min over accepting a of d(s, a)``, the distance from the initial states. One Dijkstra search from
    all initial states at once computes d(s, ·) exactly (the costs are non-negative), and the returned
    path is a shortest-path-tree path to an accepting state of least distance: no accepting path of the
    product, hence no satisfying path of T, is cheaper. A nondeterministic automaton is fine here (the
    product contains every run, and one accepting run suffices); the MDP is where determinism is needed.
    Nothing is approximated, so the result is always ``optimal`` and no budget applies.

    Parameters
    ----------
    product
        The product with a finite-word automaton (:func:`~ltlplan.planning.product.build_product`).
    search_budget
        Ignored (one Dijkstra search needs no budget); accepted so that callers can pass the same options
        to this search and to :func:`cheapest_lasso`.

    Returns
    -------
    Lasso
        With ``cycle`` empty and ``prefix`` the *whole* path, from an initial state to (including) the
        accepting state it stops in; a single state (cost 0) when an initial state is accepting.

    Examples
    --------
    >>> from ltlplan.planning.product import product_arrays
    >>> # T: 0 - 1 - 2 on a line, labels a, a, b; the finite automaton of "F b": reading b to 1 (accepting).
    >>> table = np.zeros((2, 2, 2), dtype=bool)
    >>> table[0, 0, 0] = table[1, 0, 1] = table[:, 1, 1] = True
    >>> product = product_arrays(3, np.array([[0, 1], [1, 2]]), np.array([1.0, 1.0]), np.array([0, 0, 1]),
    ...                          table, 0, np.array([False, True]))
    >>> path = cheapest_path(product)
    >>> path.cost, product.ts_states[path.prefix].tolist(), path.cycle.tolist()
    (2.0, [0, 1, 2], [])
    """
    start = time.perf_counter()
    stats: dict[str, float] = {"dijkstra_calls": 0, "product_states": product.num_states,
                               "product_edges": product.num_edges}
    empty = np.zeros(0, dtype=np.int64)
    if product.num_states == 0 or len(product.initial) == 0:
        stats["seconds"] = time.perf_counter() - start
        return Lasso(found=False, prefix=empty, cycle=empty, cost=np.inf, optimal=True, lower_bound=np.inf,
                     stats=stats)
    distance, predecessors = shortest_paths(product.graph, product.initial, predecessors=True)
    stats["dijkstra_calls"] = 1
    goal = np.where(product.accepting, distance, np.inf)
    # Least distance; ties go to the lowest local index, so the same product gives the same path.
    end = int(np.argmin(goal))
    stats["seconds"] = time.perf_counter() - start
    if not np.isfinite(goal[end]):
        return Lasso(found=False, prefix=empty, cycle=empty, cost=np.inf, optimal=True, lower_bound=np.inf,
                     stats=stats)
    cost = float(goal[end])
    return Lasso(found=True, prefix=np.asarray(_walk_back(predecessors, end), dtype=np.int64), cycle=empty,
                 cost=cost, optimal=True, lower_bound=cost, stats=stats)
