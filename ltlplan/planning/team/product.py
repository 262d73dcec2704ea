"""The joint product T1 × … × Tk × B of a team, explored layer by layer ([spec §11]).

Joint transition system. A joint vertex is a tuple (v1, …, vk) of one vertex of each robot's roadmap; its
index is the mixed-radix number Σ vi·Mi with M1 = 1 and Mi+1 = Mi·Ni. A joint step moves every robot along
one edge of its own roadmap or lets it stay (a stay costs 0). The step in which *no* robot moves is left
out: it is a self-loop, which T never has ([spec §3]), so a team of one is exactly the single robot's T, and
every joint step has a positive cost (a moving robot's edge is longer than 0), which the shortest-path
searches need. Leaving it out loses no plan: a lasso that uses an all-stay step reads the same letter
twice in a row there; removing the step gives a lasso of the same cost whose word differs only by that
repeated letter. (Formulas with X can tell the two apart, so, as for one robot, a plan is a walk of
steps that move.) A joint step is kept only if the robots stay at least ``separation`` apart throughout
it (:mod:`ltlplan.planning.team.separation`); joint vertices are checked as the steps' end points.

Letters. The letter of a joint vertex is {NAME.l : l ∈ J_i(vi)} for every robot i, plus every plain label l
held by some robot: "some robot is in l". The automaton only ever reads letters through a table built once
for every combination of the robots' label sets (at most Π|L_i| combinations).

Product. A product state is (joint vertex x, automaton state q), globally numbered x·Q + q; (x, q) → (y, q2)
is an edge when x → y is a joint step and B may move q → q2 reading the letter of y, exactly as for one
robot ([spec §4]). The initial states are (x0, q) for q ∈ δ(q_init, J(x0)). Only the reachable part is
built. For point robots, two compiled passes (:mod:`ltlplan.planning.team._kernels`), as for one robot:
a breadth-first search marks the reachable states and counts each one's edges, then every row is written
straight into CSR arrays, its columns already increasing. Cars, whose separation is sampled along their
curves, are explored one whole layer (the states first reached in the previous layer) at a time by array
code (:func:`_expand`) — per-robot options by CSR offsets, their Cartesian product by mixed-radix counting,
the automaton's moves by a table look-up — and a test checks that both constructions give the same
matrix for point robots. Either way every reached state is expanded exactly once (a dense bitmap marks
reached states), so the edge set is complete: the result is the same reachable product that a
single-robot planner would build on the joint transition system, handed to the one certified search
(:func:`ltlplan.planning.search.cheapest_lasso`) as a :class:`~ltlplan.planning.product.ProductGraph`.

Size. Before any of this, :func:`check_joint_size` estimates the product (the joint vertices each robot can
reach, with a letter the automaton can read, times the robots' mean branching) and refuses, with the
estimate, a job that does not fit in memory ([spec §10]); while exploring, the edges found so far are
checked the same way after every chunk (by the compiled passes, once its edges are counted and before
they are written), so that a product larger than its estimate is refused too, before it exhausts the
memory.

The module is a little over 500 lines because the joint transition system, its letters, the size checks
and both expansions (arrays and compiled) are one construction that must agree on every edge.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ltlplan.planning.product import ProductGraph, automaton_components
from ltlplan.planning.team.separation import resample, sample_count, segment_pair_min_sq
from ltlplan.sizing import check_memory

if TYPE_CHECKING:
    from ltlplan.automata import BuchiAutomaton, FiniteAutomaton
    from ltlplan.patterns import PatternAutomaton
    from ltlplan.roadmap.transys import TransitionSystem

# Rows of successor candidates generated at once (bounds the temporaries of one chunk of a layer).
_CHUNK_ROWS = 1 << 20
# Bytes per product edge while building it and searching it. The layered array code (cars) keeps source,
# target and two weights per edge, then the CSR copy, its transpose and the search's per-edge arrays
# (measured order of magnitude, kept generous); the compiled passes of point robots keep the CSR arrays
# alone (12 bytes) before the search: 2 robots × 300 samples, 15.4 million edges, peaked at 580 MB in all,
# about 25 bytes per edge above the libraries, against 1.2 GB for the layered construction.
_BYTES_PER_EDGE = {"layered": 112, "points": 40}
ADVICE = ("the scalable mode (--team-mode auto or scalable) plans such teams, not certified; or lower "
          "samples or radius, or plan for fewer robots")
# Letter combinations the label table may enumerate (Π |L_i|): beyond it the exact mode refuses at once.
_MAX_COMBINATIONS = 1 << 20


@dataclass(frozen=True, eq=False)
class RobotGraph:
    """One robot's roadmap as the arrays the joint product reads.

    Attributes
    ----------
    name
        The robot's name (its propositions read ``NAME.label``).
    ptr, head, weight
        Its out-edges in CSR form: vertex v's successors are ``head[ptr[v]:ptr[v+1]]`` at cost ``weight``.
    positions
        (N, 2) map coordinates of its vertices.
    label_index, label_sets
        J of each vertex, as in :class:`~ltlplan.roadmap.transys.TransitionSystem`.
    turning_radius
        ρ of a car (its steps are curves), None for the point robot (segments).
    """

    name: str
    ptr: np.ndarray
    head: np.ndarray
    weight: np.ndarray
    positions: np.ndarray
    label_index: np.ndarray
    label_sets: tuple[frozenset[str], ...]
    turning_radius: float | None
    ts: TransitionSystem

    @classmethod
    def from_transition_system(cls, name: str, ts: TransitionSystem) -> RobotGraph:
        """The arrays of robot ``name``'s roadmap ``ts``."""
        adjacency = ts.adjacency.tocsr()
        adjacency.sort_indices()
        robot = ts.robot
        return cls(name=name, ptr=adjacency.indptr.astype(np.int64), head=adjacency.indices.astype(np.int64),
                   weight=adjacency.data.astype(np.float64), positions=np.asarray(ts.positions, dtype=float),
                   label_index=np.asarray(ts.label_index, dtype=np.int64), label_sets=tuple(ts.label_sets),
                   turning_radius=robot.turning_radius, ts=ts)

    @property
    def num_vertices(self) -> int:
        """N_i."""
        return int(len(self.ptr) - 1)

    @property
    def degree(self) -> np.ndarray:
        """(N,) out-degree of each vertex."""
        return np.diff(self.ptr)

    def curve_samples(self, count: int) -> np.ndarray:
        """(E, count, 2): every out-edge (in CSR order) as ``count`` points at constant speed."""
        robot = self.ts.robot
        assert robot.has_heading and robot.turning_radius is not None
        tails = np.repeat(np.arange(self.num_vertices), self.degree)
        points = self.ts.points
        lines = robot.sample_paths(points[tails], points[self.head], float(robot.turning_radius) / 40.0)
        if not lines:
            return np.zeros((0, count, 2))
        return np.stack([resample(line[:, :2], count) for line in lines])   # positions only, not θ


def joint_letter(names: Sequence[str], label_sets: Sequence[frozenset[str]]) -> frozenset[str]:
    """The letter of a joint vertex whose robots hold ``label_sets`` (module docstring).

    Examples
    --------
    >>> sorted(joint_letter(["r1", "r2"], [frozenset({"dock"}), frozenset({"free"})]))
    ['dock', 'free', 'r1.dock', 'r2.free']
    """
    out: set[str] = set()
    for name, labels in zip(names, label_sets, strict=True):
        out |= labels
        out |= {f"{name}.{label}" for label in labels}
    return frozenset(out)


@dataclass(frozen=True, eq=False)
class JointProduct:
    """The reachable joint product and what is needed to read its lassos back per robot.

    Attributes
    ----------
    product
        The reachable product with the summed step costs as weights (``--team-cost sum``).
    max_graph
        The same graph with each step weighted by its largest per-robot length (None unless asked for).
    sizes
        (k,) N_i of each robot.
    """

    product: ProductGraph
    max_graph: sp.csr_matrix | None
    sizes: np.ndarray

    def robot_vertices(self, local_states: np.ndarray) -> np.ndarray:
        """(k, len) the vertex of each robot at each of the given local product states."""
        joint = self.product.ts_states[np.asarray(local_states, dtype=np.int64)]
        out = np.empty((len(self.sizes), len(joint)), dtype=np.int64)
        for i, n in enumerate(self.sizes):
            out[i] = joint % n
            joint = joint // n
        return out


def _label_table(graphs: Sequence[RobotGraph], automaton: BuchiAutomaton | FiniteAutomaton | PatternAutomaton
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The automaton's moves for every combination of the robots' label sets: (strides, moves, counts,
    enterable), ``enterable[c]`` being how many states some move enters reading combination c."""
    counts = np.array([len(g.label_sets) for g in graphs], dtype=np.int64)
    strides = np.concatenate([[1], np.cumprod(counts)[:-1]]).astype(np.int64)
    total = int(np.prod(counts))
    letters = []
    for c in range(total):
        index = (c // strides) % counts
        letters.append(joint_letter([g.name for g in graphs], [g.label_sets[int(i)] for g, i in
                                                               zip(graphs, index, strict=True)]))
    table = automaton.transitions_for(letters)                       # (C, Q, Q)
    succ = table.sum(axis=2).astype(np.int64)
    Q = table.shape[1]
    moves = np.zeros((total, Q, max(int(succ.max()) if succ.size else 0, 1)), dtype=np.int64)
    c_idx, q_idx, q2_idx = np.nonzero(table)
    flat = succ.ravel()
    rank = np.arange(len(c_idx)) - (np.cumsum(flat) - flat)[c_idx * Q + q_idx]
    moves[c_idx, q_idx, rank] = q2_idx
    return strides, moves, succ, table.any(axis=1).sum(axis=1)


def check_joint_size(graphs: Sequence[RobotGraph], succ: np.ndarray, enterable: np.ndarray) -> float:
    """Refuse ([spec §10]) a joint product whose estimated memory exceeds what is available; return the
    estimated number of candidate joint steps its construction looks at (states × joint options).

    Only the vertices that robot i reaches from its x0 in its own roadmap (R_i of them) can be part of a
    joint state, and a product state (y, q) needs a move into q reading J(y). So the states are at most
    Σ over letter combinations c of (joint vertices with combination c) × (states some move enters reading
    c), the first factor given exactly by the robots' label histograms over R_i (a tensor product); each has
    about Π (mean degree_i over R_i + 1) − 1 joint steps, of which the share leading to a readable letter
    counts, times the automaton's mean number of moves there.
    """
    from scipy.sparse import csgraph

    Q = succ.shape[1]
    histogram = np.ones(1)
    branching = 1.0
    for g in graphs:
        # Only the vertices a robot can reach from its x0 in its own roadmap can be part of a joint state.
        adjacency = sp.csr_matrix((np.ones(len(g.head)), g.head, g.ptr), shape=(g.num_vertices,) * 2)
        reach = csgraph.breadth_first_order(adjacency, 0, directed=True, return_predecessors=False)
        counts = np.bincount(g.label_index[reach], minlength=len(g.label_sets)).astype(float)
        histogram = np.multiply.outer(counts, histogram).ravel()   # combo = Σ label_i · stride_i
        branching *= float(g.degree[reach].mean()) + 1.0
    readable = succ.sum(axis=1) > 0                                 # (C,): some state reads it
    vertices = float(histogram[readable].sum())
    share = vertices / max(float(histogram.sum()), 1.0)
    moves = float(succ[readable].mean()) if readable.any() else 0.0
    states = float(histogram @ enterable)
    edges = states * max(branching - 1.0, 0.0) * share * max(moves, 1.0)
    what = (f"the joint product of {len(graphs)} robots (about {states:.3g} states and {edges:.3g} edges, "
            f"exact mode)")
    # Plus the bitmap of reached states, one byte for every (joint vertex, automaton state).
    bitmap = float(np.prod([float(g.num_vertices) for g in graphs])) * Q
    points = all(g.turning_radius is None for g in graphs)
    check_memory(what, _bytes(states, edges, "points" if points else "layered") + bitmap, parameter="samples",
                 advice=ADVICE)
    return states * branching


def check_joint_vertices(graphs: Sequence[RobotGraph]) -> None:
    """Refuse at once, before the formula is even translated, a team whose joint vertices alone (one byte
    each in the bitmap of reached states) or whose letter combinations (the label table) do not fit.

    Examples
    --------
    >>> from ltlplan.roadmap.transys import TransitionSystem
    >>> ts = TransitionSystem.from_arrays([[0, 0], [1, 0]], [[0, 1]], [{"a"}, {"b"}])
    >>> check_joint_vertices([RobotGraph.from_transition_system("r", ts)] * 3)   # 8 joint vertices: fine
    """
    from ltlplan.errors import JobTooLargeError
    from ltlplan.sizing import available_memory

    combinations = float(np.prod([float(len(g.label_sets)) for g in graphs]))
    what = f"the joint product of {len(graphs)} robots (exact mode)"
    if combinations > _MAX_COMBINATIONS:
        raise JobTooLargeError(what + f", whose {combinations:.3g} letter combinations exceed the label "
                               f"table's {_MAX_COMBINATIONS}", needed=float("inf"),
                               available=float(available_memory()), parameter="samples", advice=ADVICE)
    vertices = float(np.prod([float(g.num_vertices) for g in graphs]))
    check_memory(what + f", whose bitmap of {vertices:.3g} joint vertices", vertices, parameter="samples",
                 advice=ADVICE)


def _bytes(states: float, edges: float, construction: str) -> float:
    """Peak bytes of a product with this many states and edges (built and searched)."""
    return float("inf") if states >= 2.0**62 else states * 16.0 + edges * _BYTES_PER_EDGE[construction]


def joint_product(graphs: Sequence[RobotGraph],
                  automaton: BuchiAutomaton | FiniteAutomaton | PatternAutomaton,
                  separation: float = 0.0, *, with_max: bool = False) -> JointProduct:
    """Explore the reachable joint product T1 × … × Tk × B (module docstring).

    Parameters
    ----------
    graphs
        The robots' roadmaps, in the team's order.
    automaton
        B (state-based Büchi) over the team's propositions.
    separation
        Minimum distance between any two robots throughout every step; 0 disables the check.
    with_max
        Also weight every edge by its largest per-robot step length (``--team-cost max``).

    Returns
    -------
    JointProduct
    """
    start = time.perf_counter()
    check_joint_vertices(graphs)
    strides, moves, succ, enterable = _label_table(graphs, automaton)
    Q = int(automaton.num_states)
    k = len(graphs)
    sizes = np.array([g.num_vertices for g in graphs], dtype=np.int64)
    radix = np.concatenate([[1], np.cumprod(sizes)[:-1]]).astype(np.int64)
    joint_count = int(np.prod(sizes))
    candidates = check_joint_size(graphs, succ, enterable)
    pairs = [(i, j) for j in range(k) for i in range(j)] if separation > 0 else []
    sep_sq = separation * separation
    # Cars' steps as curves sampled at one common count (the module docstring of separation.py).
    cars = [g.turning_radius is not None for g in graphs]
    count, margin = 2, 0.0
    samples: list[np.ndarray | None] = [None] * k
    if pairs and any(cars):
        rho = min(g.turning_radius for g in graphs if g.turning_radius is not None)
        longest = max(float(g.weight.max()) if len(g.weight) else 0.0 for g in graphs)
        count = sample_count(longest, separation, rho)
        samples = [g.curve_samples(count) if car else None for g, car in zip(graphs, cars, strict=True)]
        # A robot moves at most ``margin`` between two samples, so a sampled distance of at least
        # separation + margin proves the true minimum is at least separation (a safe under-approximation).
        margin = longest / (count - 1)
    sampled_sq = (separation + margin) ** 2
    combo0 = int(sum(int(g.label_index[0]) * int(s) for g, s in zip(graphs, strides, strict=True)))
    first = moves[combo0, automaton.initial, :succ[combo0, automaton.initial]]
    initial_global = np.sort(first.astype(np.int64))  # joint vertex 0 is every robot at its x0
    built = None if any(cars) else _points_product(graphs, Q, radix, strides, moves, succ, pairs, sep_sq,
                                                   initial_global, with_max, candidates)
    if built is not None:
        states, graph, max_graph = built
    else:
        states, graph, max_graph = _layered_product(graphs, Q, radix, strides, moves, succ, pairs, sep_sq,
                                                    sampled_sq, samples, count, initial_global, with_max)
    product = ProductGraph(num_ts_states=joint_count, num_automaton_states=Q, states=states, graph=graph,
                           initial=np.searchsorted(states, initial_global).astype(np.int64),
                           accepting=np.asarray(automaton.accepting, dtype=bool)[states % Q],
                           seconds=time.perf_counter() - start,
                           automaton_components=automaton_components(moves, succ))
    return JointProduct(product=product, max_graph=max_graph, sizes=sizes)


def _layered_product(graphs: Sequence[RobotGraph], Q: int, radix: np.ndarray, strides: np.ndarray,
                     moves: np.ndarray, succ: np.ndarray, pairs: list[tuple[int, int]], sep_sq: float,
                     sampled_sq: float, samples: list[np.ndarray | None], count: int,
                     initial_global: np.ndarray, with_max: bool
                     ) -> tuple[np.ndarray, sp.csr_matrix, sp.csr_matrix | None]:
    """The reachable product explored one layer at a time by the array code (:func:`_expand`): cars, and
    teams whose rows are too long for the compiled passes."""
    k = len(graphs)
    joint_count = int(np.prod([g.num_vertices for g in graphs]))
    reached = np.zeros(joint_count * Q, dtype=bool)
    reached[initial_global] = True
    frontier = initial_global
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]] = []
    layers, edges_so_far, reached_count = 0, 0, len(initial_global)
    bitmap = float(joint_count) * Q
    while len(frontier):
        layers += 1
        found: list[np.ndarray] = []
        for chunk in _chunks(frontier, graphs, radix, Q):
            src, dst, w_sum, w_max = _expand(chunk, graphs, radix, strides, moves, succ, Q, pairs, sep_sq,
                                             sampled_sq, samples, count, with_max)
            parts.append((src, dst, w_sum, w_max))
            found.append(dst)
            edges_so_far += len(src)
            # The estimate is not a bound: check the product as it grows, and stop before it cannot fit.
            check_memory(f"the joint product of {k} robots (more than {edges_so_far:.3g} edges so far, "
                         f"exact mode)", _bytes(reached_count, edges_so_far, "layered") + bitmap,
                         parameter="samples", advice=ADVICE)
        targets = np.concatenate(found) if found else np.zeros(0, dtype=np.int64)
        new = np.unique(targets[~reached[targets]])       # most targets are reached already: drop them first
        reached[new] = True
        reached_count += len(new)
        frontier = new
    states = np.flatnonzero(reached).astype(np.int64)
    del reached
    src = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0, dtype=np.int64)
    dst = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0, dtype=np.int64)
    K = len(states)
    if bitmap <= 2.0 * len(src) and K < 2**31:
        # A rank per bitmap entry (4 bytes, at most 8 per edge here): a gather, not two binary searches.
        rank = np.zeros(int(bitmap), dtype=np.int32)
        rank[states] = np.arange(K, dtype=np.int32)
        local_src, local_dst = rank[src], rank[dst]
        del rank
    else:
        local_src, local_dst = np.searchsorted(states, src), np.searchsorted(states, dst)

    def graph_of(weights: np.ndarray) -> sp.csr_matrix:
        g = sp.csr_matrix((weights, (local_src, local_dst)), shape=(K, K))
        g.sort_indices()
        return g

    w_sum = np.concatenate([p[2] for p in parts]) if parts else np.zeros(0)
    graph = graph_of(w_sum)
    max_graph = None
    if with_max:
        max_graph = graph_of(np.concatenate([p[3] for p in parts if p[3] is not None]) if parts
                             else np.zeros(0))
    return states, graph, max_graph


def _far_enough(sep_sq: float, scale: float) -> float:
    """The distance two robots' start points must exceed by the sum of their steps' lengths for the steps
    to keep them ``separation`` apart without the closed form being evaluated: the separation with a
    margin of 10⁻⁹ times it and the largest coordinate ``scale`` (module docstring of
    :mod:`ltlplan.planning.team._kernels`)."""
    separation = float(np.sqrt(sep_sq))
    return separation + 1e-9 * (separation + scale + 1.0)


def _points_product(graphs: Sequence[RobotGraph], Q: int, radix: np.ndarray, strides: np.ndarray,
                    moves: np.ndarray, succ: np.ndarray, pairs: list[tuple[int, int]], sep_sq: float,
                    initial_global: np.ndarray, with_max: bool, estimate: float
                    ) -> tuple[np.ndarray, sp.csr_matrix, sp.csr_matrix | None] | None:
    """The reachable product of point robots by the two compiled passes of
    :mod:`ltlplan.planning.team._kernels`: (states, graph, max graph), or None when one state's row could
    have more candidate edges than a scratch row should hold (then the layered array code builds it)."""
    from ltlplan.planning.team import _kernels

    max_options = max(int(g.degree.max()) if g.num_vertices else 0 for g in graphs) + 1
    max_row = float(max_options) ** len(graphs) * moves.shape[2]
    if max_row > _CHUNK_ROWS:
        return None

    def offsets(lengths: list[int]) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)

    sizes = np.array([g.num_vertices for g in graphs], dtype=np.int64)
    common = (
        int(Q), np.asarray(radix, dtype=np.int64), sizes,
        offsets([len(g.ptr) for g in graphs]), np.concatenate([g.ptr for g in graphs]).astype(np.int64),
        offsets([len(g.head) for g in graphs]), np.concatenate([g.head for g in graphs]).astype(np.int64),
        np.concatenate([g.weight for g in graphs]).astype(np.float64),
        offsets([len(g.label_index) for g in graphs]), np.concatenate([g.label_index for g in graphs]),
        np.asarray(strides, dtype=np.int64), np.ascontiguousarray(moves), np.ascontiguousarray(succ),
        np.ascontiguousarray(np.concatenate([g.positions for g in graphs]), dtype=np.float64),
        offsets([len(g.positions) for g in graphs]),
        np.array(pairs, dtype=np.int64).reshape(-1, 2), float(sep_sq),
        _far_enough(sep_sq, max(float(np.abs(g.positions).max(initial=0.0)) for g in graphs)))
    # Each pass looks at every candidate joint step of every reached state once: about ``estimate`` of
    # them, each one digit per robot and one distance per pair (the size that ltlplan._jit reads).
    work = max(estimate, 1.0) * (len(graphs) + len(pairs))
    bitmap = int(np.prod(sizes.astype(float))) * Q
    reached = np.zeros(bitmap, dtype=bool)
    order, lengths = _kernels.joint_reach.run(work, initial_global, *common, reached, max_options,
                                              int(max_row))
    del reached
    sort = np.argsort(order, kind="stable")
    states = order[sort]
    indptr = np.zeros(len(states) + 1, dtype=np.int64)
    np.cumsum(lengths[sort], out=indptr[1:])
    del order, lengths, sort
    K, nnz = len(states), int(indptr[-1])
    check_memory(f"the joint product of {len(graphs)} robots ({K:.3g} states, {nnz:.3g} edges, exact mode)",
                 _bytes(K, nnz, "points"), parameter="samples", advice=ADVICE)
    index_type = np.int32 if max(K, nnz) < 2**31 - 1 else np.int64
    if bitmap <= 2.0 * nnz and K < 2**31:
        # A rank per bitmap entry (4 bytes, at most 8 per edge here): a gather, not a binary search.
        rank = np.zeros(bitmap, dtype=index_type)
        rank[states] = np.arange(K, dtype=index_type)
    else:
        rank = np.zeros(0, dtype=index_type)
    indices = np.empty(nnz, dtype=index_type)
    w_sum = np.empty(nnz)
    w_max = np.empty(nnz if with_max else 0)
    wrong = _kernels.joint_rows.run(work, states, *common, max_options, int(max_row), rank, indptr, indices,
                                    w_sum, w_max, with_max)
    assert wrong == 0, "the two passes over the joint product disagree"
    del rank
    indptr = indptr.astype(index_type)

    def graph_of(weights: np.ndarray) -> sp.csr_matrix:
        g = sp.csr_matrix((weights, indices, indptr), shape=(K, K))
        g.has_sorted_indices = True   # each row's columns increase (module docstring of _kernels)
        return g

    return states, graph_of(w_sum), (graph_of(w_max) if with_max else None)


def _decode(glob: np.ndarray, graphs: Sequence[RobotGraph], radix: np.ndarray, Q: int
            ) -> tuple[list[np.ndarray], np.ndarray]:
    """Per-robot vertices and automaton state of global product states."""
    joint, q = glob // Q, glob % Q
    return [(joint // radix[i]) % g.num_vertices for i, g in enumerate(graphs)], q


def _chunks(frontier: np.ndarray, graphs: Sequence[RobotGraph], radix: np.ndarray, Q: int):
    """Split a layer so that each part generates at most about _CHUNK_ROWS joint-step candidates."""
    vertices, _ = _decode(frontier, graphs, radix, Q)
    options = np.ones(len(frontier), dtype=np.int64)
    for g, v in zip(graphs, vertices, strict=True):
        options *= g.degree[v] + 1
    bounds = np.searchsorted(np.cumsum(options), np.arange(_CHUNK_ROWS, int(options.sum()), _CHUNK_ROWS))
    yield from np.split(frontier, np.unique(bounds))


def _expand(glob: np.ndarray, graphs: Sequence[RobotGraph], radix: np.ndarray, strides: np.ndarray,
            moves: np.ndarray, succ: np.ndarray, Q: int, pairs: list[tuple[int, int]], sep_sq: float,
            sampled_sq: float, samples: list[np.ndarray | None], count: int, with_max: bool
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Every product edge out of the states ``glob``: (source, target, summed cost, largest cost)."""
    vertices, q = _decode(glob, graphs, radix, Q)
    options = [g.degree[v] + 1 for g, v in zip(graphs, vertices, strict=True)]  # option 0: stay
    per_state = np.prod(np.stack(options), axis=0)
    row = np.repeat(np.arange(len(glob)), per_state)
    m = np.arange(len(row)) - np.repeat(np.cumsum(per_state) - per_state, per_state)
    keep = m > 0                                       # m == 0 is "every robot stays": not a step
    row, m = row[keep], m[keep]
    place = np.ones(len(row), dtype=np.int64)
    heads, edge_pos, moving = [], [], []
    combo = np.zeros(len(row), dtype=np.int64)
    for g, v, opt, stride in zip(graphs, vertices, options, strides, strict=True):
        choice = (m // place) % opt[row]
        place = place * opt[row]
        tail = v[row]
        move = choice > 0
        pos = np.where(move, g.ptr[tail] + choice - 1, 0)
        head = np.where(move, g.head[pos], tail) if len(g.head) else tail
        heads.append(head)
        edge_pos.append(pos)
        moving.append(move)
        combo += g.label_index[head] * stride
    # First the automaton: a step into a letter that no move of q reads is no edge (under G !obstacle most
    # candidates), and dropping it before the geometry saves the separation check.
    n_moves = succ[combo, q[row]]
    ok = n_moves > 0
    for i, j in pairs:
        idx = np.flatnonzero(ok)
        if samples[i] is None and samples[j] is None:
            gi, gj = graphs[i], graphs[j]
            d2 = segment_pair_min_sq(gi.positions[vertices[i][row[idx]]], gi.positions[heads[i][idx]],
                                     gj.positions[vertices[j][row[idx]]], gj.positions[heads[j][idx]])
            ok[idx] = d2 >= sep_sq
        else:
            d2 = _sampled_min_sq(i, j, graphs, vertices, row[idx], [h[idx] for h in heads],
                                 [p[idx] for p in edge_pos], [mv[idx] for mv in moving], samples, count)
            ok[idx] = d2 >= sampled_sq
    row, combo, n_moves = row[ok], combo[ok], n_moves[ok]
    joint = np.zeros(len(row), dtype=np.int64)
    lengths = []
    for g, head, pos, move, r in zip(graphs, heads, edge_pos, moving, radix, strict=True):
        joint += head[ok] * r
        lengths.append(np.where(move[ok], g.weight[pos[ok]], 0.0) if len(g.weight) else np.zeros(len(row)))
    w_sum = np.sum(np.stack(lengths), axis=0)
    w_max = np.max(np.stack(lengths), axis=0) if with_max else None
    # The automaton's moves reading the target's letter: one product edge per enabled q2.
    qs = q[row]
    edge = np.repeat(np.arange(len(row)), n_moves)
    rank = np.arange(len(edge)) - np.repeat(np.cumsum(n_moves) - n_moves, n_moves)
    q2 = moves[combo[edge], qs[edge], rank]
    return (glob[row[edge]], joint[edge] * Q + q2, w_sum[edge], None if w_max is None else w_max[edge])


def _sampled_min_sq(i: int, j: int, graphs: Sequence[RobotGraph], vertices: list[np.ndarray],
                    row: np.ndarray, heads: list[np.ndarray], edge_pos: list[np.ndarray],
                    moving: list[np.ndarray], samples: list[np.ndarray | None], count: int) -> np.ndarray:
    """Least squared distance of robots i and j over ``count`` common instants of each step (cars)."""
    out = np.empty(len(row))
    s = np.linspace(0.0, 1.0, count)
    step = max(1, (1 << 22) // (count * 2))
    for lo in range(0, len(row), step):
        sl = slice(lo, lo + step)
        tracks = []
        for r in (i, j):
            g = graphs[r]
            a = g.positions[vertices[r][row[sl]]]
            b = g.positions[heads[r][sl]]
            curve = samples[r]
            if curve is None:
                track = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
            else:
                track = np.repeat(a[:, None, :], count, axis=1)
                mv = moving[r][sl]
                track[mv] = curve[edge_pos[r][sl][mv]]
            tracks.append(track)
        diff = tracks[0] - tracks[1]
        out[sl] = np.einsum("ijk,ijk->ij", diff, diff).min(axis=1)
    return out
