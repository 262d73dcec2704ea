"""Tests of the sound maximum-reachability solvers ([PPFM §5.2]; [spec §6]): exact answers and Storm."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ltlplan.errors import InputError
from ltlplan.mdp.grid import grid_mdp_from_labels
from ltlplan.mdp.qualitative import max_reach_prob0, max_reach_prob1
from ltlplan.mdp.reachability import max_reachability

stormpy = pytest.importorskip("stormpy")

FREE, OBSTACLE, GOAL = frozenset({"free"}), frozenset({"obstacle"}), frozenset({"goal1"})
SETS = [FREE, OBSTACLE, GOAL]


# ---------------------------------------------------------------------------------------------------------
# Helpers: Storm as the independent reference, models


def storm_check(P: sp.csr_matrix, row_start: np.ndarray, target: np.ndarray, avoid: np.ndarray,
                precision: float = 1e-12):
    """Storm on the same matrix: (sound Pmax[!avoid U target], its graph-based Q^no and Q^yes)."""
    from stormpy.datastructures import BitVector, SparseMatrixBuilder
    from stormpy.models import SparseMdp, SparseModelComponents, StateLabeling

    P = sp.csr_matrix(P)
    P.sort_indices()
    R, S = P.shape
    builder = SparseMatrixBuilder[float](rows=R, columns=S, entries=P.nnz, force_dimensions=True,
                                         has_custom_row_grouping=True, row_groups=S)
    rows = np.repeat(np.arange(R), np.diff(P.indptr))
    builder.add_next_values(rows.tolist(), P.indices.tolist(), P.data.tolist(), row_start[:-1].tolist())
    labeling = StateLabeling(S)
    for name, mask in (("goal", target), ("avoid", avoid), ("init", np.arange(S) == 0)):
        labeling.add_label(name)
        labeling.set_states(name, BitVector(S, np.flatnonzero(mask).tolist()))
    model = SparseMdp(SparseModelComponents(transition_matrix=builder.build(), state_labeling=labeling))
    env = stormpy.environments.sound()
    env.solver().min_max().precision = stormpy.Rational(precision)
    prop = stormpy.parse_properties('Pmax=? [ !"avoid" U "goal" ]')[0]
    result = stormpy.model_checking(model, prop, only_initial_states=False, environment=env)
    no, yes = stormpy.analysis.compute_prob01_states(model, prop)
    prob0, prob1 = np.zeros(S, dtype=bool), np.zeros(S, dtype=bool)
    prob0[list(no)] = True
    prob1[list(yes)] = True
    return np.array(result.get_value_vector()), prob0, prob1


def storm_values(P, row_start, target, avoid) -> np.ndarray:
    return storm_check(P, row_start, target, avoid)[0]


def random_grid(rng: np.random.Generator, nx: int, ny: int, density: float, p_intended: float,
                p_side: float):
    labels = (rng.random((nx, ny)) < density).astype(np.int64)
    labels[rng.integers(nx), rng.integers(ny)] = 2
    mdp = grid_mdp_from_labels(labels, SETS, (0, 0), p_intended=p_intended, p_side=p_side)
    return mdp, mdp.has_label("goal1"), mdp.has_label("obstacle")


def random_mdp(rng: np.random.Generator, S: int, max_actions: int, max_succ: int):
    """A random MDP in the row-group layout: 1..max_actions rows per state, 1..max_succ successors."""
    counts = rng.integers(1, max_actions + 1, size=S)
    row_start = np.concatenate([[0], np.cumsum(counts)])
    R = int(row_start[-1])
    rows, cols, vals = [], [], []
    for r in range(R):  # small models only: a plain loop keeps the reference construction obvious
        k = int(rng.integers(1, max_succ + 1))
        succ = rng.choice(S, size=min(k, S), replace=False)
        w = rng.random(succ.size) + 0.05
        rows += [r] * succ.size
        cols += succ.tolist()
        vals += (w / w.sum()).tolist()
    P = sp.csr_matrix((vals, (rows, cols)), shape=(R, S))
    target = rng.random(S) < 0.15
    avoid = (rng.random(S) < 0.15) & ~target
    return P, row_start, target, avoid


def corridor(length: int, p_intended: float, p_side: float):
    """A 1-cell-wide corridor along x between two obstacle rows; goal at the right end, start at the left."""
    labels = np.ones((length, 3), dtype=np.int64)
    labels[:, 1] = 0
    labels[-1, 1] = 2
    mdp = grid_mdp_from_labels(labels, SETS, (0, 1), p_intended=p_intended, p_side=p_side)
    return mdp, mdp.has_label("goal1"), mdp.has_label("obstacle")


def chain_values(P: sp.csr_matrix, row_start: np.ndarray, choice: np.ndarray, target: np.ndarray,
                 dead: np.ndarray) -> np.ndarray:
    """Exact reach probability of the chain induced by ``choice`` (direct solve, independent code)."""
    rows = row_start[:-1] + np.maximum(choice, 0)
    M = P[rows].tolil()
    absorbing = np.flatnonzero(target | dead | (choice < 0))
    for s in absorbing:
        M.rows[s], M.data[s] = [int(s)], [1.0]
    M = M.tocsr()
    free = np.flatnonzero(~(target | dead | (choice < 0)))
    x = target.astype(float)
    if free.size:
        A = M[free][:, free]
        b = M[free][:, np.flatnonzero(target)] @ np.ones(int(target.sum()))
        x[free] = sla.spsolve((sp.identity(free.size) - A).tocsc(), b)
    return x


# ---------------------------------------------------------------------------------------------------------
# Exact answers


def test_three_by_three_goal_reachable_only_by_a_slip():
    """Goal in the corner, walled off on both sides: only a 0.1 diagonal slip from the centre reaches it.

    Every free cell can walk to the centre without risk, and from there right/up give
    V = 0.1 + 0.1 V, so V = 1/9 at every free cell (hand computation).
    """
    labels = np.zeros((3, 3), dtype=np.int64)
    labels[1, 2] = labels[2, 1] = 1
    labels[2, 2] = 2
    mdp = grid_mdp_from_labels(labels, SETS, (0, 0))
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")
    for method in ("vi", "lp", "interval"):
        r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, method=method)
        free = ~target & ~avoid
        np.testing.assert_allclose(r.values[free], 1 / 9, atol=2 * r.epsilon + 1e-15)
        assert r.epsilon <= 1e-6
        assert (r.values[target] == 1).all() and (r.values[avoid] == 0).all()
        # At the centre the policy must take one of the two slip actions.
        assert mdp.actions[r.choice[mdp.state_index(1, 1)]] in ("right", "up")


@pytest.mark.parametrize("length", [2, 3, 6])
def test_corridor_is_a_power_of_point_nine(length):
    """Each step right along the corridor succeeds with 0.9 (0.05 slips into each wall): V = 0.9**k."""
    mdp, target, avoid = corridor(length + 1, 0.9, 0.05)
    r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid)
    for k in range(length + 1):
        s = mdp.state_index(length - k, 1)
        assert abs(r.values[s] - 0.9**k) <= r.epsilon + 1e-15
        assert r.lower[s] <= 0.9**k + 1e-15 <= r.upper[s] + 2e-15
    assert r.values[mdp.state_index(0, 1)] == pytest.approx(0.9**length, abs=1e-6)


def test_naive_stopping_rule_is_wrong_where_ours_is_within_epsilon():
    """With a large stay-in-place remainder (p_i + 2 p_s < 1) the values creep up by tiny amounts per sweep:
    value iteration stopped at "max change < eps" stops early and wrong; our bound still holds.

    The corridor also has end components (``left`` at the left wall stays put with probability 1).
    Exact answer: each step forward happens before a slip with probability r = p_i / (p_i + 2 p_s).
    """
    p_i, p_s, length, eps = 0.02, 0.001, 12, 1e-6
    mdp, target, avoid = corridor(length + 1, p_i, p_s)
    ratio = p_i / (p_i + 2 * p_s)
    exact = np.zeros(mdp.num_states)
    for k in range(length + 1):
        exact[mdp.state_index(length - k, 1)] = ratio**k

    # Naive value iteration from 0, stopped when no value changes by more than eps in a sweep.
    P, rs = mdp.transitions, mdp.row_start
    x = target.astype(float)
    while True:
        new = np.maximum.reduceat(P @ x, rs[:-1])
        new[target], new[avoid] = 1.0, 0.0
        change = np.max(np.abs(new - x))
        x = new
        if change < eps:
            break
    assert np.max(np.abs(x - exact)) > 10 * eps  # the naive answer is off by far more than eps

    r = max_reachability(P, rs, target, avoid=avoid, epsilon=eps)
    assert np.max(np.abs(r.values - exact)) <= r.epsilon + 1e-15
    assert r.epsilon <= eps
    assert (r.lower <= exact + 1e-15).all() and (exact <= r.upper + 1e-15).all()
    ri = max_reachability(P, rs, target, avoid=avoid, epsilon=eps, method="interval")
    assert np.max(np.abs(ri.values - exact)) <= ri.epsilon + 1e-15 <= eps + 1e-15


def test_end_components_without_exit_to_target_are_prob0_and_with_exit_are_solved():
    """A hand-made MDP: states 0-1 form an end component (a stay-in-place choice each and moves between
    them); state 0 also has a risky exit (target 1/2, sink 1/2). Pmax = 1/2 on {0, 1}."""
    # states: 0, 1, 2 = target, 3 = sink, 4 = isolated loop (prob0)
    P = sp.csr_matrix(np.array([
        [1.0, 0.0, 0.0, 0.0, 0.0],   # 0: stay
        [0.0, 1.0, 0.0, 0.0, 0.0],   # 0: to 1
        [0.0, 0.0, 0.5, 0.5, 0.0],   # 0: exit
        [0.5, 0.5, 0.0, 0.0, 0.0],   # 1: mix
        [0.0, 0.0, 1.0, 0.0, 0.0],   # 2: target loop
        [0.0, 0.0, 0.0, 1.0, 0.0],   # 3: sink loop
        [0.0, 0.0, 0.0, 0.0, 1.0],   # 4: loop
    ]))
    row_start = np.array([0, 3, 4, 5, 6, 7])
    target = np.array([False, False, True, False, False])
    for method in ("vi", "lp", "interval"):
        r = max_reachability(P, row_start, target, method=method)
        np.testing.assert_allclose(r.values, [0.5, 0.5, 1.0, 0.0, 0.0], atol=2 * r.epsilon + 1e-15)
        assert r.prob0.tolist() == [False, False, False, True, True]
        assert r.prob1.tolist() == [False, False, True, False, False]
        assert r.choice[0] == 2  # the exit; staying would never reach the target
        assert r.choice[1] == 0


# ---------------------------------------------------------------------------------------------------------
# Against Storm


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), nx=st.integers(2, 9), ny=st.integers(2, 9),
       density=st.floats(0.0, 0.35),
       # Slips below ~1e-4 can make the policy's expected run length so long (~1e10 steps) that its
       # linear solve cannot certify 1e-6; the result is then sound with a larger, honestly reported
       # epsilon (the two tests after this one). Near 1e-4 the oracle stalls instead: Storm's sound mode
       # (optimistic value iteration) ran for minutes on a 4 x 9 grid at p_intended 0.99990 ("did not
       # terminate after 20 refinements"), so the random draws keep slips of at least 1e-3.
       p_intended=st.one_of(st.floats(0.3, 1.0 - 1e-3), st.just(1.0)),
       side=st.one_of(st.just(0.0), st.just(1.0), st.floats(0.01, 1.0)),
       method=st.sampled_from(["vi", "lp"]))
def test_grid_values_equal_storm(seed, nx, ny, density, p_intended, side, method):
    rng = np.random.default_rng(seed)
    p_side = side * (1.0 - p_intended) / 2.0
    mdp, target, avoid = random_grid(rng, nx, ny, density, p_intended, p_side)
    eps = 1e-6
    r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, epsilon=eps, method=method)
    ref, prob0, prob1 = storm_check(mdp.transitions, mdp.row_start, target, avoid)
    assert r.epsilon <= eps
    assert np.max(np.abs(r.values - ref)) <= 2 * eps
    assert (r.lower <= ref + 1e-9).all() and (ref <= r.upper + 1e-9).all()
    assert np.array_equal(r.prob1, prob1)
    assert np.array_equal(r.prob0, prob0)


def test_long_policy_chains_report_an_honest_epsilon():
    """Slips of 5e-6 (p_intended = 0.99999): the chosen policy's chain runs ~8e10 expected steps, so the
    certificate reaches only a few 1e-6. The reported epsilon is what was certified, and it is sound."""
    rng = np.random.default_rng(1024)
    p_intended = 0.99999
    mdp, target, avoid = random_grid(rng, 7, 8, 0.25, p_intended, (1.0 - p_intended) / 2.0)
    r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, epsilon=1e-6, method="vi")
    ref, prob0, prob1 = storm_check(mdp.transitions, mdp.row_start, target, avoid)
    assert (r.lower <= ref + 1e-9).all() and (ref <= r.upper + 1e-9).all()
    assert np.max(np.abs(r.values - ref)) <= 2 * r.epsilon + 1e-9
    assert r.epsilon < 1e-3
    assert np.array_equal(r.prob1, prob1) and np.array_equal(r.prob0, prob0)


def test_slips_below_rounding_report_an_honest_epsilon():
    """The known limit of the floating-point certificate ([spec §6]): with p_intended = 1 - 1.1e-16 the
    slips (5.6e-17) are far below the checks' 1e-13 slack, and an end component whose exits are such slips
    rounds to a closed loop in the quotient. The solver then cannot certify 1e-6; it must say so (a large
    ``epsilon``), keep Storm's values inside its bounds, and ``synthesize`` must warn, not hide it. (Found
    by the test above; the example is hypothesis's shrunk one.)"""
    from ltlplan.errors import PrecisionWarning
    from ltlplan.mdp.policy import synthesize

    rng = np.random.default_rng(490424)
    p_intended = 0.9999999999999999
    mdp, target, avoid = random_grid(rng, 2, 4, 0.25, p_intended, (1.0 - p_intended) / 2.0)
    r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, epsilon=1e-6, max_sweeps=2000)
    ref, prob0, prob1 = storm_check(mdp.transitions, mdp.row_start, target, avoid)
    assert r.epsilon > 1e-6 and r.epsilon >= 0.5 * float(np.max(r.upper - r.lower))
    assert (r.lower <= ref + 1e-15).all() and (ref <= r.upper + 1e-15).all()
    assert np.array_equal(r.prob1, prob1) and np.array_equal(r.prob0, prob0)
    with pytest.warns(PrecisionWarning, match="certifies the values only within"):
        policy = synthesize(mdp, "!obstacle U goal1")
    assert policy.epsilon >= r.epsilon


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), S=st.integers(2, 25), actions=st.integers(1, 4),
       succ=st.integers(1, 4), method=st.sampled_from(["vi", "lp", "interval"]))
def test_random_mdps_equal_storm(seed, S, actions, succ, method):
    """Generic row groups (as a product MDP has them): values, Q^yes and Q^no equal Storm's."""
    rng = np.random.default_rng(seed)
    P, row_start, target, avoid = random_mdp(rng, S, actions, succ)
    r = max_reachability(P, row_start, target, avoid=avoid, method=method)
    ref, prob0, prob1 = storm_check(P, row_start, target, avoid)
    assert np.max(np.abs(r.values - ref)) <= 2e-6
    assert np.array_equal(r.prob1, prob1) and np.array_equal(r.prob0, prob0)
    assert np.array_equal(max_reach_prob0(P, row_start, target, avoid), prob0)
    assert np.array_equal(max_reach_prob1(P, row_start, target, avoid), prob1)
    # Storm's sound values are exactly 1 and 0 there as well.
    assert (ref[prob1] == 1.0).all() and (ref[prob0] == 0.0).all()


# ---------------------------------------------------------------------------------------------------------
# The policy attains the values


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), S=st.integers(2, 30), actions=st.integers(1, 4),
       succ=st.integers(1, 3))
def test_policy_attains_the_value_and_is_almost_sure_inside_prob1(seed, S, actions, succ):
    rng = np.random.default_rng(seed)
    P, row_start, target, avoid = random_mdp(rng, S, actions, succ)
    r = max_reachability(P, row_start, target, avoid=avoid)
    decided = target | r.prob0
    assert (r.choice[decided] == -1).all()
    assert (r.choice[~decided] >= 0).all()
    assert (r.choice[~decided] < np.diff(row_start)[~decided]).all()
    # Inside Q^yes: the chosen rows stay in Q^yes and the target is reachable from every Q^yes state in
    # the induced chain: a finite chain closed in Q^yes whose every state reaches the absorbing target
    # reaches it almost surely.
    yes = np.flatnonzero(r.prob1 & ~target)
    rows = row_start[yes] + r.choice[yes]
    assert (P[rows][:, ~r.prob1].sum(axis=1) == 0).all()
    chain = P[rows].tocoo()
    G = sp.csr_matrix((np.ones(chain.nnz), (yes[chain.row], chain.col)), shape=(S, S))
    dist = csgraph.shortest_path(G, unweighted=True, directed=True)
    reaches = np.isfinite(dist[:, target]).any(axis=1) if target.any() else np.zeros(S, bool)
    assert reaches[yes].all()
    # Everywhere: the induced chain's exact value equals the reported one.
    exact = chain_values(P, row_start, r.choice, target, r.prob0 | avoid)
    assert np.max(np.abs(exact - r.values)) <= 2 * r.epsilon + 1e-12
    np.testing.assert_allclose(exact[r.prob1], 1.0, atol=1e-9)


def test_policy_on_grid_with_storm_and_exact_chain():
    rng = np.random.default_rng(7)
    labels = (rng.random((30, 24)) < 0.15).astype(np.int64)
    labels[-4:, -4:] = 2
    mdp = grid_mdp_from_labels(labels, SETS, (0, 0))
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")
    r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid)
    exact = chain_values(mdp.transitions, mdp.row_start, r.choice, target, r.prob0 | avoid)
    ref = storm_values(mdp.transitions, mdp.row_start, target, avoid)
    assert np.max(np.abs(exact - ref)) <= 2 * r.epsilon + 1e-12
    assert (r.upper - r.lower).max() <= 2 * r.epsilon + 1e-15
    # Inside Q^yes the induced chain reaches the goal almost surely: its exact value is 1 there.
    assert r.prob1.sum() > 100 and (~r.prob0 & ~r.prob1).sum() > 100
    np.testing.assert_allclose(exact[r.prob1], 1.0, atol=1e-9)


# ---------------------------------------------------------------------------------------------------------
# Interface


def test_result_fields_and_shapes():
    mdp, target, avoid = corridor(5, 0.8, 0.1)
    r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid)
    S = mdp.num_states
    for name in ("lower", "upper", "prob0", "prob1", "choice", "values"):
        assert getattr(r, name).shape == (S,)
    assert r.prob0.dtype == bool and r.prob1.dtype == bool
    assert (r.lower <= r.upper).all()
    assert set(r.seconds) >= {"prob0", "prob1", "solve", "total"}
    assert r.values[target].min() == 1.0 and r.values[avoid].max() == 0.0


@pytest.mark.parametrize("kwargs, match", [
    ({"method": "magic"}, "method"),
    ({"epsilon": 0.0}, "epsilon"),
    ({"epsilon": 0.7}, "epsilon"),
    ({"epsilon": float("nan")}, "epsilon"),
])
def test_bad_solver_arguments(kwargs, match):
    mdp, target, avoid = corridor(3, 0.8, 0.1)
    with pytest.raises(InputError, match=match):
        max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, **kwargs)


def test_bad_mdp_layout():
    P = sp.csr_matrix(np.eye(3))
    with pytest.raises(InputError, match="row_start"):
        max_reachability(P, np.array([0, 1, 1, 3]), np.array([True, False, False]))
    with pytest.raises(InputError, match="one entry per state"):
        max_reachability(P, np.arange(4), np.array([True, False]))
    with pytest.raises(InputError, match="no successor"):
        max_reachability(sp.csr_matrix((3, 3)), np.arange(4), np.array([True, False, False]))


def test_tiny_probabilities_fall_back_on_sound_sweeps():
    """A side slip of 1e-30 makes policy systems singular in floating point; the bounds must still hold."""
    rng = np.random.default_rng(1)
    mdp, target, avoid = random_grid(rng, 9, 9, 0.25, 0.5, 1e-30)
    r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid)
    ref, prob0, prob1 = storm_check(mdp.transitions, mdp.row_start, target, avoid)
    assert r.epsilon <= 1e-6
    assert np.max(np.abs(r.values - ref)) <= 2 * r.epsilon + 1e-9
    assert np.array_equal(r.prob0, prob0) and np.array_equal(r.prob1, prob1)


def _maze_labels(rng: np.random.Generator, rooms: int, pitch: int, wall: int) -> np.ndarray:
    """A recursive-backtracker maze: ``rooms``² rooms, corridors ``pitch - wall`` wide, the goal in the
    last room."""
    n = rooms * pitch
    labels = np.ones((n, n), dtype=np.int64)
    seen = np.zeros((rooms, rooms), dtype=bool)
    w, h = pitch - wall, wall // 2

    def carve(a, b, c, d):
        x0, y0 = min(a, c) * pitch + h, min(b, d) * pitch + h
        labels[x0:max(a, c) * pitch + h + w, y0:max(b, d) * pitch + h + w] = 0

    stack, seen[0, 0] = [(0, 0)], True
    carve(0, 0, 0, 0)
    while stack:
        a, b = stack[-1]
        steps = [(a + dx, b + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))]
        options = [(c, d) for c, d in steps if 0 <= c < rooms and 0 <= d < rooms and not seen[c, d]]
        if not options:
            stack.pop()
            continue
        c, d = options[int(rng.integers(len(options)))]
        seen[c, d] = True
        carve(a, b, c, d)
        stack.append((c, d))
    lo = (rooms - 1) * pitch + h
    labels[lo:lo + w, lo:lo + w] = 2
    return labels


@pytest.mark.parametrize("rooms, pitch, wall", [(6, 4, 2), (5, 5, 2), (8, 3, 1)])
def test_mazes_with_narrow_corridors_equal_storm(rooms, pitch, wall):
    """Corridors 1 to 3 cells wide between walls: values that decay along the passages, large end
    components on open floor (a policy walking inside them); within epsilon of Storm's sound values."""
    labels = _maze_labels(np.random.default_rng(rooms * 10 + pitch), rooms, pitch, wall)
    start = (wall // 2, wall // 2)
    mdp = grid_mdp_from_labels(labels, SETS, start)
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")
    r = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, epsilon=1e-6)
    ref, prob0, prob1 = storm_check(mdp.transitions, mdp.row_start, target, avoid)
    assert r.epsilon <= 1e-6
    assert np.max(np.abs(r.values - ref)) <= 1e-6 + 1e-9
    assert (r.lower <= ref + 1e-9).all() and (ref <= r.upper + 1e-9).all()
    assert np.array_equal(r.prob1, prob1) and np.array_equal(r.prob0, prob0)
    assert 0.0 < r.values[mdp.initial] < 1.0
