"""The product T × B of a roadmap and a Büchi automaton ([PPFM §4.3]; [spec §4]).

A product state is a pair (x, q) of a vertex x of T and a state q of the state-based Büchi automaton B;
its *global index* is ``x * Q + q``. There is an edge (x, q) → (y, q2) iff x → y is an edge of T and B may
move q → q2 reading J(y), the label of the *target* vertex (the automaton reads every visited vertex,
x0 included, [spec §4]). Its weight is the cost of x → y: the Euclidean length for the point robot, the
path length for a car-like robot, whose roadmap is directed ([spec §9]). The initial states are (x0, q)
for every q in δ(q_init, J(x0)). Only the part reachable from them is kept, renumbered ``0 … K−1``
(:attr:`ProductGraph.states` maps back). The renumbering follows the vertices along a space-filling curve
(Morton order of their coordinates, then q) when T's coordinates are known, and the global index
otherwise: roadmap vertices come in sampling order, which is random in space, and every graph pass of
the search (Dijkstra, strongly connected components, the transpose) then misses the cache on almost every
edge; in curve order a vertex's neighbours are mostly near it in memory, which made those passes 1.8–4.5×
faster at a million vertices. Costs, bounds and certificates do not depend on the order, and every result
is stated on global indices; the order only decides which of several equally cheap lassos is returned,
and what a search stopped by its budget has found by then.
The graph is written directly in canonical CSR form, without a sort: with x', y' the vertices' ranks in
that order, row (x, q) lists T's edges x → y in increasing y' and, for each, the moves q → q2 reading
J(y) in increasing q2, so its columns y' * Q + q2 increase; the reachable part keeps whole rows (the
reached set is closed under successors and the renumbering increases).

One product construction. :func:`product_arrays` is the array core (any directed edge list with per-edge
costs, a label per vertex, an automaton transition table); :func:`build_product` adapts a
:class:`~ltlplan.roadmap.transys.TransitionSystem` to it. Other abstractions that need T × B (a lattice of
cells, a guided sampler's coarse graph) call :func:`product_arrays` rather than building their own.

This module imports numpy; the product's construction loops are in :mod:`ltlplan.planning._kernels` (compiled
by numba for large products, plain Python for small ones: :mod:`ltlplan._jit`). The search over the
product is :mod:`ltlplan.planning.search`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ltlplan.patterns import PatternAutomaton
from ltlplan.ragged import sorted_rows
from ltlplan.sizing import check_memory

if TYPE_CHECKING:
    from ltlplan.automata import BuchiAutomaton, FiniteAutomaton
    from ltlplan.roadmap.transys import TransitionSystem


@dataclass(frozen=True, eq=False)
class ProductGraph:
    """The reachable part of the product T × B as a weighted sparse graph ([PPFM §4.3]; [spec §4]).

    Attributes
    ----------
    num_ts_states
        N, the number of vertices of T.
    num_automaton_states
        Q, the number of states of B.
    states
        (K,) int64: the global index ``x * Q + q`` of each kept (reachable) product state; the graph uses
        the local index ``0 … K−1`` into this array. Increasing when the product has no vertex order
        (``points`` None), else increasing in (rank of x in ``vertex_rank``, q).
    graph
        (K, K) CSR matrix; entry [u, v] is the Euclidean length of the T edge under u → v.
    initial
        Local indices of the initial product states (x0, q), q ∈ δ(q_init, J(x0)).
    accepting
        (K,) bool: the automaton state is accepting.
    points
        (N, n) coordinates of T's vertices, or None. The search only uses them to group nearby candidates.
    seconds
        Time spent building it.
    vertex_rank
        (N,) int64, the position of each vertex of T in the local order (module docstring), or None for
        the identity.
    automaton_components
        (Q,) int64, or None when not known: the strongly connected component of each automaton state in
        B's graph of moves on the letters of T (:func:`automaton_components`), −1 where that component
        has no cycle. A cycle of the product projects to a cycle of B, so the states of a cycle of the
        product all have their automaton states in one component ≥ 0; the search looks for the product's
        cycles among those states only.
    """

    num_ts_states: int
    num_automaton_states: int
    states: np.ndarray
    graph: sp.csr_matrix
    initial: np.ndarray
    accepting: np.ndarray
    points: np.ndarray | None = None
    seconds: float = 0.0
    vertex_rank: np.ndarray | None = None
    automaton_components: np.ndarray | None = None

    @property
    def num_states(self) -> int:
        """K, the number of reachable product states."""
        return int(self.states.shape[0])

    @property
    def num_edges(self) -> int:
        """Number of product edges among the reachable states."""
        return int(self.graph.nnz)

    @property
    def ts_states(self) -> np.ndarray:
        """(K,) vertex of T of each product state."""
        return self.states // self.num_automaton_states

    @property
    def automaton_states(self) -> np.ndarray:
        """(K,) automaton state of each product state."""
        return self.states % self.num_automaton_states

    def local_index(self, ts_state: np.ndarray | int, automaton_state: np.ndarray | int) -> np.ndarray:
        """Return the local index of the product state(s) (x, q), −1 where not reachable."""
        Q = self.num_automaton_states
        x, q = np.broadcast_arrays(np.asarray(ts_state, dtype=np.int64),
                                   np.asarray(automaton_state, dtype=np.int64))
        known = (x >= 0) & (x < self.num_ts_states) & (q >= 0) & (q < Q)
        x, q = np.where(known, x, 0), np.where(known, q, 0)
        glob = x * Q + q
        if self.num_states == 0:
            return np.full(np.shape(glob), -1, dtype=np.int64)
        # The local order is increasing in (rank of x, q).
        key = glob if self.vertex_rank is None else self.vertex_rank[x] * Q + q
        pos = np.minimum(np.searchsorted(self._order_keys, key), self.num_states - 1)
        return np.where(known & (self.states[pos] == glob), pos, -1)

    @cached_property
    def _order_keys(self) -> np.ndarray:
        """(K,) increasing: the sort key of each local state, (rank of x) * Q + q."""
        if self.vertex_rank is None:
            return self.states
        Q = self.num_automaton_states
        return self.vertex_rank[self.states // Q] * Q + self.states % Q


# Bytes per (vertex, automaton state) pair while the reachable part is explored: the reached mask, each
# state's row length, the queue and the local numbering (all N × Q long). Then per reachable state and per
# edge while the product is written and searched: the CSR arrays, their transpose, the search's distance,
# predecessor and component arrays (an order of magnitude, kept on the generous side).
_BYTES_PER_PAIR = 25
_BYTES_PER_STATE = 64
_BYTES_PER_EDGE = 40


def check_product_size(num_ts_states: int, num_automaton_states: int, states: int | None = None,
                       edges: int | None = None) -> None:
    """Refuse (:class:`~ltlplan.errors.JobTooLargeError`) a product that would not fit ([spec §10]).

    Before the reachable part is explored the check is on the N × Q pairs (every one has a mark and a
    number); with ``states`` and ``edges`` (the reachable part, counted before its edges are written) on
    those too. A visit of many goals in any order has a 2^n-state automaton (:mod:`ltlplan.patterns`), so
    this is where such a mission on a large roadmap is refused.

    Examples
    --------
    >>> check_product_size(1000, 4)                     # fits: returns None
    >>> check_product_size(100_000, 2**20)              # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ltlplan.errors.JobTooLargeError: samples: a product of 1e+05 roadmap vertices x 1.05e+06 automaton ...
    """
    pairs = float(num_ts_states) * float(num_automaton_states)
    needed = pairs * _BYTES_PER_PAIR
    what = f"a product of {float(num_ts_states):.3g} roadmap vertices x {float(num_automaton_states):.3g} " \
           "automaton states"
    if states is not None and edges is not None:
        needed += float(states) * _BYTES_PER_STATE + float(edges) * _BYTES_PER_EDGE
        what += f" ({float(states):.3g} reachable states, {float(edges):.3g} edges)"
    check_memory(what, needed, parameter="samples",
                 advice="lower samples, or use a formula with a smaller automaton (fewer goals in any order)")


def spatial_order(points: np.ndarray) -> np.ndarray:
    """Return the permutation that lists ``points`` along a Morton (Z-order) curve.

    Each coordinate is quantized to ``63 // n`` bits over the points' bounding box and the bits are
    interleaved; ties (points in one quantum) keep their order. Points close on the curve are close in
    space, so graphs renumbered in this order keep most edges between nearby indices.

    Examples
    --------
    >>> spatial_order(np.array([[0.9, 0.9], [0.1, 0.1], [0.9, 0.1], [0.1, 0.9]])).tolist()
    [1, 2, 3, 0]
    """
    xy = np.asarray(points, dtype=np.float64)
    n_points, dim = xy.shape
    if n_points == 0 or dim == 0:
        return np.arange(n_points)
    bits = 63 // dim
    lo = xy.min(axis=0)
    span = xy.max(axis=0) - lo
    scale = np.where(span > 0, (2.0**bits - 1) / np.where(span > 0, span, 1.0), 0.0)
    quanta = ((xy - lo) * scale).astype(np.uint64)
    code = np.zeros(n_points, dtype=np.uint64)
    for b in range(bits):
        for d in range(dim):
            code |= ((quanta[:, d] >> np.uint64(b)) & np.uint64(1)) << np.uint64(b * dim + d)
    return np.argsort(code, kind="stable")


def automaton_components(moves: np.ndarray, succ_count: np.ndarray) -> np.ndarray:
    """(Q,) int64: the strongly connected component of each automaton state in the graph of the moves
    ``moves[l, q, :succ_count[l, q]]`` (every letter l of the table), −1 where the component has no cycle
    (one state without a move to itself).

    Examples
    --------
    >>> moves = np.array([[[1], [2], [1]]])       # one letter: 0 → 1 → 2 → 1
    >>> c = automaton_components(moves, np.ones((1, 3), dtype=np.int64))
    >>> bool(c[0] == -1 and c[1] == c[2] >= 0)
    True
    """
    Q = succ_count.shape[1]
    letter, q, k = np.nonzero(np.arange(moves.shape[2])[None, None, :] < succ_count[:, :, None])
    q2 = moves[letter, q, k]
    graph = sp.csr_matrix((np.ones(q.size), (q, q2)), shape=(Q, Q))
    from scipy.sparse import csgraph

    count, labels = csgraph.connected_components(graph, directed=True, connection="strong")
    cyclic = np.bincount(labels, minlength=count) >= 2
    cyclic[labels[q[q == q2]]] = True
    return np.where(cyclic[labels], labels, -1).astype(np.int64)


def product_arrays(
    num_ts_states: int,
    edges: np.ndarray,
    edge_lengths: np.ndarray,
    label_index: np.ndarray,
    transitions: np.ndarray,
    automaton_initial: int,
    accepting: np.ndarray,
    points: np.ndarray | None = None,
    *,
    directed: bool = False,
) -> ProductGraph:
    """Build the reachable product from plain arrays ([PPFM §4.3]; [spec §4]).

    The general constructor of T × B: any graph on N vertices, undirected or directed, with a positive cost
    per edge, labelled by an index into the automaton's transition table.

    Parameters
    ----------
    num_ts_states
        N, the number of vertices of T; vertex 0 is x0.
    edges
        (E, 2) int: the edges of T; undirected (each walked both ways) unless ``directed``, when each row
        (u, v) is the one transition u → v.
    edge_lengths
        (E,) float: their costs (Euclidean lengths, path lengths, any positive weights).
    label_index
        (N,) int: the label set of each vertex, an index into the first axis of ``transitions``.
    transitions
        (L, Q, Q) bool: ``[l, q, q2]`` iff B may move q → q2 reading label set l; or, for a deterministic
        automaton, (L, Q) int: the one successor of q reading l, −1 for none (no Q × Q table, which a
        large automaton cannot afford: :class:`~ltlplan.patterns.PatternAutomaton`).
    automaton_initial
        q_init.
    accepting
        (Q,) bool: the accepting states of B.
    points
        Optional (N, n) vertex coordinates, kept for the search's grouping of candidates; the product's
        states are then numbered in the vertices' :func:`spatial_order`.
    directed
        Whether ``edges`` are ordered pairs.

    Returns
    -------
    ProductGraph

    Examples
    --------
    >>> table = np.ones((1, 1, 1), dtype=bool)               # one label, one accepting state, always
    >>> one_way = product_arrays(3, np.array([[0, 1], [1, 2], [2, 0]]), np.ones(3), np.zeros(3, int),
    ...                          table, 0, np.array([True]), directed=True)
    >>> one_way.num_edges, product_arrays(3, np.array([[0, 1], [1, 2], [2, 0]]), np.ones(3),
    ...                                   np.zeros(3, int), table, 0, np.array([True])).num_edges
    (3, 6)
    """
    start = time.perf_counter()
    transitions = np.asarray(transitions)
    deterministic = transitions.ndim == 2
    if not deterministic:
        transitions = transitions.astype(bool, copy=False)
    n_labels, Q = transitions.shape[:2]
    N = int(num_ts_states)
    check_product_size(N, Q)
    label_index = np.asarray(label_index, dtype=np.int64)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    lengths = np.asarray(edge_lengths, dtype=np.float64)
    index_type = np.int32 if N * Q < 2**31 - 1 else np.int64

    # From here on vertices are their ranks in the local order (module docstring); ``order`` maps back.
    order: np.ndarray | None = None
    vertex_rank: np.ndarray | None = None
    x0 = 0
    if points is not None and N > 1:
        order = spatial_order(np.asarray(points, dtype=np.float64).reshape(N, -1))
        vertex_rank = np.empty(N, dtype=np.int64)
        vertex_rank[order] = np.arange(N)
        label_index = label_index[order]
        x0 = int(vertex_rank[0])
    # The edges' end points as ranks, one array per end (freed once the adjacency is built).
    first, second = (edges[:, 0].copy(), edges[:, 1].copy()) if vertex_rank is None else \
        (vertex_rank[edges[:, 0]], vertex_rank[edges[:, 1]])
    del edges
    # The loops of :mod:`ltlplan.planning._kernels`, which also says why the rows come out sorted.
    from ltlplan.planning import _kernels

    # T's directed adjacency in CSR order, heads ascending.
    t_ptr, t_head, t_weight = sorted_rows(N, first, second, lengths, both_directions=not directed,
                                          index_dtype=index_type)
    del first, second
    # The automaton moves reading label l from q: moves[l, q, :succ_count[l, q]], ascending.
    if deterministic:
        successor = transitions.astype(np.int64, copy=False)
        succ_count = (successor >= 0).astype(np.int64)
        moves = np.maximum(successor, 0)[:, :, None]
    else:
        succ_count = transitions.sum(axis=2).astype(np.int64)
        width = int(succ_count.max()) if succ_count.size else 0
        moves = np.zeros((n_labels, Q, max(width, 1)), dtype=np.int64)
        l_idx, q_idx, q2_idx = np.nonzero(transitions)
        flat_count = succ_count.ravel()
        rank = np.arange(len(l_idx)) - (np.cumsum(flat_count) - flat_count)[l_idx * Q + q_idx]
        moves[l_idx, q_idx, rank] = q2_idx
    if N > 0:
        first_label = label_index[x0]
        enabled = moves[first_label, automaton_initial, :succ_count[first_label, automaton_initial]]
        initial_global = x0 * Q + enabled.astype(np.int64)
    else:
        initial_global = np.zeros(0, dtype=np.int64)

    # The reachable part, found and written without building the rest.
    # Both passes look at each (T edge, automaton move) pair of a reached state at most once: a bound on
    # their steps, which decides whether they run as Python or compiled (:mod:`ltlplan._jit`).
    work = float(t_head.size) * moves.shape[1] * moves.shape[2] + float(N) * Q
    reached, row_length = _kernels.reachable_states.run(work, t_ptr, t_head, label_index, moves, succ_count,
                                                        initial_global, Q)
    states = np.flatnonzero(reached).astype(np.int64)
    del reached
    indptr = np.zeros(len(states) + 1, dtype=np.int64)
    np.cumsum(row_length[states], out=indptr[1:])
    del row_length
    nnz = int(indptr[-1])
    check_product_size(N, Q, len(states), nnz)
    if nnz >= 2**31 - 1:
        index_type = np.int64  # scipy needs indptr and indices of one type
    local = np.full(N * Q, -1, dtype=index_type)
    local[states] = np.arange(len(states), dtype=index_type)
    indices = np.empty(nnz, dtype=index_type)
    data = np.empty(nnz)
    _kernels.product_rows.run(work, t_ptr, t_head, t_weight, label_index, moves, succ_count, states, local, Q,
                              indptr, indices, data)
    graph = sp.csr_matrix((data, indices, indptr.astype(index_type)), shape=(len(states), len(states)))
    del t_ptr, t_head, t_weight, indices, data
    initial = local[initial_global].astype(np.int64)
    if order is not None:
        states = order[states // Q] * Q + states % Q  # ranks back to T's own vertex numbers
    return ProductGraph(
        num_ts_states=N,
        num_automaton_states=Q,
        states=states,
        graph=graph,
        initial=initial,
        accepting=np.asarray(accepting, dtype=bool)[states % Q],
        points=points,
        seconds=time.perf_counter() - start,
        vertex_rank=vertex_rank,
        automaton_components=automaton_components(moves, succ_count),
    )


def build_product(ts: TransitionSystem,
                  automaton: BuchiAutomaton | FiniteAutomaton | PatternAutomaton) -> ProductGraph:
    """Return the reachable part of T × B ([PPFM §4.3]; [spec §4]).

    Parameters
    ----------
    ts
        The transition system (roadmap) T.
    automaton
        The state-based Büchi automaton B (:func:`ltlplan.automata.buchi_automaton`), or for a finite
        mission the automaton on finite words (:func:`ltlplan.automata.finite_automaton`, [spec §12]:
        ``accepting`` then means "may stop here"), or a mission pattern's automaton
        (:class:`~ltlplan.patterns.PatternAutomaton`, deterministic: read through its successor table);
        any object with ``transitions_for``, ``initial`` and ``accepting`` will do.

    Returns
    -------
    ProductGraph
        Product state index = ``x * Q + q`` (global), see :attr:`ProductGraph.states`.

    Examples
    --------
    >>> import numpy as np
    >>> from ltlplan.roadmap.transys import TransitionSystem
    >>> from ltlplan.automata import buchi_automaton
    >>> ts = TransitionSystem.from_arrays(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0, 1]]),
    ...                                   [{"a"}, {"b"}])
    >>> product = build_product(ts, buchi_automaton("G F b", ["a", "b"]))
    >>> product.num_states, product.num_edges
    (2, 2)
    """
    start = time.perf_counter()
    transitions = (automaton.successors_for(ts.label_sets) if isinstance(automaton, PatternAutomaton)
                   else automaton.transitions_for(ts.label_sets))
    product = product_arrays(ts.num_states, ts.edges, ts.edge_lengths, ts.label_index, transitions,
                             automaton.initial, automaton.accepting, points=ts.positions,
                             directed=ts.directed)
    return dataclasses.replace(product, seconds=time.perf_counter() - start)
