"""Tests of the product T × B and of the cheapest-lasso search ([PPFM §4.3]; [spec §4]).

Exact answers first (a 3-state system × a 2-state automaton by hand, the shape where "shortest path to
an accepting state, then its shortest cycle" loses), then properties: optimality against an all-pairs
brute force built independently of ``ltlplan.planning.product``, completeness against Spot's own
emptiness check, the lasso rules of [spec §4], and the budgeted search's certified lower bound.
"""

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse import csgraph

from ltlplan.automata import buchi_automaton
from ltlplan.planning.product import build_product, product_arrays
from ltlplan.planning.search import cheapest_lasso
from ltlplan.roadmap.transys import TransitionSystem
from tests.spot_reference import spot_nonempty

GF_B = np.zeros((2, 2, 2), dtype=bool)  # "G F b" by hand: reading {b} to 1 (accepting), else to 0
GF_B[0, :, 0] = True
GF_B[1, :, 1] = True
GF_B_ACCEPTING = np.array([False, True])


def line_system(xs, labels):
    """Vertices on the x axis joined in order; labels per vertex."""
    points = np.column_stack([np.asarray(xs, float), np.zeros(len(xs))])
    edges = [[i, i + 1] for i in range(len(xs) - 1)]
    return TransitionSystem.from_arrays(points, edges, labels)


# ------------------------------------------------------------------------------------- brute force


def brute_force(num_ts, edges, lengths, label_index, table, q_init, accepting):
    """Cheapest accepting lasso cost by all-pairs shortest paths on the product, built here edge by edge.

    Returns (cost, arcs, initial) with arcs a dict {(u, v): weight} over global states x * Q + q.
    """
    Q = table.shape[1]
    K = num_ts * Q
    arcs = {}
    for (x, y), w in zip(edges, lengths, strict=True):
        for a, b in ((x, y), (y, x)):
            for q, q2 in itertools.product(range(Q), repeat=2):
                if table[label_index[b], q, q2]:
                    arcs[(a * Q + q, b * Q + q2)] = w
    initial = [q for q in range(Q) if table[label_index[0], q_init, q]]
    W = np.full((K, K), np.inf)
    for (u, v), w in arcs.items():
        W[u, v] = w
    # Dense input: inf means "no edge" (all weights are > 0: the points are distinct).
    D = csgraph.floyd_warshall(W, directed=True)
    ds = D[initial].min(axis=0) if initial else np.full(K, np.inf)
    best = np.inf
    for p in range(K):
        if not accepting[p % Q]:
            continue
        # shortest cycle through p: leave p, come back by some edge u -> p
        cycle = min((D[p, u] + W[u, p] for u in range(K) if np.isfinite(W[u, p])), default=np.inf)
        best = min(best, ds[p] + cycle)
        for e in range(K):
            if e != p:
                best = min(best, ds[e] + D[e, p] + D[p, e])
    return best, arcs, initial


def check_lasso_rules(product, lasso, arcs, initial, accepting):
    """[spec §4] on the product: a walk from an initial state, a cycle through an accepting state."""
    glob = product.states
    prefix, cycle = glob[lasso.prefix], glob[lasso.cycle]
    assert len(cycle) >= 1
    walk = np.concatenate([prefix, cycle, cycle[:1]])
    assert walk[0] in initial
    steps = list(zip(walk[:-1].tolist(), walk[1:].tolist(), strict=True))
    assert all(step in arcs for step in steps)
    assert sum(arcs[s] for s in steps) == pytest.approx(lasso.cost, rel=1e-12)
    Q = product.num_automaton_states
    assert any(accepting[g % Q] for g in cycle)
    ts_prefix, ts_cycle = product.ts_states[lasso.prefix], product.ts_states[lasso.cycle]
    if len(ts_prefix) == 0:
        assert ts_cycle[0] == 0
    else:
        assert ts_prefix[0] == 0


@st.composite
def random_products(draw, max_vertices=8, max_states=4):
    n = draw(st.integers(2, max_vertices))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    chosen = draw(st.lists(st.sampled_from(pairs), min_size=1, max_size=len(pairs), unique=True))
    points = np.array(draw(st.lists(st.tuples(st.integers(0, 20), st.integers(0, 20)), min_size=n, max_size=n,
                                    unique=True)), dtype=float) / 10
    edges = np.array(sorted(chosen))
    lengths = np.linalg.norm(points[edges[:, 1]] - points[edges[:, 0]], axis=1)
    n_labels = draw(st.integers(1, 3))
    label_index = np.array(draw(st.lists(st.integers(0, n_labels - 1), min_size=n, max_size=n)))
    Q = draw(st.integers(1, max_states))
    table = np.array(draw(st.lists(st.booleans(), min_size=n_labels * Q * Q, max_size=n_labels * Q * Q)),
                     dtype=bool).reshape(n_labels, Q, Q)
    accepting = np.array(draw(st.lists(st.booleans(), min_size=Q, max_size=Q)), dtype=bool)
    return n, points, edges, lengths, label_index, table, accepting


# ------------------------------------------------------------------------------------- exact cases


def test_three_states_by_two_automaton_states_exact():
    """T = 0 -1- 1 -2- 2 labelled a, b, a; B = G F b (hand-made). The product and its lasso, by hand."""
    product = product_arrays(3, np.array([[0, 1], [1, 2]]), np.array([1.0, 2.0]), np.array([0, 1, 0]),
                             GF_B, 0, GF_B_ACCEPTING)
    # Reachable from (x0, δ(0, a) = 0): (0,0) -> (1,1) -> (0,0), (2,0) -> (1,1). Global index x * 2 + q.
    assert product.states.tolist() == [0, 3, 4]
    assert product.initial.tolist() == [0]
    assert product.accepting.tolist() == [False, True, False]
    expected = np.array([[0, 1, 0], [1, 0, 2], [0, 2, 0]], dtype=float)
    np.testing.assert_array_equal(product.graph.toarray(), expected)
    assert product.ts_states.tolist() == [0, 1, 2]
    assert product.local_index([1, 1, 2], [1, 0, 0]).tolist() == [1, -1, 2]
    lasso = cheapest_lasso(product)
    # Entering at (0,0): cycle (0,0) -> (1,1) -> (0,0), cost 2; the prefix is empty as cycle[0] is x0.
    assert lasso.found and lasso.optimal
    assert lasso.cost == 2.0 and lasso.lower_bound == 2.0
    assert lasso.prefix.tolist() == [] and product.ts_states[lasso.cycle].tolist() == [0, 1]


def test_build_product_uses_spot_automaton_and_target_labels():
    """With Spot's B for G F b the product reads the target's label: the same product as by hand."""
    ts = line_system([0, 1, 3], [{"a"}, {"b"}, {"a"}])
    automaton = buchi_automaton("G F b", ["a", "b"])
    product = build_product(ts, automaton)
    assert product.num_automaton_states == automaton.num_states
    lasso = cheapest_lasso(product)
    assert lasso.cost == 2.0
    assert product.ts_states[lasso.cycle].tolist() == [0, 1]


def test_entering_the_cycle_elsewhere_beats_path_then_cycle():
    """[spec §4]'s counterexample shape: s -1- u -0.5- p -0.4- v, accepting p (label b), G F b.

    "Shortest path to p, then p's shortest cycle" costs 1.5 + 2 * 0.4 = 2.3; entering the cycle at u and
    walking u -> p -> u costs 1 + 2 * 0.5 = 2.0, the optimum.
    """
    ts = line_system([0, 1, 1.5, 1.9], [{"a"}, {"a"}, {"b"}, {"a"}])
    product = build_product(ts, buchi_automaton("G F b", ["a", "b"]))
    lasso = cheapest_lasso(product)
    assert lasso.cost == pytest.approx(2.0)
    assert product.ts_states[lasso.prefix].tolist() == [0]
    assert product.ts_states[lasso.cycle].tolist() == [1, 2]
    # The shortcut, computed independently on the product graph:
    ds = csgraph.dijkstra(product.graph, indices=product.initial, min_only=True)
    naive = np.inf
    for p in np.flatnonzero(product.accepting):
        back = csgraph.dijkstra(product.graph, indices=p)
        preds = product.graph[:, p].nonzero()[0]
        naive = min(naive, ds[p] + min(back[u] + product.graph[u, p] for u in preds))
    assert naive == pytest.approx(2.3)


def test_cycle_entered_at_the_accepting_state_itself():
    """When e = p is best: x0 -3- p(b) -0.1- v, G F b: prefix to p, then p -> v -> p."""
    ts = line_system([0, 3, 3.1], [{"a"}, {"b"}, {"a"}])
    product = build_product(ts, buchi_automaton("G F b", ["a", "b"]))
    lasso = cheapest_lasso(product)
    assert lasso.cost == pytest.approx(3.2)
    assert product.ts_states[lasso.prefix].tolist() == [0]
    assert product.ts_states[lasso.cycle].tolist() == [1, 2]


@pytest.mark.parametrize("formula", ["G a", "F G b & G F a & G !b", "G !a"])
def test_unsatisfiable_gives_not_found(formula):
    ts = line_system([0, 1, 2], [{"a"}, {"b"}, {"a"}])
    product = build_product(ts, buchi_automaton(formula, ["a", "b"]))
    lasso = cheapest_lasso(product)
    assert not lasso.found and lasso.optimal
    assert lasso.cost == np.inf and lasso.lower_bound == np.inf
    assert lasso.prefix.size == 0 and lasso.cycle.size == 0


def test_initial_label_rejected_by_automaton():
    """x0 in an obstacle with G !obstacle: no initial product state at all."""
    ts = line_system([0, 1], [{"obstacle"}, {"free"}])
    product = build_product(ts, buchi_automaton("G !obstacle", ["obstacle", "free"]))
    assert product.num_states == 0 and product.initial.size == 0
    assert not cheapest_lasso(product).found


# ------------------------------------------------------------------------------------- properties


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_products())
def test_optimal_against_all_pairs_brute_force(case):
    n, points, edges, lengths, label_index, table, accepting = case
    expected, arcs, initial = brute_force(n, edges, lengths, label_index, table, 0, accepting)
    for pts in (points, None):  # with and without coordinates to group candidates by
        product = product_arrays(n, edges, lengths, label_index, table, 0, accepting, points=pts)
        lasso = cheapest_lasso(product)
        assert lasso.found == np.isfinite(expected)
        if lasso.found:
            assert lasso.cost == pytest.approx(expected, rel=1e-12)
            assert lasso.optimal and lasso.lower_bound == lasso.cost
            check_lasso_rules(product, lasso, arcs, initial, accepting)


@st.composite
def geometric_products(draw):
    """A random geometric graph (radius graph on random points), many candidates: exercises grouping."""
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(15, 45))
    points = rng.random((n, 2))
    i, j = np.triu_indices(n, 1)
    close = np.linalg.norm(points[i] - points[j], axis=1) < 0.35
    edges = np.column_stack([i[close], j[close]])
    lengths = np.linalg.norm(points[edges[:, 1]] - points[edges[:, 0]], axis=1)
    label_index = rng.integers(0, 3, n)
    Q = draw(st.integers(2, 4))
    table = rng.random((3, Q, Q)) < draw(st.floats(0.3, 0.7))
    accepting = rng.random(Q) < 0.5
    accepting[rng.integers(Q)] = True
    return n, points, edges, lengths, label_index, table, accepting


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(geometric_products())
def test_optimal_on_larger_geometric_products(case):
    n, points, edges, lengths, label_index, table, accepting = case
    expected, arcs, initial = brute_force(n, edges, lengths, label_index, table, 0, accepting)
    product = product_arrays(n, edges, lengths, label_index, table, 0, accepting, points=points)
    lasso = cheapest_lasso(product)
    assert lasso.found == np.isfinite(expected)
    if lasso.found:
        assert lasso.cost == pytest.approx(expected, rel=1e-12)
        assert lasso.optimal
        check_lasso_rules(product, lasso, arcs, initial, accepting)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(geometric_products(), st.floats(0.0, 0.002))
def test_search_budget_gives_a_certified_lower_bound(case, budget):
    n, points, edges, lengths, label_index, table, accepting = case
    expected, arcs, initial = brute_force(n, edges, lengths, label_index, table, 0, accepting)
    product = product_arrays(n, edges, lengths, label_index, table, 0, accepting, points=points)
    lasso = cheapest_lasso(product, search_budget=budget)
    assert lasso.found == np.isfinite(expected)  # existence is exact whatever the budget
    if lasso.found:
        check_lasso_rules(product, lasso, arcs, initial, accepting)
        assert lasso.lower_bound <= expected * (1 + 1e-12) <= lasso.cost * (1 + 2e-12)
        if lasso.optimal:
            assert lasso.cost == pytest.approx(expected, rel=1e-12) and lasso.lower_bound == lasso.cost
    else:
        assert lasso.lower_bound == np.inf


def test_zero_budget_on_many_candidates_is_not_proven_but_consistent():
    rng = np.random.default_rng(5)
    n = 300
    points = rng.random((n, 2))
    i, j = np.triu_indices(n, 1)
    close = np.linalg.norm(points[i] - points[j], axis=1) < 0.12
    edges = np.column_stack([i[close], j[close]])
    lengths = np.linalg.norm(points[edges[:, 1]] - points[edges[:, 0]], axis=1)
    label_index = (points[:, 0] > 0.8).astype(int)  # label 1 ("b") on a strip on the right
    full = cheapest_lasso(product_arrays(n, edges, lengths, label_index, GF_B, 0, GF_B_ACCEPTING, points))
    zero = cheapest_lasso(product_arrays(n, edges, lengths, label_index, GF_B, 0, GF_B_ACCEPTING, points),
                          search_budget=0)
    assert full.found and zero.found and full.optimal
    assert zero.stats["evaluated"] == 1
    assert zero.lower_bound <= full.cost <= zero.cost
    assert zero.optimal == (zero.cost == full.cost and zero.lower_bound == zero.cost)


def dense_brute_force(points, edges, label_index, table, q_init, accepting):
    """Vectorized all-pairs brute force for medium products: every (e, p) pair, with e = p the shortest
    cycle through p. The product is built here densely, independently of ltlplan.planning.product."""
    n, Q = len(points), table.shape[1]
    A = np.full((n, n), np.inf)
    lengths = np.linalg.norm(points[edges[:, 1]] - points[edges[:, 0]], axis=1)
    A[edges[:, 0], edges[:, 1]] = A[edges[:, 1], edges[:, 0]] = lengths
    moves = table[label_index]                                   # (y, q, q2)
    W = np.where(moves.transpose(1, 0, 2)[None], A[:, None, :, None], np.inf).reshape(n * Q, n * Q)
    D = csgraph.dijkstra(W, directed=True)
    initial = np.flatnonzero(table[label_index[0], q_init])
    ds = D[initial].min(axis=0) if len(initial) else np.full(n * Q, np.inf)
    ps = np.flatnonzero(np.tile(accepting, n))
    if len(ps) == 0:
        return np.inf
    total = ds[None, :] + D[:, ps].T + D[ps, :]
    cycle = np.min(D[ps, :] + W[:, ps].T, axis=1)
    total[np.arange(len(ps)), ps] = ds[ps] + cycle
    return float(total.min())


@st.composite
def region_products(draw):
    """Roadmap-like: a radius graph on random points labelled by three boxes, a Spot automaton for a
    recurrence formula; hundreds of candidates, most of them pruned by group bounds."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    n = draw(st.integers(120, 220))
    points = rng.random((n, 2))
    points[0] = [0.02, 0.02]
    i, j = np.triu_indices(n, 1)
    close = np.linalg.norm(points[i] - points[j], axis=1) < 0.16
    edges = np.column_stack([i[close], j[close]])
    boxes = {"a": (0.6, 0.9, 0.1, 0.4), "b": (0.1, 0.4, 0.6, 0.9), "c": (0.4, 0.6, 0.4, 0.6)}
    labels = []
    for x, y in points:
        inside = [k for k, (x0, x1, y0, y1) in boxes.items() if x0 <= x <= x1 and y0 <= y <= y1]
        labels.append(set(inside) or {"f"})
    formula = draw(st.sampled_from(["G F a & G F b", "G(!c & F a & F b)", "G F a & G F b & G F c",
                                    "G(!c) & G F b", "G F (a & X (!c U b))", "F G f & G F a"]))
    ts = TransitionSystem.from_arrays(points, edges, labels, ("a", "b", "c", "f"))
    return ts, formula


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(region_products())
def test_optimal_on_roadmap_like_products(case):
    ts, formula = case
    automaton = buchi_automaton(formula, ts.propositions)
    table = automaton.transitions_for(ts.label_sets)
    expected = dense_brute_force(ts.points, ts.edges, ts.label_index, table, automaton.initial,
                                 automaton.accepting)
    product = build_product(ts, automaton)
    lasso = cheapest_lasso(product)
    assert lasso.found == np.isfinite(expected)
    if lasso.found:
        assert lasso.cost == pytest.approx(expected, rel=1e-12)
        assert lasso.optimal and lasso.lower_bound == lasso.cost


# ------------------------------------------------------------------------------------- Spot


PROPS = ("a", "b", "c")
FORMULAS = ["G F a", "F G b", "G F a & G F b", "G(!c) & G F a & G F b", "a U b", "G(a -> X b)", "F(a & X c)",
            "G F (a & X b)", "!a U (b & X G F c)", "G(a | b) & F G !b", "X X a", "F G (a | c) & G F b"]


@st.composite
def random_systems(draw):
    n = draw(st.integers(1, 7))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    edges = draw(st.lists(st.sampled_from(pairs), max_size=len(pairs), unique=True)) if pairs else []
    labels = draw(st.lists(st.sets(st.sampled_from(PROPS)), min_size=n, max_size=n))
    points = np.column_stack([np.arange(n), np.arange(n) ** 2 % 5]).astype(float)
    return TransitionSystem.from_arrays(points, np.array(edges, dtype=np.intp).reshape(-1, 2), labels, PROPS)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_systems(), st.sampled_from(FORMULAS))
def test_found_equals_spot_emptiness(ts, formula):
    lasso = cheapest_lasso(build_product(ts, buchi_automaton(formula, PROPS)))
    assert lasso.found == spot_nonempty(ts, formula)


def test_determinism():
    rng = np.random.default_rng(2)
    n = 120
    points = rng.random((n, 2))
    i, j = np.triu_indices(n, 1)
    close = np.linalg.norm(points[i] - points[j], axis=1) < 0.2
    edges = np.column_stack([i[close], j[close]])
    labels = [{"a"} if x < 0.3 else {"b"} if x > 0.7 else {"c"} for x in points[:, 0]]
    ts = TransitionSystem.from_arrays(points, edges, labels, PROPS)
    runs = [cheapest_lasso(build_product(ts, buchi_automaton("G F a & G F b", PROPS))) for _ in range(2)]
    assert runs[0].cost == runs[1].cost
    assert runs[0].prefix.tolist() == runs[1].prefix.tolist()
    assert runs[0].cycle.tolist() == runs[1].cycle.tolist()


def test_many_small_accepting_components():
    """A star of goal pairs under F G goal1: hundreds of accepting SCCs, most pruned without being built."""
    from ltlplan.planning.planner import plan_on_transition_system

    pairs = 400
    n = 1 + 2 * pairs
    points = np.zeros((n, 2))
    # Pair k hangs off the centre at distance 1 + k / pairs; its two goal vertices are 0.5 apart.
    points[1::2, 1] = 1.0 + np.arange(pairs) / pairs
    points[2::2, 1] = points[1::2, 1] + 0.5
    hub = [(0, 1 + 2 * k) for k in range(pairs)]
    legs = [(1 + 2 * k, 2 + 2 * k) for k in range(pairs)]
    labels = [["free"]] + [["goal1"]] * (2 * pairs)
    ts = TransitionSystem.from_arrays(points, np.array(hub + legs), labels, propositions=("free", "goal1"))
    result = plan_on_transition_system(ts, "F G goal1")
    assert result.found and result.optimal
    # The nearest pair: 1 to reach it, then 0.5 there and back.
    assert result.cost == pytest.approx(2.0)
    assert result.verify().ok


# ------------------------------------------------------------------------------- construction and bounds


@given(random_products(), st.booleans(), st.booleans())
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_product_graph_is_exactly_the_reachable_brute_force_product(case, directed, spatial):
    """Every reachable product edge, with its weight and nothing else, in canonical (sorted) CSR form,
    whether the states are numbered by global index or (given coordinates) along the spatial curve."""
    n, points, edges, lengths, label_index, table, accepting = case
    Q = table.shape[1]
    arcs = {}
    for (x, y), w in zip(edges.tolist(), lengths.tolist(), strict=True):
        for a, b in ((x, y),) if directed else ((x, y), (y, x)):
            for q, q2 in itertools.product(range(Q), repeat=2):
                if table[label_index[b], q, q2]:
                    arcs[(a * Q + q, b * Q + q2)] = w
    reached = {q for q in range(Q) if table[label_index[0], 0, q]}
    frontier = list(reached)
    while frontier:
        u = frontier.pop()
        for (a, b) in arcs:
            if a == u and b not in reached:
                reached.add(b)
                frontier.append(b)
    product = product_arrays(n, edges, lengths, label_index, table, 0, accepting, directed=directed,
                             points=points if spatial else None)
    assert sorted(product.states.tolist()) == sorted(reached)
    assert len(set(product.states.tolist())) == product.num_states
    initial = {q for q in range(Q) if table[label_index[0], 0, q]}
    assert set(product.states[product.initial].tolist()) == initial
    # local_index inverts ``states`` (and answers -1 for every unreached pair)
    every = np.arange(n * Q)
    expected_local = np.full(n * Q, -1)
    expected_local[product.states] = np.arange(product.num_states)
    assert product.local_index(every // Q, every % Q).tolist() == expected_local.tolist()
    assert product.local_index([n, -1, 0, 0], [0, 0, Q, -1]).tolist() == [-1, -1, -1, -1]  # no such pair
    graph = product.graph
    assert graph.has_canonical_format
    got = {(int(product.states[u]), int(product.states[v])): float(graph[u, v])
           for u, v in zip(*graph.nonzero(), strict=True)}
    assert got == {(a, b): w for (a, b), w in arcs.items() if a in reached}


def _product_and_candidates(case):
    """The product of a random case, its strongly connected components and its candidates (accepting
    states in non-trivial components; none for an empty product)."""
    n, _, edges, lengths, label_index, table, accepting = case
    product = product_arrays(n, edges, lengths, label_index, table, 0, accepting)
    if product.num_states == 0:
        return product, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    _, scc = csgraph.connected_components(product.graph, directed=True, connection="strong")
    return product, scc, np.flatnonzero(product.accepting & (np.bincount(scc)[scc] >= 2))


@given(random_products(max_vertices=7, max_states=3), st.data())
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_group_bound_equals_the_two_layer_walk_by_brute_force(case, data):
    """R_S(p) = min over p' in S and e of d(s, e) plus a walk p' -> e -> p of at least one edge."""
    from ltlplan.planning.search import _Component

    product, scc, candidates = _product_and_candidates(case)
    if len(candidates) == 0:
        return
    graph = product.graph
    c = scc[candidates[0]]
    members = np.flatnonzero(scc == c)
    cands = candidates[scc[candidates] == c]
    position = np.zeros(len(scc), dtype=np.int64)
    for k in range(scc.max() + 1):
        position[scc == k] = np.arange(int((scc == k).sum()))
    ds = csgraph.dijkstra(graph, indices=product.initial, min_only=True)
    comp = _Component(product, members, cands, ds, scc, position, np.zeros(len(cands)))
    subset = data.draw(st.lists(st.integers(0, len(cands) - 1), min_size=1, unique=True))
    positions = np.array(sorted(subset))
    comp.lower[:] = 0.0
    comp.group_bound(positions, np.inf)
    # Brute force on the component: all pairs, W for single edges, D for walks of any length.
    W = comp.graph.toarray()
    W[W == 0] = np.inf
    D = csgraph.floyd_warshall(comp.graph, directed=True)
    dist = ds[members]
    plus = np.min(W[:, :, None] + D[None, :, :], axis=1)  # walks of at least one edge
    sources = comp.candidates[positions]
    for k, p in zip(positions.tolist(), sources.tolist(), strict=True):
        want = min(dist[e] + min(plus[s, e] + D[e, p], D[s, e] + plus[e, p])
                   for s in sources.tolist() for e in range(len(members)))
        assert comp.lower[k] == pytest.approx(want, rel=1e-12)


@given(random_products(max_vertices=7, max_states=3))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_initial_bounds_are_the_cheapest_edges_inside_the_component_by_brute_force(case):
    from ltlplan.planning.search import _initial_bounds

    product, scc, candidates = _product_and_candidates(case)
    if len(candidates) == 0:
        return
    graph = product.graph
    ds = csgraph.dijkstra(graph, indices=product.initial, min_only=True)
    by_component = np.argsort(scc, kind="stable")
    starts = np.searchsorted(scc[by_component], np.arange(scc.max() + 2))
    got = _initial_bounds(product, ds, scc, by_component, starts, candidates)
    coo = graph.tocoo()
    for k, p in enumerate(candidates.tolist()):
        inside = scc[coo.row] == scc[coo.col]
        out_p = coo.data[inside & (coo.row == p)].min()
        in_p = coo.data[inside & (coo.col == p)].min()
        want = max(ds[p], ds[scc == scc[p]].min() + out_p + in_p)
        assert got[k] == want


@given(random_products(max_vertices=7, max_states=4))
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_components_searched_only_where_the_automaton_cycles_are_those_of_the_whole_product(case):
    """The components computed on the states whose automaton state lies on an accepting cycle of B are
    the product's own there, and they hold every candidate with its whole component; B's components are
    those of the closure of its moves (brute force)."""
    from ltlplan.planning.product import automaton_components
    from ltlplan.planning.search import _cyclic_components

    used = case[5]
    # Brute force on B: q reaches q2 in one or more moves on the table's letters.
    step = used.any(axis=0)
    Q = step.shape[0]
    reach = step.copy()
    for _ in range(Q):
        reach = reach | ((reach.astype(int) @ step.astype(int)) > 0)
    moves = np.zeros((len(used), Q, Q), dtype=np.int64)
    counts = used.sum(axis=2)
    for letter, q in np.ndindex(len(used), Q):
        targets = np.flatnonzero(used[letter, q])
        moves[letter, q, :len(targets)] = targets
    b = automaton_components(moves, counts)
    for q, q2 in np.ndindex(Q, Q):
        # One cyclic component: each reaches the other (q = q2: q lies on a cycle).
        assert (b[q] >= 0 and b[q] == b[q2]) == bool(reach[q, q2] and reach[q2, q])
    product, full, candidates = _product_and_candidates(case)
    if product.num_states == 0:
        return
    assert np.array_equal(product.automaton_components, b)
    ours, searched = _cyclic_components(product)
    labelled = np.flatnonzero(ours >= 0)
    if searched is not None:                  # the subgraph induced by the states it searched
        b_of = product.automaton_components[product.automaton_states]
        members = np.flatnonzero(np.isin(b_of, b_of[product.accepting & (b_of >= 0)]) & (b_of >= 0))
        want = product.graph[members][:, members]
        assert searched.shape == want.shape and (searched != want).nnz == 0
        assert np.array_equal(searched.indptr, want.indptr) and np.array_equal(searched.indices, want.indices)
    same_ours = ours[labelled][:, None] == ours[labelled][None, :]
    same_full = full[labelled][:, None] == full[labelled][None, :]
    assert np.array_equal(same_ours, same_full)
    for p in candidates.tolist():
        assert np.all(ours[full == full[p]] >= 0)


# -- the compiled Dijkstra against scipy's -----------------------------------------------------------------


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 40), density=st.floats(0.0, 0.4), integer_weights=st.booleans(),
       stops=st.integers(0, 5), limit_quantile=st.sampled_from([None, 0.0, 0.5, 1.0]),
       seed=st.integers(0, 2**32 - 1))
def test_a_search_stopped_and_resumed_is_one_search(n, density, integer_weights, stops, limit_quantile,
                                                     seed):
    """A search stopped at chosen states, then finished within a limit, gives the distances of one
    uninterrupted search with that limit and a shortest-path tree (both variants), and stops at the
    nearest of the chosen states, settled."""
    import scipy.sparse as sp

    from ltlplan import _jit
    from ltlplan.planning import _kernels

    rng = np.random.default_rng(seed)
    mask = rng.random((n, n)) < density
    weights = rng.integers(1, 4, (n, n)).astype(float) if integer_weights else rng.random((n, n)) + 0.01
    rows, cols = np.nonzero(mask)
    graph = sp.csr_matrix((weights[rows, cols], (rows, cols)), shape=(n, n))
    graph.sort_indices()
    start = rng.choice(n, size=min(2, n), replace=False).astype(np.int64)
    full = csgraph.dijkstra(graph, indices=start, min_only=True)
    limit = np.inf if limit_quantile is None else float(np.quantile(full[np.isfinite(full)], limit_quantile))
    stop = np.zeros(n, dtype=np.bool_)
    stop[rng.choice(n, size=min(stops, n), replace=False)] = True
    one, one_pred = _kernels._search_plain.python(graph.indptr, graph.indices, graph.data, start,
                                                  np.zeros(len(start)), limit, True)
    for small in (10**18, 0):                              # every loop as Python, then compiled
        with pytest.MonkeyPatch.context() as m:
            m.setattr(_jit, "SMALL", small)
            m.setattr(_jit, "COMPILED_ONCE_LOADED", False)
            m.setattr(_jit, "PYTHON_BUDGET", float("inf"))
            search = _kernels.SearchInProgress(graph.indptr, graph.indices, graph.data, start,
                                               np.zeros(len(start)), True)
            u = search.until(stop)
            if stop[np.isfinite(full)].any():
                assert stop[u] and search.dist[u] == full[stop].min()
            else:
                assert u == -1
            dist, pred = search.finish(limit)
        np.testing.assert_array_equal(dist, one)
        # Predecessors on shortest paths (on ties another one than the one search's may be named).
        assert np.array_equal(pred == _kernels.NO_PREDECESSOR, one_pred == _kernels.NO_PREDECESSOR)
        for v in np.flatnonzero(pred != _kernels.NO_PREDECESSOR):
            assert mask[pred[v], v] and dist[pred[v]] + graph[pred[v], v] == dist[v]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 40), density=st.floats(0.0, 0.4), integer_weights=st.booleans(),
       zero_share=st.floats(0.0, 0.3), sources=st.integers(1, 4),
       limit_quantile=st.sampled_from([None, 0.0, 0.5, 1.0]), seed=st.integers(0, 2**32 - 1))
def test_shortest_paths_equal_scipys_distances_and_give_shortest_path_trees(n, density, integer_weights,
                                                                           zero_share, sources,
                                                                           limit_quantile, seed):
    import scipy.sparse as sp

    from ltlplan.planning import _kernels
    from ltlplan.planning.search import shortest_paths

    rng = np.random.default_rng(seed)
    mask = rng.random((n, n)) < density
    # Small integer weights make ties everywhere; zero-weight edges are allowed (duplicate points).
    weights = rng.integers(1, 4, (n, n)).astype(float) if integer_weights else rng.random((n, n)) + 0.01
    weights[rng.random((n, n)) < zero_share] = 0.0
    rows, cols = np.nonzero(mask)
    graph = sp.csr_matrix((weights[rows, cols], (rows, cols)), shape=(n, n))
    graph.sort_indices()
    start = rng.choice(n, size=min(sources, n), replace=False)
    full = csgraph.dijkstra(graph, indices=start, min_only=True)
    finite = full[np.isfinite(full)]
    limit = np.inf if limit_quantile is None else float(np.quantile(finite, limit_quantile))
    expected = csgraph.dijkstra(graph, indices=start, min_only=True, limit=limit)
    for kernel in (_kernels._search_prefetching, _kernels._search_plain):
        dist, pred = kernel(graph.indptr, graph.indices, graph.data, start.astype(np.int64),
                            np.zeros(len(start)), limit, True)
        np.testing.assert_array_equal(dist, expected)
        # Every predecessor is an edge on a shortest path; sources and unreached states have none.
        reached = np.flatnonzero(np.isfinite(dist) & (pred != _kernels.NO_PREDECESSOR))
        assert set(np.flatnonzero(np.isfinite(dist))) == set(reached) | set(start.tolist())
        assert (pred[start] == _kernels.NO_PREDECESSOR).all()
        for v in reached:
            u = pred[v]
            assert dist[u] + graph[u, v] == dist[v] and mask[u, v]
    np.testing.assert_array_equal(shortest_paths(graph, start, limit=limit)[0], expected)
    # Start distances: the same as a virtual source joined to each start state by an edge of that weight.
    offsets = rng.random(len(start)) * 2
    joined = sp.csr_matrix((np.concatenate([graph.data, offsets]),
                            np.concatenate([graph.indices, start]),
                            np.concatenate([graph.indptr, [graph.nnz + len(start)]])), shape=(n + 1, n + 1))
    via_source = csgraph.dijkstra(joined, indices=n, limit=limit)[:n]
    np.testing.assert_array_equal(shortest_paths(graph, start, start=offsets, limit=limit)[0], via_source)
