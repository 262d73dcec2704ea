"""Ragged ranges: the one vectorized expansion of "for each row, a run of consecutive indices", and the
one sort of an edge list into such rows (:func:`sorted_rows`).

Many steps of ltlplan gather a variable number of entries per row without a Python loop: the entries of
some rows of a CSR matrix, the candidate pieces of each segment, the moves an automaton allows on each
edge. All of them are the same operation, written once here: given per-row starts and counts, return the
owner row of each expanded entry and the entry's index, ``start[row] + 0, 1, ..., count[row] - 1``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def ranges(starts: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Expand per-row runs of indices.

    Parameters
    ----------
    starts, counts : array_like of int, shape (k,)
        Row ``i`` stands for the indices ``starts[i], ..., starts[i] + counts[i] - 1``; ``counts >= 0``.

    Returns
    -------
    owner : ndarray of intp, shape (counts.sum(),)
        The row of each expanded index, non-decreasing.
    index : ndarray of intp, shape (counts.sum(),)
        The expanded indices, row after row.

    Examples
    --------
    >>> owner, index = ranges([10, 0, 5], [2, 0, 3])
    >>> owner.tolist(), index.tolist()
    ([0, 0, 2, 2, 2], [10, 11, 5, 6, 7])
    """
    starts = np.asarray(starts, dtype=np.intp)
    counts = np.asarray(counts, dtype=np.intp)
    owner = np.repeat(np.arange(counts.size, dtype=np.intp), counts)
    within = np.arange(owner.size, dtype=np.intp) - np.repeat(np.cumsum(counts) - counts, counts)
    return owner, starts[owner] + within


def csr_row_entries(matrix: sp.csr_matrix | sp.csr_array, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions in ``matrix.indices``/``matrix.data`` of every entry of the given rows, with their rows.

    Parameters
    ----------
    matrix : scipy CSR matrix or array
    rows : array_like of int
        Row numbers, in any order, repeats allowed.

    Returns
    -------
    row : ndarray of intp
        For each entry, the row it belongs to (taken from ``rows``), in the order of ``rows``.
    position : ndarray of intp
        Its position: ``matrix.indices[position]`` are the columns, ``matrix.data[position]`` the values.

    Examples
    --------
    >>> import scipy.sparse as sp
    >>> m = sp.csr_matrix([[0, 1, 2], [0, 0, 0], [3, 0, 4]])
    >>> row, pos = csr_row_entries(m, [2, 0])
    >>> row.tolist(), m.indices[pos].tolist(), m.data[pos].tolist()
    ([2, 2, 0, 0], [0, 2, 1, 2], [3, 4, 1, 2])
    """
    rows = np.asarray(rows, dtype=np.intp)
    indptr = matrix.indptr
    owner, position = ranges(indptr[rows], indptr[rows + 1] - indptr[rows])
    return rows[owner], position


def sorted_rows(n: int, tails: np.ndarray, heads: np.ndarray, values: np.ndarray | None = None, *,
                both_directions: bool = False, index_dtype: type = np.intp
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sort an edge list into CSR rows: rows by tail, heads increasing within a row (compiled, linear).

    Parameters
    ----------
    n
        Number of vertices (rows).
    tails, heads : array_like of int, shape (m,)
        The edges ``tails[e] → heads[e]``, vertices in ``0 .. n-1``.
    values : array_like, shape (m,), optional
        A value per edge (a weight), carried along; None: zeros.
    both_directions
        Also add ``heads[e] → tails[e]`` with the same value (an undirected edge list).
    index_dtype
        The dtype of the returned heads.

    Returns
    -------
    ptr : ndarray of int64, shape (n + 1,)
        The edges out of vertex v are entries ``ptr[v] .. ptr[v+1]-1``.
    heads, values : ndarrays, shape (m,) or (2m,)
        The rows' heads (increasing within each row) and values.

    Examples
    --------
    >>> ptr, heads, values = sorted_rows(3, [2, 0, 0], [0, 2, 1], [5.0, 6.0, 7.0])
    >>> ptr.tolist(), heads.tolist(), values.tolist()
    ([0, 2, 2, 3], [1, 2, 0], [7.0, 6.0, 5.0])
    """
    from ltlplan import _ragged_kernels

    tails = np.ascontiguousarray(tails, dtype=np.int64)
    heads = np.ascontiguousarray(heads, dtype=np.int64)
    values = np.zeros(len(tails)) if values is None else np.ascontiguousarray(values)
    return _ragged_kernels.sorted_rows(int(n), tails, heads, values, bool(both_directions),
                                       np.zeros(0, dtype=index_dtype))
