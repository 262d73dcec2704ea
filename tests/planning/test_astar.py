"""The guided (A*) shortest-path kernel and the position transpose that the lasso search uses.

The search's certificate rests on two facts checked here on random geometric graphs: a guided search
with a consistent potential returns exactly plain Dijkstra's distances (bit for bit) at every state it
keeps, and keeps every state whose distance plus potential is within the key limit; and the transpose's
positions name the forward entry each reverse entry mirrors.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from ltlplan.planning import _kernels
from ltlplan.planning.search import shortest_paths


def geometric_graph(seed: int, n: int = 400, radius: float = 0.12) -> sp.csr_matrix:
    """A directed graph on random points: each pair within ``radius`` one way or both, weight = length."""
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 2))
    i, j = np.nonzero(np.triu(np.linalg.norm(pts[:, None] - pts[None], axis=2) < radius, 1))
    both = rng.random(len(i)) < 0.8
    rows = np.concatenate([i, j[both]])
    cols = np.concatenate([j, i[both]])
    w = np.linalg.norm(pts[rows] - pts[cols], axis=1)
    graph = sp.csr_matrix((w, (rows, cols)), shape=(n, n))
    graph.sort_indices()
    graph.indices = graph.indices.astype(np.int32)
    graph.indptr = graph.indptr.astype(np.int32)
    return graph


@pytest.mark.parametrize("seed", range(6))
def test_transpose_positions_mirror_the_forward_entries(seed):
    graph = geometric_graph(seed)
    n = graph.shape[0]
    tptr, tind, tpos = _kernels.transpose(graph.indptr, graph.indices, n)
    expected = graph.T.tocsr()
    expected.sort_indices()
    assert tptr.tolist() == expected.indptr.tolist()
    assert tind.tolist() == expected.indices.tolist()
    assert np.array_equal(graph.data[tpos], expected.data)
    # Each position names the forward entry (row tind[k], column = the transpose's row).
    rows_of = np.repeat(np.arange(n), np.diff(tptr))
    assert np.array_equal(graph.indices[tpos], rows_of)


@pytest.mark.parametrize("seed", range(6))
def test_guided_search_keeps_exact_distances(seed):
    graph = geometric_graph(seed)
    n = graph.shape[0]
    rng = np.random.default_rng(seed)
    targets = rng.choice(n, 5, replace=False)
    source = int(rng.integers(n))
    # A consistent potential: the distance to the target set (reverse Dijkstra), scaled as the search does.
    to_targets = shortest_paths(graph.T.tocsr(), targets)[0] * (1.0 - 1e-6)
    plain = shortest_paths(graph, source)[0]
    finite = np.isfinite(plain + to_targets)
    if not finite.any():
        pytest.skip("nothing reachable")
    key_limit = float(np.median((plain + to_targets)[finite]))
    guided = shortest_paths(graph, source, potential=to_targets, key_limit=key_limit)[0]
    kept = np.isfinite(guided)
    assert np.array_equal(guided[kept], plain[kept])                  # exact, bit for bit
    assert kept[(plain + to_targets) <= key_limit * (1 - 1e-12)].all()  # and everything within the key
    assert not kept[(plain + to_targets) > key_limit].any()
    # A target search stops with the target's distance final.
    reached = np.flatnonzero(kept & (to_targets == 0))
    for t in reached[:2]:
        d = shortest_paths(graph, source, potential=to_targets, key_limit=key_limit, target=int(t))[0]
        assert d[t] == plain[t]


@pytest.mark.parametrize("seed", range(3))
def test_weights_through_positions_give_the_reverse_distances(seed):
    graph = geometric_graph(seed)
    n = graph.shape[0]
    tptr, tind, tpos = _kernels.transpose(graph.indptr, graph.indices, n)
    reverse = sp.csr_matrix((tpos, tind, tptr), shape=(n, n))
    by_position = shortest_paths(reverse, [0, 1], weights=graph.data)[0]
    direct = shortest_paths(graph.T.tocsr(), [0, 1])[0]
    assert np.array_equal(by_position, direct)
