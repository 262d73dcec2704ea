"""Full LTL on the grid MDP: product with a deterministic parity automaton, end components, policies.

[PPFM §5.2] solves ``Pmax[phi]`` for reach-avoid formulas by plain reachability. For any LTL formula the
standard route (Baier & Katoen, *Principles of Model Checking*, ch. 10: ω-regular properties of MDPs
via deterministic automata and accepting end components) is:

1. translate ``phi`` to a complete deterministic parity automaton A (``automaton.parity_automaton``,
   "parity min even": a run is accepting iff the least priority seen infinitely often is even);
2. build the product MDP M × A, whose state ``(s, q)`` is a cell and the automaton state after reading
   that cell's label ([spec §4]: the automaton reads every visited cell, the start cell included);
3. find the *accepting end components*: for each even priority ``k`` the maximal end components of the
   sub-MDP on the states of priority ``>= k`` that contain a state of priority ``k``;
4. ``Pmax[phi]`` from ``(s, q)`` is the maximal probability of reaching their union, computed with the
   sound reachability solver of :mod:`ltlplan.mdp.reachability` (same error guarantee, [spec §6]);
5. the policy is finite-memory with the automaton as memory: the reachability choice outside the
   accepting end components, and inside one an action that stays in it and walks down the attractor layers
   towards its priority-``k`` states, so that they are seen infinitely often and nothing below ``k`` ever is.

Everything here is array code on scipy CSR matrices in the row-group layout of
:mod:`ltlplan.mdp.reachability`:
``A`` consecutive rows per state, row ``p * A + a`` is action ``a`` of product state ``p``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

from ltlplan.automata import ParityAutomaton, parity_automaton
from ltlplan.mdp import reachability as solvers
from ltlplan.mdp.reachability import EndComponents, _row_states, maximal_end_components  # noqa: F401 (re-exported)

if TYPE_CHECKING:  # pragma: no cover - typing only; policy imports this module lazily
    from ltlplan.mdp.grid import GridMDP
    from ltlplan.mdp.policy import Policy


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


def _successor_graph(transitions: sp.csr_matrix, num_states: int, num_actions: int) -> sp.csr_matrix:
    """(S, S) CSR pattern: s → s2 when some action of s reaches s2 with positive probability."""
    coo = transitions.tocoo()
    keep = coo.data > 0
    graph = sp.csr_matrix(
        (np.ones(int(keep.sum()), dtype=np.int8), (coo.row[keep] // num_actions, coo.col[keep])),
        shape=(num_states, num_states),
    )
    graph.sum_duplicates()
    return graph


def _gather_rows(indptr: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions of the entries of CSR ``rows`` (and the owner of each) without a loop over rows."""
    counts = indptr[rows + 1] - indptr[rows]
    owner = np.repeat(np.arange(rows.shape[0]), counts)
    offsets = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    return indptr[rows][owner] + offsets, owner


def build_product(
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

    # Breadth-first search over (cell, memory) from every start pair at once, one layer per round: the
    # automaton is deterministic, so a product successor is determined by the successor cell alone.
    graph = _successor_graph(transitions, num_cells, num_actions)
    cells = np.arange(num_cells)
    start_memory = successors[label_index, initial_memory]
    seen = np.zeros(num_cells * num_memory, dtype=bool)
    stamp = np.zeros(num_cells * num_memory, dtype=np.int64)
    frontier = cells * num_memory + start_memory  # one start pair per cell, all distinct
    seen[frontier] = True
    while frontier.size:
        src_cell, src_memory = np.divmod(frontier, num_memory)
        positions, owner = _gather_rows(graph.indptr, src_cell)
        dst_cell = graph.indices[positions]
        dst = dst_cell * num_memory + successors[label_index[dst_cell], src_memory[owner]]
        dst = dst[~seen[dst]]
        stamp[dst] = np.arange(dst.shape[0])  # one copy of each new pair: the last write wins
        frontier = dst[stamp[dst] == np.arange(dst.shape[0])]
        seen[frontier] = True

    ids = np.flatnonzero(seen)
    cell, memory = np.divmod(ids, num_memory)
    n = ids.shape[0]
    flat_index = np.full(num_cells * num_memory, -1, dtype=np.int64)
    flat_index[ids] = np.arange(n)

    rows = (cell[:, None] * num_actions + np.arange(num_actions)).ravel()
    sub = transitions[rows]
    row_owner = np.repeat(np.arange(n * num_actions), np.diff(sub.indptr)) // num_actions
    dst_cell = sub.indices
    columns = flat_index[dst_cell * num_memory + successors[label_index[dst_cell], memory[row_owner]]]
    # Product states are ordered cell-major, so the new columns keep each row's column order.
    product = sp.csr_matrix((sub.data, columns, sub.indptr), shape=(n * num_actions, n))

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

    See :func:`build_product`; the automaton reads ``mdp.label_sets``.
    """
    return build_product(
        mdp.transitions,
        mdp.label_index,
        automaton.successors_for(mdp.label_sets),
        automaton.initial,
        priority=automaton.priority,
        num_actions=len(mdp.actions),
    )


# --------------------------------------------------------------------------------------------------------
# End components
# --------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class AcceptingEndComponents:
    """The accepting end components of a parity product and a strategy winning inside them ([PPFM §5.2]).

    Attributes
    ----------
    target
        (N,) bool: union of the accepting MECs; ``Pmax[phi] = Pmax[F target]``.
    level
        (N,) int: the even priority ``k`` whose accepting MEC the state is in (the smallest such), else -1.
    component
        (N,) int: that MEC, numbered over all levels, else -1.
    choice
        (N,) int: the row offset of the end-component action (stays in the MEC and moves one attractor
        layer closer to its priority-``k`` states; any staying action on those states), else -1.
    distance
        (N,) int: the attractor layer (steps to a priority-``k`` state of the MEC), else -1.
    """

    target: np.ndarray
    level: np.ndarray
    component: np.ndarray
    choice: np.ndarray
    distance: np.ndarray


def accepting_end_components(
    P: sp.csr_matrix, row_start: np.ndarray, priority: np.ndarray
) -> AcceptingEndComponents:
    """Return the accepting end components for parity min even and their winning strategy ([PPFM §5.2]).

    For each even ``k`` the MECs of the sub-MDP restricted to states of priority ``>= k`` (and to the
    choices staying there) that contain a state of priority ``k``. Inside such a MEC the strategy uses only
    choices that stay in it and, off the priority-``k`` states, one with a successor one step closer to
    them: from every state the priority-``k`` states are then reached within ``|MEC|`` steps with positive
    probability, hence infinitely often with probability 1, while no priority below ``k`` is ever seen.

    Parameters
    ----------
    P, row_start
        The product MDP (layout of :mod:`ltlplan.mdp.reachability`).
    priority
        (N,) int: the priority of each product state.

    Returns
    -------
    AcceptingEndComponents
    """
    P = sp.csr_matrix(P)
    row_start = np.asarray(row_start, dtype=np.int64)
    priority = np.asarray(priority, dtype=np.int64)
    n = priority.shape[0]
    num_rows = int(row_start[-1])
    row_state = _row_states(row_start)
    entry_row = np.repeat(np.arange(num_rows), np.diff(P.indptr))
    positive = P.data > 0

    level = np.full(n, -1, dtype=np.int64)
    component = np.full(n, -1, dtype=np.int64)
    choice = np.full(n, -1, dtype=np.int64)
    distance = np.full(n, -1, dtype=np.int64)
    offset = 0
    for k in np.unique(priority[priority % 2 == 0]):
        inside = (priority >= k) & (level < 0)
        mecs = maximal_end_components(P, row_start, states=inside, required=inside & (priority == k))
        if mecs.count == 0:
            continue
        has_k = np.zeros(mecs.count, dtype=bool)
        has_k[mecs.component[(mecs.component >= 0) & (priority == k)]] = True
        accepted = (mecs.component >= 0) & has_k[np.maximum(mecs.component, 0)]
        if not accepted.any():
            continue
        # States already accepted for a smaller k are excluded above: a MEC of a smaller level contains
        # every end component of a larger level it meets, so no MEC found here is cut by that exclusion.
        stays = mecs.stays & accepted[row_state]
        used = positive & stays[entry_row]
        src = row_state[entry_row[used]]
        dst = P.indices[used]
        reverse = sp.csr_matrix((np.ones(src.shape[0]), (dst, src)), shape=(n, n))
        goals = np.flatnonzero(accepted & (priority == k))
        dist = csgraph.dijkstra(reverse, directed=True, indices=goals, unweighted=True, min_only=True)
        dist = np.where(np.isfinite(dist), dist, -1).astype(np.int64)
        # A row is a good choice when it stays and, unless its state is a goal, has a successor one
        # layer closer. Goals keep any staying row.
        closer = used.copy()
        closer[used] = dist[dst] == dist[src] - 1
        good = stays & ((dist[row_state] == 0) | (np.bincount(entry_row[closer], minlength=num_rows) > 0))
        # Any good row wins almost surely; among them take the least expected next layer (first on ties),
        # so that the robot heads for the goals instead of dithering on a slow slip-driven descent.
        score = np.where(good, P @ np.maximum(dist, 0).astype(float), np.inf)
        best = np.minimum.reduceat(score, row_start[:-1])  # every state has a row (solvers' layout)
        candidates = np.flatnonzero(good & (score == best[row_state]))
        owner = row_state[candidates]
        first = np.concatenate([[True], owner[1:] != owner[:-1]])  # rows are grouped by state, in order
        chosen = np.full(n, -1, dtype=np.int64)
        chosen[owner[first]] = candidates[first] - row_start[owner[first]]

        level[accepted] = k
        component[accepted] = mecs.component[accepted] + offset
        choice[accepted] = chosen[accepted]
        distance[accepted] = dist[accepted]
        offset += mecs.count
    target = level >= 0
    if (choice[target] < 0).any() or (distance[target] < 0).any():  # pragma: no cover - MEC invariant
        raise RuntimeError("an accepting end component without a strategy")
    return AcceptingEndComponents(target=target, level=level, component=component, choice=choice,
                                  distance=distance)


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


def synthesize_ltl(mdp: GridMDP, formula: str, *, epsilon: float = 1e-6, method: str = "vi") -> Policy:
    """Return a finite-memory policy maximizing the probability of an LTL ``formula`` ([PPFM §5.2]).

    The memory is the state of the complete deterministic parity automaton of ``formula``; it is updated on
    the label of every visited cell, the start cell included ([spec §4]), exactly as
    :meth:`ltlplan.mdp.policy.Policy.simulate` carries it. Values are computed for every cell as start
    ([spec §6]), each within the reported ``epsilon``.

    Parameters
    ----------
    mdp
        The grid MDP ([PPFM §5.1]).
    formula
        LTL in Spot's syntax over the map's propositions.
    epsilon
        Absolute error bound asked for on every value ([spec §6]).
    method
        ``"vi"`` (sound iteration) or ``"lp"`` (the report's linear program, eq. 1).

    Returns
    -------
    Policy
        Arrays indexed ``[memory, cell]``. Pairs that no run from any start cell can reach have value NaN,
        action ``-1`` and neither ``success`` nor ``failure`` set.

    Raises
    ------
    InputError
        On a syntax error or an unknown proposition (source ``"formula"``).

    Examples
    --------
    Bottom row goal1 | free | free, top row obstacles, start in the middle: one move left survives with
    probability 0.8 / 0.9 (a slip up hits an obstacle, a slip down bounces back), then "down" stays put.

    >>> import numpy as np
    >>> from ltlplan.mdp.grid import grid_mdp_from_labels
    >>> sets = [frozenset({"free"}), frozenset({"obstacle"}), frozenset({"goal1"})]
    >>> mdp = grid_mdp_from_labels(np.array([[2, 1], [0, 1], [0, 1]]), sets, (1, 0))
    >>> policy = synthesize_ltl(mdp, "G !obstacle & F G goal1")
    >>> round(policy.probability, 6), policy.actions_grid()[1][0]
    (0.888889, 'left')
    """
    from ltlplan.mdp.policy import Policy

    t0 = time.perf_counter()
    automaton = parity_automaton(formula, mdp.propositions)
    successors = automaton.successors_for(mdp.label_sets)
    product = build_product(mdp.transitions, mdp.label_index, successors, automaton.initial,
                            priority=automaton.priority, num_actions=len(mdp.actions))
    seconds = {"product": time.perf_counter() - t0}
    used_letters = np.unique(np.asarray(mdp.label_index))
    universal = universal_memory(successors[used_letters], automaton.priority)
    solution = solve_product(product, universal=universal, epsilon=epsilon, method=method, seconds=seconds)
    solution.reachability.check_precision(epsilon)

    q, s = product.num_memory, product.num_cells
    values = np.full((q, s), np.nan)
    actions = np.full((q, s), -1, dtype=np.int64)
    success = np.zeros((q, s), dtype=bool)
    failure = np.zeros((q, s), dtype=bool)
    values[product.memory, product.cell] = solution.values
    actions[product.memory, product.cell] = solution.choice
    success[product.memory, product.cell] = solution.success
    failure[product.memory, product.cell] = solution.failure
    initial = int(mdp.initial)
    probability = float(solution.values[product.start[initial]])
    stats = {
        "method": method,
        "iterations": solution.reachability.iterations,
        "seconds": {**solution.seconds,
                    **{f"solver_{k}": v for k, v in solution.reachability.seconds.items()}},
        "automaton_states": automaton.num_states,
        "priorities": sorted(int(p) for p in np.unique(automaton.priority)),
        "product_states": product.num_states,
        "product_choices": int(product.row_start[-1]),
        "product_transitions": int(product.transitions.nnz),
        "accepting_states": int(solution.accepting.target.sum()),
        "accepting_components": int(solution.accepting.component.max()) + 1,
    }
    return Policy(
        mdp=mdp,
        formula=automaton.formula,
        probability=probability,
        epsilon=solution.epsilon,
        memory_initial=int(automaton.initial),
        memory_next=successors.T.copy(),
        actions=actions,
        values=values,
        success=success,
        failure=failure,
        automaton_hoa=automaton.hoa,
        stats=stats,
    )


def finite_memory_document(policy: Policy) -> dict:
    """Return the finite-memory controller of ``policy`` as plain JSON data ([PPFM §5.2]; [spec §4, §7]).

    Everything a robot needs to execute the policy without ltlplan (``docs/ltl_mdp.md``): grid arrays are
    indexed ``[m][i][j]`` like [spec §7]'s ``[i][j]``, with one layer per memory state ``m``.

    - start in cell ``(i, j)``: ``m = next_memory[initial_memory][label_index[i][j]]``;
    - in cell ``(i, j)`` with memory ``m``: take ``actions[m][i][j]``; on entering cell ``(i2, j2)``,
      ``m = next_memory[m][label_index[i2][j2]]``;
    - ``null`` action: value 0 (``failure``) or the formula is already decided; inside an accepting end
      component (``success``) the action is *not* null and the robot must keep following it.

    Parameters
    ----------
    policy
        A policy from :func:`synthesize_ltl` (or a memoryless reach-avoid one, ``M == 1``).

    Returns
    -------
    dict
        ``memory_states``, ``initial_memory``, ``label_sets`` (sorted names), ``label_index`` ([i][j]),
        ``next_memory`` ([m][l]), ``actions`` ([m][i][j], name or null), ``values`` ([m][i][j], null where
        the pair is unreachable), ``success``, ``failure`` ([m][i][j] bool), ``automaton_hoa``.
    """
    mdp = policy.mdp
    shape = (-1, *mdp.shape)
    names = np.array([*mdp.actions, None], dtype=object)
    actions = np.asarray(policy.actions)
    values = np.asarray(policy.values, dtype=float).reshape(shape).tolist()
    return {
        "memory_states": int(actions.shape[0]),
        "initial_memory": int(policy.memory_initial),
        "label_sets": [sorted(ls) for ls in mdp.label_sets],
        "label_index": np.asarray(mdp.label_index).reshape(mdp.shape).tolist(),
        "next_memory": np.asarray(policy.memory_next).tolist(),
        "actions": names[np.where(actions < 0, len(mdp.actions), actions)].reshape(shape).tolist(),
        "values": [[[None if math.isnan(v) else v for v in row] for row in layer] for layer in values],
        "success": np.asarray(policy.success).reshape(shape).tolist(),
        "failure": np.asarray(policy.failure).reshape(shape).tolist(),
        "automaton_hoa": policy.automaton_hoa,
    }
