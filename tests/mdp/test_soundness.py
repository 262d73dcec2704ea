"""Soundness guards of the reachability solver: malformed rows refused, the policy's own bound (§6)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from ltlplan.errors import InputError
from ltlplan.mdp.reachability import max_reachability


def _policy_value(P: sp.csr_matrix, row_start: np.ndarray, choice: np.ndarray, target: np.ndarray,
                  avoid: np.ndarray) -> np.ndarray:
    """Exact value of a memoryless policy by a dense linear solve (an independent reference)."""
    S = target.size
    free = ~target & ~avoid & (choice >= 0)
    rows = row_start[:-1] + np.maximum(choice, 0)
    M = P[rows].toarray()
    x = np.zeros(S)
    x[target] = 1.0
    idx = np.flatnonzero(free)
    A = np.eye(idx.size) - M[np.ix_(idx, idx)]
    b = M[np.ix_(idx, np.flatnonzero(target))].sum(axis=1)
    x[idx] = np.linalg.solve(A, b)
    return x


def test_row_of_explicit_zeros_is_refused():
    P = sp.csr_matrix((np.array([0.0, 1.0, 1.0]), np.array([0, 1, 1]), np.array([0, 1, 2, 3])), shape=(3, 2))
    with pytest.raises(InputError, match="no successor"):
        max_reachability(P, np.array([0, 2, 3]), np.array([False, True]))


def test_substochastic_row_is_refused():
    P = sp.csr_matrix(np.array([[0.3, 0.3], [0.0, 1.0]]))
    with pytest.raises(InputError, match="sums to"):
        max_reachability(P, np.array([0, 1, 2]), np.array([False, True]))


@pytest.mark.parametrize("method", ["vi", "interval", "lp"])
def test_policy_lower_bounds_the_policys_exact_value(method):
    """On random MDPs the recorded policy bound never exceeds the chosen policy's exact value."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        S, k = 12, 3
        dense = rng.random((S * k, S)) * (rng.random((S * k, S)) < 0.3)
        dense[np.arange(S * k), np.repeat(np.arange(S), k)] += 0.2 * rng.random(S * k)  # stay-in-place mass
        dense /= dense.sum(axis=1, keepdims=True)
        P = sp.csr_matrix(dense)
        row_start = np.arange(0, S * k + 1, k)
        target = np.zeros(S, dtype=bool)
        target[0] = True
        avoid = np.zeros(S, dtype=bool)
        avoid[1] = True
        r = max_reachability(P, row_start, target, avoid=avoid, method=method)
        exact = _policy_value(P, row_start, r.choice, target, avoid)
        assert r.policy_lower is not None and np.all(r.policy_lower <= exact + 1e-12)
        assert r.policy_gap <= r.epsilon + 1e-12
        assert np.all(r.lower <= exact + 2 * r.epsilon + 1e-12)


# ---------------------------------------------------------------------------------------------------------
# The compiled pieces of the numerical solve, each against a plain reference


def _random_chain(rng: np.random.Generator, n: int, blocks: int, leak: float = 0.2) -> sp.csr_matrix:
    """A substochastic chain on n states: ``blocks`` groups, each a cycle (one strongly connected
    component, possibly large), plus random entries toward lower groups and ``leak`` of mass lost."""
    group = np.sort(rng.integers(0, blocks, size=n))
    rows, cols, vals = [], [], []
    for s in range(n):
        same = np.flatnonzero(group == group[s])
        lower = np.flatnonzero(group < group[s])
        succ = [same[(np.searchsorted(same, s) + 1) % same.size]]
        succ += list(rng.choice(same, size=min(2, same.size)))
        if lower.size:
            succ += list(rng.choice(lower, size=min(3, lower.size)))
        w = rng.random(len(succ))
        w *= (1.0 - leak * rng.random()) / w.sum()
        rows += [s] * len(succ)
        cols += succ
        vals += list(w)
    A = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    A.sum_duplicates()
    perm = rng.permutation(n)
    return sp.csr_matrix(A[perm][:, perm])


@pytest.mark.parametrize("n, blocks, work, lu", [
    (1, 1, 5e7, False), (40, 40, 5e7, False), (60, 7, 5e7, False), (300, 2, 5e7, False),
    (600, 1, 5e7, True), (60, 7, 10.0, True)])
def test_chain_solve_equals_a_dense_solve(monkeypatch, n, blocks, work, lu):
    """Component by component, or through SuperLU where a component is over the dense limit (600 states)
    or the elimination over its budget: the same solution as numpy's dense solve, with two right-hand
    sides."""
    from ltlplan.mdp import reachability

    calls = []
    splu = reachability.sla.splu
    monkeypatch.setattr(reachability.sla, "splu", lambda *a, **k: calls.append(1) or splu(*a, **k))
    monkeypatch.setattr(reachability, "_DENSE_WORK", work)
    rng = np.random.default_rng(n * 7 + blocks)
    A = _random_chain(rng, n, blocks)
    rhs = rng.random((n, 2))
    ref = np.linalg.solve(np.eye(n) - A.toarray(), rhs)
    x = reachability._solve_chain(A, rhs)
    assert x.shape == (n, 2)
    assert np.allclose(x, ref, rtol=1e-10, atol=1e-12)
    assert np.allclose(reachability._solve_chain(A, rhs[:, 0]), ref[:, 0], rtol=1e-10, atol=1e-12)
    assert bool(calls) == lu


def test_chain_solve_kernel_statuses():
    """The kernel solves only what it can vouch for: components in scipy's sinks-first order and no
    larger than the dense limit (else status 1, for SuperLU), and stops at an exact zero pivot (status 2)."""
    import scipy.sparse.csgraph as csgraph

    from ltlplan.mdp import _solve_kernels as _kernels

    rng = np.random.default_rng(3)
    A = _random_chain(rng, 80, 10)
    rhs = rng.random((80, 1))
    k, label = csgraph.connected_components(A, directed=True, connection="strong")
    x, status = _kernels.chain_solve(A.indptr, A.indices, A.data, rhs, label, k, 128)
    assert status == 0    # scipy's numbering is sinks first; the fast path depends on it
    assert np.allclose(x, np.linalg.solve(np.eye(80) - A.toarray(), rhs), rtol=1e-10, atol=1e-12)
    _, status = _kernels.chain_solve(A.indptr, A.indices, A.data, rhs, k - 1 - label, k, 128)
    assert status == 1    # sources first: an entry leads to an unsolved component
    _, status = _kernels.chain_solve(A.indptr, A.indices, A.data, rhs, label, k, 1)
    assert k < 80 and status == 1    # a component over the limit
    for dense in (np.array([[1.0]]), np.array([[0.0, 1.0], [1.0, 0.0]])):
        S = sp.csr_matrix(dense)
        k, label = csgraph.connected_components(S, directed=True, connection="strong")
        _, status = _kernels.chain_solve(S.indptr, S.indices, S.data, np.ones((S.shape[0], 1)), label, k, 128)
        assert status == 2    # a closed class: I - A is singular


def test_group_best_is_numpys_product_and_first_argmax():
    """The fused pass gives the bits of ``A @ x + b``, its first maximal row per group and Q at sigma."""
    from ltlplan.mdp import _solve_kernels as _kernels

    rng = np.random.default_rng(5)
    sizes = rng.integers(1, 5, size=200)
    group = np.concatenate([[0], np.cumsum(sizes)])
    A = sp.random(int(group[-1]), 150, density=0.05, random_state=6, format="csr")
    A.data = np.round(A.data, 1)          # ties between rows
    x = np.round(rng.random(150), 1)
    b = np.round(rng.random(A.shape[0]), 1)
    sigma = group[:-1] + rng.integers(0, sizes)
    best, arg, current = _kernels.group_best(A.indptr, A.indices, A.data, b, group, x, sigma)
    Q = A @ x + b
    for c in range(sizes.size):
        block = Q[group[c]:group[c + 1]]
        assert best[c] == block.max() and arg[c] == group[c] + int(np.argmax(block))
    assert np.array_equal(current, Q[sigma])


def test_sub_rows_is_the_maybe_states_sub_mdp():
    """One pass builds the maybe-states' local MDP: the rows, the entries among them, the one-step
    probability into Q^yes and the exits, as slicing the matrix gives them."""
    from ltlplan.mdp import _graph_kernels as _kernels

    rng = np.random.default_rng(8)
    S, k = 60, 3
    P = sp.random(S * k, S, density=0.08, random_state=9, format="csr")
    P = sp.csr_matrix(P + sp.csr_matrix((np.ones(S * k), (np.arange(S * k), rng.integers(0, S, S * k)))))
    row_start = np.arange(0, S * k + 1, k)
    maybe = rng.random(S) < 0.5
    yes = ~maybe & (rng.random(S) < 0.5)
    states = np.flatnonzero(maybe)
    local = np.full(S, -1)
    local[states] = np.arange(states.size)
    rows, group, row_local, indptr, indices, data, b, exits = _kernels.sub_rows(
        P.indptr, P.indices, P.data, row_start, states, local, yes, np.int32)
    expect_rows = (states[:, None] * k + np.arange(k)).ravel()
    assert np.array_equal(rows, expect_rows) and np.array_equal(group, np.arange(0, rows.size + 1, k))
    assert np.array_equal(row_local, np.repeat(np.arange(states.size), k))
    Pm = P[rows].toarray()
    A = sp.csr_matrix((data, indices, indptr), shape=(rows.size, states.size)).toarray()
    assert np.array_equal(A, Pm[:, states])
    assert np.allclose(b, Pm[:, yes].sum(axis=1), rtol=0, atol=1e-15)
    assert np.array_equal(exits, (Pm[:, ~maybe] > 0).any(axis=1))


def test_chain_solve_takes_large_components_one_at_a_time(monkeypatch):
    """A component over the dense limit is factorized alone (SuperLU on its own block, its references
    outside already solved) and the kernel resumes after it: the solution is numpy's dense one."""
    from ltlplan.mdp import reachability

    sizes = []
    splu = reachability.sla.splu
    monkeypatch.setattr(reachability.sla, "splu", lambda M, **k: sizes.append(M.shape[0]) or splu(M, **k))
    monkeypatch.setattr(reachability, "_DENSE_BLOCK", 16)
    rng = np.random.default_rng(11)
    A = _random_chain(rng, 240, 6)          # components of about 40 states, over the limit of 16
    rhs = rng.random((240, 2))
    x = reachability._solve_chain(A, rhs)
    assert np.allclose(x, np.linalg.solve(np.eye(240) - A.toarray(), rhs), rtol=1e-10, atol=1e-12)
    assert sizes and max(sizes) < 240     # blocks, never the whole system
