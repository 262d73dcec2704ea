"""Full LTL on the grid MDP: the product with a deterministic parity automaton and its solution.

[PPFM §5.2] solves ``Pmax[phi]`` for reach-avoid formulas by plain reachability. For any LTL formula the
standard route (Baier & Katoen, *Principles of Model Checking*, ch. 10: ω-regular properties of MDPs
via deterministic automata and accepting end components) is:

1. translate ``phi`` to a complete deterministic parity automaton A (``automaton.parity_automaton``,
   "parity min even": a run is accepting iff the least priority seen infinitely often is even);
2. build the product MDP M × A, whose state ``(s, q)`` is a cell and the automaton state after reading
   that cell's label ([spec §4]: the automaton reads every visited cell, the start cell included);
3. find the *accepting end components*: for each even priority ``k`` the maximal end components of the
   sub-MDP on the states of priority ``>= k`` that contain a state of priority ``k``
   (:func:`ltlplan.mdp.end_components.accepting_end_components`, which argues why reaching them is
   exactly satisfying ``phi``);
4. ``Pmax[phi]`` from ``(s, q)`` is the maximal probability of reaching their union, computed with the
   sound reachability solver of :mod:`ltlplan.mdp.reachability` (same error guarantee, [spec §6]);
5. the policy is finite-memory with the automaton as memory: the reachability choice outside the
   accepting end components, and inside one an action that stays in it and walks down the attractor layers
   towards its priority-``k`` states, so that they are seen infinitely often and nothing below ``k`` ever is.

This module returns arrays (:class:`ProductMDP`, :class:`LTLSolution`); :mod:`ltlplan.mdp.policy` turns
them into a :class:`~ltlplan.mdp.policy.Policy`. :func:`product_arrays` is the array core,
:func:`product_mdp` the one entry from a grid MDP and an automaton (it estimates the product's size first,
[spec §10]). Everything here is array code on scipy CSR matrices in the row-group layout of
:mod:`ltlplan.mdp.reachability`:
``A`` consecutive rows per state, row ``p * A + a`` is action ``a`` of product state ``p``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from ltlplan.mdp import reachability as solvers
from ltlplan.mdp.end_components import AcceptingEndComponents, accepting_end_components
from ltlplan.mdp.reachability import BYTES_PER_TRANSITION
from ltlplan.sizing import check_memory

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ltlplan.automata import ParityAutomaton
    from ltlplan.mdp.grid import GridMDP

# Bytes per (cell, automaton state) pair of the reachability search: ``seen`` (1), ``stamp`` (8) and
# ``flat_index`` (8), plus the frontier's share.
_SEARCH_BYTES = 24
_ADVICE = "use a larger cell or a formula with a smaller automaton"
# Measured like BYTES_PER_TRANSITION, on the product of ``G F goal1 & G F free & G !obstacle`` (4 automaton
# states): 146 B per product transition at 200 x 200 cells, 116 B at 400 x 400; the same constant serves.


# --------------------------------------------------------------------------------------------------------
# Product MDP
# --------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ProductMDP:
    """The reachable part of the product M × A of an MDP and a deterministic automaton ([PPFM §5.2]).

    Product states are numbered in increasing order of ``cell * num_memory + memory``.

    Attributes
    ----------
    transitions
        CSR (N * A, N): row ``p * A + a`` is the distribution of action ``a`` in product state ``p``.
    row_start
        (N + 1,) int: ``arange(N + 1) * A``, the row groups for
        :func:`~ltlplan.mdp.reachability.max_reachability`.
    cell, memory
        (N,) int: the MDP state ``s`` and automaton state ``q`` of each product state.
    priority
        (N,) int: the automaton priority of ``memory`` (parity min even); zeros for a plain automaton.
    start
        (S,) int: the product state of each cell taken as start, ``(s, δ(q_init, K(s)))``.
    index
        (Q, S) int: product state of ``(q, s)``, ``-1`` where that pair is unreachable from every start.
    num_actions
        A, actions per state.
    """

    transitions: sp.csr_matrix
    row_start: np.ndarray
    cell: np.ndarray
    memory: np.ndarray
    priority: np.ndarray
    start: np.ndarray
    index: np.ndarray
    num_actions: int

    @property
    def num_states(self) -> int:
        """N, the number of reachable product states."""
        return int(self.cell.shape[0])

    @property
    def num_cells(self) -> int:
        """S, the number of MDP states."""
        return int(self.index.shape[1])

    @property
    def num_memory(self) -> int:
        """Q, the number of automaton states."""
        return int(self.index.shape[0])


def product_arrays(
    transitions: sp.csr_matrix,
    label_index: np.ndarray,
    successors: np.ndarray,
    initial_memory: int,
    *,
    priority: np.ndarray | None = None,
    num_actions: int = 4,
) -> ProductMDP:
    """Return the part of M × A reachable from every cell's start pair ([PPFM §5.2]; [spec §4, §6]).

    The automaton reads the label of every visited cell, the start cell included: a run starting in
    cell ``s`` begins in ``(s, δ(q_init, K(s)))``, and from ``(s, q)`` action ``a`` moves to ``s2`` with
    ``P(s, a, s2)`` and the automaton to ``δ(q, K(s2))``. Every cell's start pair is a root ([spec §6]
    reports a value for every cell as start), so ``Policy.values_grid`` is defined everywhere.

    Parameters
    ----------
    transitions
        CSR (S * A, S) of the MDP: row ``s * A + a`` is action ``a`` of state ``s``.
    label_index
        (S,) int: the label set of each state, a column of ``successors``.
    successors
        (L, Q) int: ``successors[l, q]``, the automaton's unique successor of ``q`` reading label set ``l``.
    initial_memory
        The automaton's initial state (before it has read anything).
    priority
        (Q,) int automaton priorities, or None (all 0).
    num_actions
        A, the number of rows per MDP state.

    Returns
    -------
    ProductMDP

    Raises
    ------
    JobTooLargeError
        Before the search (cells × automaton states) and before the product's transitions are built, when
        they and their solution would not fit in memory ([spec §10]; parameter ``cell``).

    Examples
    --------
    Two cells, each action moving to the other one; the automaton counts the visits to cell 1 modulo 2.

    >>> import numpy as np, scipy.sparse as sp
    >>> P = sp.csr_matrix(np.array([[0., 1.], [1., 0.]]))
    >>> product = product_arrays(P, np.array([0, 1]), np.array([[0, 1], [1, 0]]), 0, num_actions=1)
    >>> product.num_states, product.cell.tolist(), product.memory.tolist()
    (4, [0, 0, 1, 1], [0, 1, 0, 1])
    """
    transitions = sp.csr_matrix(transitions, copy=True)
    transitions.sum_duplicates()
    transitions.eliminate_zeros()  # an explicit zero is no successor
    label_index = np.asarray(label_index, dtype=np.int64)
    successors = np.asarray(successors, dtype=np.int64)
    num_cells = int(label_index.shape[0])
    num_memory = int(successors.shape[1])
    if transitions.shape != (num_cells * num_actions, num_cells):
        raise ValueError(f"transitions must have shape ({num_cells * num_actions}, {num_cells}), "
                         f"not {transitions.shape}")
    priority = np.zeros(num_memory, dtype=np.int64) if priority is None else np.asarray(priority, np.int64)

    # [spec §10]: the search arrays are cells x automaton states, whatever is reachable; check them first.
    check_memory(f"a product of up to {num_cells} cells x {num_memory} automaton states",
                 float(num_cells) * num_memory * _SEARCH_BYTES, parameter="cell", advice=_ADVICE)

    # Breadth-first search over (cell, memory) from every start pair at once (compiled: the automaton is
    # deterministic, so a product successor is determined by the successor cell alone).
    from ltlplan.mdp import _product_kernels

    cells = np.arange(num_cells)
    start_memory = successors[label_index, initial_memory]
    # Its steps: each MDP entry once per automaton state of its source cell (a bound: :mod:`ltlplan._jit`).
    work = float(transitions.nnz + num_cells) * num_memory
    seen = _product_kernels.product_search.run(work, transitions.indptr, transitions.indices, num_actions,
                                               label_index, successors, start_memory, num_memory)

    ids = np.flatnonzero(seen)
    cell, memory = np.divmod(ids, num_memory)
    n = ids.shape[0]
    # The reachable states are known now: the product's transitions are exactly those of their cells.
    cell_entries = transitions.indptr[(cells + 1) * num_actions] - transitions.indptr[cells * num_actions]
    entries = int(cell_entries[cell].sum())
    check_memory(f"a product of {n} states and {float(entries):.3g} transitions",
                 entries * BYTES_PER_TRANSITION, parameter="cell", advice=_ADVICE)
    flat_index = np.full(num_cells * num_memory, -1, dtype=np.int64)
    flat_index[ids] = np.arange(n)
    index_type = np.int32 if max(n * num_actions, entries) < 2**31 - 1 else np.int64
    out_indptr = np.empty(n * num_actions + 1, dtype=index_type)
    out_indices = np.empty(entries, dtype=index_type)
    out_data = np.empty(entries)
    _product_kernels.product_transitions(transitions.indptr, transitions.indices, transitions.data,
                                         num_actions, label_index, successors, cell, memory, flat_index,
                                         num_memory, out_indptr, out_indices, out_data)
    # Product states are ordered cell-major, so the new columns keep each row's column order.
    product = sp.csr_matrix((out_data, out_indices, out_indptr), shape=(n * num_actions, n))
    product.has_sorted_indices = True

    index = flat_index.reshape(num_cells, num_memory).T.copy()
    return ProductMDP(
        transitions=product,
        row_start=np.arange(n + 1, dtype=np.int64) * num_actions,
        cell=cell,
        memory=memory,
        priority=priority[memory],
        start=index[start_memory, cells],
        index=index,
        num_actions=num_actions,
    )


def product_mdp(mdp: GridMDP, automaton: ParityAutomaton) -> ProductMDP:
    """Return the reachable product of a grid MDP and a deterministic parity automaton ([PPFM §5.2]).

    The one object-level entry to :func:`product_arrays`; the automaton reads ``mdp.label_sets``.

    Raises
    ------
    JobTooLargeError
        Before anything is built, when the product's search arrays (``cells × automaton states``) or,
        once the reachable states are counted, the product and its solution would not fit in memory
        ([spec §10]; parameter ``cell``).

    Examples
    --------
    >>> import numpy as np
    >>> from ltlplan.automata import parity_automaton
    >>> from ltlplan.mdp.grid import grid_mdp_from_labels
    >>> mdp = grid_mdp_from_labels(np.array([[0, 1]]), [frozenset({"a"}), frozenset({"b"})])
    >>> product = product_mdp(mdp, parity_automaton("G F a & G F b", mdp.propositions))
    >>> product.num_cells, product.num_states <= product.num_cells * product.num_memory
    (2, True)
    """
    return product_arrays(
        mdp.transitions,
        mdp.label_index,
        automaton.successors_for(mdp.label_sets),
        automaton.initial,
        priority=automaton.priority,
        num_actions=len(mdp.actions),
    )


def universal_memory(successors: np.ndarray, priority: np.ndarray) -> np.ndarray:
    """Return (Q,) bool: automaton states from which every run over the given letters is accepting.

    A run from ``q`` can be rejected iff ``q`` reaches a cycle whose least priority is odd, i.e. a cyclic
    SCC of the states of priority ``>= k`` that holds a state of odd priority ``k``. From the other states
    the formula is already decided ([spec §7]: the policy says ``null`` there).

    Parameters
    ----------
    successors
        (L, Q) int: the automaton's transition table restricted to the letters that occur.
    priority
        (Q,) int.
    """
    successors = np.asarray(successors, dtype=np.int64)
    priority = np.asarray(priority, dtype=np.int64)
    q = successors.shape[1]
    src = np.tile(np.arange(q), successors.shape[0])
    dst = successors.ravel()
    bad = np.zeros(q, dtype=bool)
    for k in np.unique(priority[priority % 2 == 1]):
        keep = (priority[src] >= k) & (priority[dst] >= k)
        graph = sp.csr_matrix((np.ones(int(keep.sum())), (src[keep], dst[keep])), shape=(q, q))
        _, scc = csgraph.connected_components(graph, directed=True, connection="strong")
        looped = np.zeros(q, dtype=bool)
        looped[src[keep & (src == dst)]] = True
        cyclic = (np.bincount(scc, minlength=q)[scc] > 1) | looped
        bad |= cyclic & (priority == k)
    if not bad.any():
        return np.ones(q, dtype=bool)
    reverse = sp.csr_matrix((np.ones(dst.shape[0]), (dst, src)), shape=(q, q))
    reaches_bad = csgraph.dijkstra(reverse, indices=np.flatnonzero(bad), unweighted=True, min_only=True)
    return ~np.isfinite(reaches_bad)


# --------------------------------------------------------------------------------------------------------
# Synthesis
# --------------------------------------------------------------------------------------------------------


@dataclass
class LTLSolution:
    """Everything :func:`solve_product` computes on a product MDP, in product-state arrays ([PPFM §5.2]).

    Attributes
    ----------
    product
        The product MDP.
    accepting
        Its accepting end components and their strategy.
    reachability
        The sound reachability result for ``F accepting.target``.
    values, lower, upper
        (N,) float: the value (midpoint) and its sound bounds.
    choice
        (N,) int: the action (row offset) of the finite-memory policy, ``-1`` where none is needed.
    success, failure
        (N,) bool: inside an accepting end component (or an automaton state that accepts every run), and
        value 0.
    epsilon
        The guaranteed bound on ``|exact - values|``.
    seconds
        Per stage: ``"product"``, ``"mec"``, ``"solve"``.
    """

    product: ProductMDP
    accepting: AcceptingEndComponents
    reachability: solvers.ReachabilityResult
    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    choice: np.ndarray
    success: np.ndarray
    failure: np.ndarray
    epsilon: float
    seconds: dict = field(default_factory=dict)


def solve_product(
    product: ProductMDP,
    *,
    universal: np.ndarray | None = None,
    epsilon: float = 1e-6,
    method: str = "vi",
    seconds: dict | None = None,
) -> LTLSolution:
    """Return ``Pmax[parity]`` at every product state and a memoryless product policy ([PPFM §5.2]).

    Parameters
    ----------
    product
        The product MDP with its priorities.
    universal
        (Q,) bool: automaton states that accept every run (their states need no action), or None.
    epsilon, method
        Passed to :func:`ltlplan.mdp.reachability.max_reachability`.
    seconds
        Timings already measured (``"product"``), extended here.

    Returns
    -------
    LTLSolution
    """
    seconds = dict(seconds or {})
    t0 = time.perf_counter()
    accepting = accepting_end_components(product.transitions, product.row_start, product.priority)
    seconds["mec"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    result = solvers.max_reachability(product.transitions, product.row_start, accepting.target,
                                      epsilon=epsilon, method=method)
    seconds["solve"] = time.perf_counter() - t0

    values = result.values
    lower = result.lower.copy()
    upper = result.upper.copy()
    choice = np.where(accepting.target, accepting.choice, result.choice).astype(np.int64)
    failure = result.prob0.copy()
    choice[failure] = -1
    success = accepting.target.copy()
    if universal is not None:
        decided = np.asarray(universal, dtype=bool)[product.memory]
        success |= decided
        choice[decided] = -1
    return LTLSolution(product=product, accepting=accepting, reachability=result, values=values,
                       lower=lower, upper=upper, choice=choice, success=success, failure=failure,
                       epsilon=float(result.epsilon), seconds=seconds)


def solve_ltl(mdp: GridMDP, automaton: ParityAutomaton, *, epsilon: float = 1e-6,
              method: str = "vi") -> LTLSolution:
    """Return ``Pmax[automaton]`` at every product state of ``mdp`` × ``automaton`` ([PPFM §5.2]).

    Builds the product (:func:`product_mdp`), marks the automaton states from which every run over the
    map's letters accepts (:func:`universal_memory`) and solves (:func:`solve_product`).
    :func:`ltlplan.mdp.policy.synthesize` assembles the :class:`~ltlplan.mdp.policy.Policy` from the result.

    Parameters
    ----------
    mdp
        The grid MDP ([PPFM §5.1]).
    automaton
        A complete deterministic parity automaton over ``mdp.propositions``.
    epsilon, method
        Passed to :func:`ltlplan.mdp.reachability.max_reachability`.

    Returns
    -------
    LTLSolution

    Examples
    --------
    >>> import numpy as np
    >>> from ltlplan.automata import parity_automaton
    >>> from ltlplan.mdp.grid import grid_mdp_from_labels
    >>> mdp = grid_mdp_from_labels(np.array([[0, 1]]), [frozenset({"a"}), frozenset({"b"})])
    >>> solution = solve_ltl(mdp, parity_automaton("G F a & G F b", mdp.propositions))
    >>> float(solution.values[solution.product.start[mdp.initial]])
    1.0
    """
    t0 = time.perf_counter()
    product = product_mdp(mdp, automaton)
    seconds = {"product": time.perf_counter() - t0}
    successors = automaton.successors_for(mdp.label_sets)
    used_letters = np.unique(np.asarray(mdp.label_index))
    universal = universal_memory(successors[used_letters], automaton.priority)
    return solve_product(product, universal=universal, epsilon=epsilon, method=method, seconds=seconds)


def why_zero_on_grid(mdp: GridMDP, formula: str, *, finite: bool = False) -> str | None:
    """None, or why no run of ``mdp`` from q0 can satisfy ``formula``, whatever the policy and the noise.

    Every run reads the labels of cells, starting with q0's ([spec §4]), so when no word over the grid's
    label sets that starts with q0's satisfies the formula (:func:`ltlplan.automata.unsatisfiable_reason`,
    exact), Pmax at q0 is 0 for a reason a user can act on: the formula or the labels, not the noise.
    With ``finite`` (LTLf, [spec §12]) the words are the finite prefixes of the runs.

    Examples
    --------
    >>> from ltlplan.mdp.grid import grid_mdp_from_labels
    >>> mdp = grid_mdp_from_labels(np.array([[0, 1]]), [frozenset({"free"}), frozenset({"goal1"})])
    >>> why_zero_on_grid(mdp, "F goal1") is None, why_zero_on_grid(mdp, "F goal1 & G !goal1")
    (True, "no run can satisfy 'F goal1 & G !goal1' on the grid's labels: the formula has no model at all")
    """
    from ltlplan.automata import unsatisfiable_reason

    present = [mdp.label_sets[k] for k in np.unique(mdp.label_index).tolist()]
    reason = unsatisfiable_reason(formula, present, mdp.label_sets[int(mdp.label_index[mdp.initial])],
                                  start="the start cell", propositions=mdp.propositions, finite=finite)
    return None if reason is None else f"no run can satisfy {formula!r} on the grid's labels: {reason}"
