"""End components of MDPs: the maximal end-component decomposition and the accepting ones ([PPFM §5.2]).

An *end component* of an MDP (in the row-group layout of :mod:`ltlplan.mdp.reachability`: CSR rows, state
``s`` owning rows ``row_start[s] .. row_start[s + 1] - 1``) is a set of states ``C`` with, for each of them,
a non-empty set of choices whose successors all lie in ``C``, such that the graph of those choices on
``C`` is strongly connected. A strategy can keep a run inside ``C`` forever and visit all of ``C``
infinitely often with probability 1; conversely, with probability 1 the states a run visits infinitely
often form an end component (Baier & Katoen, *Principles of Model Checking*, Thm. 10.120). Two uses:

* the reachability solver collapses the maximal end components of its maybe-states, after which every
  policy leaves them almost surely and the Bellman operator has a unique fixpoint;
* full LTL: ``Pmax[parity]`` is the maximal probability of reaching an *accepting* end component.

**Why the decomposition is correct.** :func:`maximal_end_components` runs the classical fixpoint (Baier &
Katoen, Alg. 47), vectorized per round: take the strongly connected components (SCCs) of the graph of the
remaining choices, drop every choice with a successor outside its own SCC, drop states left without a
choice (and, transitively, the choices that can reach them), repeat. Every end component is strongly
connected under choices that never leave it, so it lies inside one SCC of every round and none of its
choices is ever dropped: each MEC survives. When nothing changes, every remaining SCC is closed under its
remaining choices and strongly connected, so it is an end component, and maximal because it contains
every end component that meets it. An SCC that loses no choice in a round is therefore final at once and
leaves the search (fewer rounds, same result).

**Why the accepting strategy wins.** For parity "min even" (a run is accepting iff the least priority seen
infinitely often is even), :func:`accepting_end_components` takes, for each even ``k``, the MECs of the
sub-MDP on the states of priority ``>= k`` that contain a state of priority ``k``. Inside such a MEC the
strategy uses only choices that stay in it and, off the priority-``k`` states, one with a successor one
breadth-first layer closer to them: from every state the priority-``k`` states are then reached within
``|MEC|`` steps with positive probability, hence infinitely often with probability 1, while no state of
priority below ``k`` is ever seen. Conversely any accepting run ends in an end component whose least
priority is an even ``k``, which lies inside one of these MECs; so the union of accepting MECs is exactly
the set to reach.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph


def row_states(row_start: np.ndarray) -> np.ndarray:
    """Return (R,) int: the state owning each row of the row-group layout.

    Examples
    --------
    >>> row_states(np.array([0, 2, 3])).tolist()
    [0, 0, 1]
    """
    return np.repeat(np.arange(row_start.shape[0] - 1), np.diff(row_start))


@dataclass(frozen=True, eq=False)
class EndComponents:
    """Maximal end components of an MDP (or of a sub-MDP), [PPFM §5.2].

    Attributes
    ----------
    component
        (N,) int: the MEC of each state, numbered ``0 .. count - 1``; ``-1`` for states in none.
    stays
        (R,) bool: the choices (rows) of MEC states whose every successor lies in the same MEC. These are
        exactly the choices an end-component strategy may use.
    count
        Number of MECs.
    rounds
        Number of SCC rounds until the fixpoint.
    """

    component: np.ndarray
    stays: np.ndarray
    count: int
    rounds: int


def maximal_end_components(
    P: sp.csr_matrix,
    row_start: np.ndarray,
    states: np.ndarray | None = None,
    choices: np.ndarray | None = None,
    required: np.ndarray | None = None,
) -> EndComponents:
    """Return the maximal end components of the sub-MDP on ``states`` using ``choices`` ([PPFM §5.2]).

    The classical fixpoint (Baier & Katoen, ch. 10), vectorized per round: take the strongly connected
    components of the graph of the remaining choices
    (``scipy.sparse.csgraph.connected_components(connection="strong")``), drop every choice with a
    successor outside its own SCC, drop states with no choice left, and repeat until nothing changes.
    Two refinements keep the number of rounds small: a state's loss of its last choice is propagated
    backwards at once (through a reverse index of the entries, one vectorized layer at a time), and an SCC
    that loses no choice in a round is a MEC already (every MEC lies inside one SCC of every round), so it
    is settled and leaves the search.

    Parameters
    ----------
    P, row_start
        The MDP in the layout of :mod:`ltlplan.mdp.reachability` (any number of rows per state).
    states
        (N,) bool: the sub-MDP's states (default: all). A choice with a successor outside is never used.
    choices
        (R,) bool: the choices allowed at all (default: all).
    required
        (N,) bool or None: return only the MECs that contain a required state. SCCs without one are
        dropped as soon as they appear, which leaves the other MECs unchanged (each MEC lies inside one SCC
        of every round) and saves the rounds spent refining components nobody asked for.

    Returns
    -------
    EndComponents
    """
    P = sp.csr_matrix(P)
    row_start = np.asarray(row_start, dtype=np.int64)
    n = row_start.shape[0] - 1
    num_rows = int(row_start[-1])
    states = np.ones(n, dtype=bool) if states is None else np.asarray(states, dtype=bool)
    choices = np.ones(num_rows, dtype=bool) if choices is None else np.asarray(choices, dtype=bool)
    required = None if required is None else np.asarray(required, dtype=bool)

    row_state = row_states(row_start)
    entry_row = np.repeat(np.arange(num_rows), np.diff(P.indptr))
    positive = P.data > 0
    entry_row, entry_dst = entry_row[positive], P.indices[positive]

    alive = choices & states[row_state]
    alive[entry_row[~states[entry_dst]]] = False
    keep = alive[entry_row]
    entry_row, entry_dst = entry_row[keep], entry_dst[keep]
    count = np.bincount(row_state[alive], minlength=n)
    # Rows entering each state: when a state loses its last choice, every choice that can reach it dies.
    into = sp.csr_matrix((np.ones(entry_row.shape[0], dtype=np.int8), (entry_dst, entry_row)),
                         shape=(n, num_rows))

    stamp = np.zeros(num_rows, dtype=np.int64)

    def kill(rows: np.ndarray) -> None:
        """Remove ``rows`` and, layer by layer, every choice that can reach a state left without one."""
        while rows.size:
            rows = rows[alive[rows]]
            # Keep one copy of each row: the last write to ``stamp`` wins (no sort, no hash).
            stamp[rows] = np.arange(rows.shape[0])
            rows = rows[stamp[rows] == np.arange(rows.shape[0])]
            alive[rows] = False
            lost = np.bincount(row_state[rows], minlength=n)
            count[:] -= lost
            emptied = np.flatnonzero((count == 0) & (lost > 0))
            rows = into[emptied].indices if emptied.size else rows[:0]

    kill(into[np.flatnonzero(count == 0)].indices)

    component = np.full(n, -1, dtype=np.int64)
    stays = np.zeros(num_rows, dtype=bool)
    found = 0
    rounds = 0
    while alive.any():
        rounds += 1
        keep = alive[entry_row]
        entry_row, entry_dst = entry_row[keep], entry_dst[keep]
        entry_src = row_state[entry_row]
        # Rows of P are grouped by state, so the graph's CSR is the kept entries in order. csgraph needs it
        # canonical (scipy 1.17's strong components do not terminate on repeated column indices).
        indptr = np.concatenate([[0], np.cumsum(np.bincount(entry_src, minlength=n))])
        graph = sp.csr_matrix((np.ones(entry_dst.shape[0]), entry_dst.copy(), indptr), shape=(n, n))
        graph.sum_duplicates()  # in place, hence the copy
        num_scc, scc = csgraph.connected_components(graph, directed=True, connection="strong")
        live = count > 0
        scc = np.where(live, scc, -1)
        doomed = np.zeros(num_rows, dtype=bool)
        if required is not None:
            wanted = np.zeros(num_scc + 1, dtype=bool)
            wanted[scc[required & live]] = True
            doomed |= alive & ~wanted[scc[row_state]]
        leaving = entry_row[scc[entry_dst] != scc[entry_src]]
        doomed[leaving] = True
        doomed &= alive
        # An SCC that loses no choice is an end component, and maximal: every MEC lies inside one SCC of
        # every round. It is settled now and leaves the search; the rest is peeled and decomposed again.
        broken = np.zeros(num_scc + 1, dtype=bool)
        broken[scc[row_state[doomed]]] = True
        settled = live & ~broken[scc]
        if settled.any():
            present = np.zeros(num_scc + 1, dtype=bool)
            present[scc[settled]] = True
            component[settled] = found + (np.cumsum(present) - 1)[scc[settled]]
            found += int(present.sum())
            settled_rows = alive & settled[row_state]
            stays |= settled_rows
            alive[settled_rows] = False
            count[settled] = 0
            doomed[into[np.flatnonzero(settled)].indices] = True
            doomed &= alive
        kill(np.flatnonzero(doomed))

    return EndComponents(component=component, stays=stays, count=found, rounds=rounds)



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
    row_state = row_states(row_start)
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

