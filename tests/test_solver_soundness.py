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
