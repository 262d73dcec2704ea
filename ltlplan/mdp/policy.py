"""Finite-memory policies on the grid MDP, their synthesis and simulation ([PPFM §5.2, §5.3]; [spec §6–§7]).

A :class:`Policy` is a finite-memory controller: a memory state ``m`` (for full LTL, the state of a
deterministic automaton; for reach-avoid formulas, one memory state) updated on the label of every visited
cell, and an action per (memory, cell). Memoryless reach-avoid is the case ``M == 1``.

Reading convention ([spec §4]): the memory reads the label of every visited cell, the initial one
included, so at the start the memory is ``memory_next[memory_initial, label_index[q0]]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ltlplan.mdp.grid import GridMDP


@dataclass
class SimulationResult:
    """Outcome of simulating a policy on its MDP ([PPFM §5.3], Fig. 5).

    Attributes
    ----------
    runs
        Number of simulated runs.
    successes
        Runs that reached a ``success`` (memory, cell) pair within ``max_steps``.
    failures
        Runs that reached a ``failure`` pair (value 0: the run is lost).
    undecided
        Runs that reached neither within ``max_steps`` (counted as not satisfied).
    success_rate
        ``successes / runs``.
    interval
        Wilson score interval for the success probability, ``z`` standard errors wide on each side.
    trajectories
        Sample runs, up to ``keep`` of each outcome, satisfied ones first: each a dict with ``cells``
        ((T, 2) int), ``points`` ((T, 2) float, cell centres), ``memory`` ((T,) int) and ``outcome``
        (``"satisfied"``, ``"violated"`` or ``"undecided"``).
    seed, max_steps
        What the simulation ran with.
    """

    runs: int
    successes: int
    failures: int
    undecided: int
    success_rate: float
    interval: tuple[float, float]
    trajectories: list[dict] = field(default_factory=list)
    seed: int = 0
    max_steps: int = 0

    def trajectory(self, outcome: str) -> dict | None:
        """Return the first sample trajectory with the given outcome, or None."""
        return next((t for t in self.trajectories if t["outcome"] == outcome), None)

    def to_json_dict(self) -> dict:
        """Return a JSON-ready summary (counts, rate, interval, sample trajectories as cell lists)."""
        return {
            "runs": self.runs, "successes": self.successes, "failures": self.failures,
            "undecided": self.undecided, "success_rate": self.success_rate,
            "interval": list(self.interval), "seed": self.seed, "max_steps": self.max_steps,
            "trajectories": [{"outcome": t["outcome"], "cells": t["cells"].tolist()}
                             for t in self.trajectories],
        }


def wilson_interval(successes: int, runs: int, z: float = 4.0) -> tuple[float, float]:
    """Return the Wilson score interval of a binomial proportion, ``z`` standard errors on each side."""
    if runs <= 0:
        return (0.0, 1.0)
    p = successes / runs
    denom = 1.0 + z * z / runs
    centre = (p + z * z / (2 * runs)) / denom
    half = z * np.sqrt(p * (1 - p) / runs + z * z / (4 * runs * runs)) / denom
    low = 0.0 if successes == 0 else max(0.0, float(centre - half))
    high = 1.0 if successes == runs else min(1.0, float(centre + half))
    return (low, high)


@dataclass
class Policy:
    """A finite-memory policy maximizing the probability of an LTL formula on a grid MDP ([PPFM §5.2]).

    Attributes
    ----------
    mdp
        The grid MDP.
    formula
        The formula (Spot syntax).
    probability
        Value at the initial cell (midpoint of the sound bounds), [spec §6].
    epsilon
        Guaranteed bound on ``|exact - reported|`` for every value.
    memory_initial
        Memory state before reading q0's label.
    memory_next
        (M, L) int: next memory state when reading label set ``l`` (``L = len(mdp.label_sets)``).
    actions
        (M, S) int: action index into ``mdp.actions`` (0..3), ``-1`` where none is needed.
    values
        (M, S) float: the maximal probability from (memory, cell), the memory having read that cell.
    success
        (M, S) bool: a run that gets here counts as satisfied (for reach-avoid: a target cell).
    failure
        (M, S) bool: value 0, the run is lost.
    automaton_hoa
        HOA text of the automaton used as memory, or None for reach-avoid.
    stats
        Solver statistics (``iterations``, ``seconds``, ``method``).
    """

    mdp: GridMDP
    formula: str
    probability: float
    epsilon: float
    memory_initial: int
    memory_next: np.ndarray
    actions: np.ndarray
    values: np.ndarray
    success: np.ndarray
    failure: np.ndarray
    automaton_hoa: str | None = None
    stats: dict = field(default_factory=dict)

    def cell_memory(self) -> np.ndarray:
        """Return (S,) int: the memory state reached from ``memory_initial`` on each cell's own label."""
        return np.asarray(self.memory_next)[self.memory_initial, self.mdp.label_index]

    def values_grid(self) -> np.ndarray:
        """Return (nx, ny) float: the value of each cell as a start ([spec §6] ``values[i][j]``)."""
        s = np.arange(self.mdp.num_states)
        return np.asarray(self.values)[self.cell_memory(), s].reshape(self.mdp.shape)

    def actions_grid(self) -> list[list[str | None]]:
        """Return ``policy[i][j]`` of [spec §7]: action names, None where value 0 or the label decides."""
        s = np.arange(self.mdp.num_states)
        m = self.cell_memory()
        a = np.asarray(self.actions)[m, s]
        # Inside an accepting end component ``success`` holds but the robot must keep moving, so only
        # "no action" (-1: value 0 or the label decides the formula) and value 0 show as null.
        none = (a < 0) | np.asarray(self.failure)[m, s]
        names = np.array(list(self.mdp.actions) + [None], dtype=object)
        grid = names[np.where(none, len(self.mdp.actions), a)].reshape(self.mdp.shape)
        return grid.tolist()

    def simulate(self, runs: int = 1000, seed: int = 0, max_steps: int | None = None,
                 keep: int = 3, z: float = 4.0) -> SimulationResult:
        """Simulate ``runs`` runs from q0, all stepping together, deterministic by ``seed`` ([PPFM §5.3]).

        A run ends satisfied on reaching a ``success`` pair, violated on a ``failure`` pair; after
        ``max_steps`` steps (default ``100 (nx + ny) + 10000``) it is undecided and counted as not satisfied;
        almost-sure policies can still need long runs (slip-by-slip progress past obstacles).

        Parameters
        ----------
        runs
            Number of runs.
        seed
            Seed of numpy's generator.
        max_steps
            Step cap per run.
        keep
            Sample trajectories kept per outcome (from the first 200 runs; a sample run longer than
            20 000 steps is kept truncated).
        z
            Width of the Wilson interval in standard errors.

        Returns
        -------
        SimulationResult
        """
        mdp = self.mdp
        nx, ny = mdp.shape
        if max_steps is None:
            max_steps = 100 * (nx + ny) + 10000
        runs = int(runs)
        rng = np.random.default_rng(seed)
        P = mdp.transitions
        indptr, indices, data = P.indptr, P.indices, P.data
        width = int(np.diff(indptr).max())
        memory_next = np.asarray(self.memory_next)
        actions = np.asarray(self.actions)
        success = np.asarray(self.success)
        failure = np.asarray(self.failure)
        state = np.full(runs, mdp.initial, dtype=np.int64)
        memory = np.full(runs, memory_next[self.memory_initial, mdp.label_index[mdp.initial]], dtype=np.int64)
        status = np.where(success[memory, state], 1, np.where(failure[memory, state], 2, 0))
        recorded = min(runs, 200)
        history_cap = 20_000  # steps kept per sample run: bounds the memory of very long runs
        history_s = [state[:recorded].astype(np.int32)]
        history_m = [memory[:recorded].astype(np.int32)]
        length = np.ones(recorded, dtype=np.int64)
        steps = 0
        while steps < max_steps and (status == 0).any():
            steps += 1
            active = np.flatnonzero(status == 0)
            s, m = state[active], memory[active]
            a = actions[m, s]
            # A pair without an action (never reached by an optimal run) keeps the first action.
            rows = mdp.row_start[s] + np.maximum(a, 0)
            first = indptr[rows]
            idx = first[:, None] + np.arange(width)[None, :]
            valid = idx < indptr[rows + 1][:, None]
            probs = np.where(valid, data[np.minimum(idx, data.size - 1)], 0.0)
            cum = np.cumsum(probs, axis=1)
            u = rng.random(active.size) * cum[:, -1]
            k = np.minimum((cum <= u[:, None]).sum(axis=1), np.diff(indptr)[rows] - 1)
            nxt = indices[first + k]
            state[active] = nxt
            memory[active] = memory_next[m, mdp.label_index[nxt]]
            sa, ma = state[active], memory[active]
            status[active] = np.where(success[ma, sa], 1, np.where(failure[ma, sa], 2, 0))
            if steps < history_cap and active[0] < recorded:
                history_s.append(state[:recorded].astype(np.int32))
                history_m.append(memory[:recorded].astype(np.int32))
                length[active[active < recorded]] += 1
        successes = int((status == 1).sum())
        failures = int((status == 2).sum())
        hs, hm = np.stack(history_s, axis=1), np.stack(history_m, axis=1)
        outcome_names = {1: "satisfied", 2: "violated", 0: "undecided"}
        trajectories = []
        for code in (1, 2, 0):
            for r in np.flatnonzero(status[:recorded] == code)[:keep].tolist():
                cells = np.column_stack(mdp.cell_of(hs[r, :length[r]]))
                trajectories.append({"cells": cells, "points": mdp.cell_centers[hs[r, :length[r]]],
                                     "memory": hm[r, :length[r]], "outcome": outcome_names[code]})
        return SimulationResult(runs=runs, successes=successes, failures=failures,
                                undecided=runs - successes - failures,
                                success_rate=successes / runs if runs else 0.0,
                                interval=wilson_interval(successes, runs, z), trajectories=trajectories,
                                seed=seed, max_steps=int(max_steps))

    def plot(self, ax=None, **kwargs):
        """Draw the policy ([PPFM Fig. 4]): see :func:`ltlplan.viz.mdp.plot_policy`."""
        from ltlplan.viz.mdp import plot_policy

        return plot_policy(self, ax=ax, **kwargs)

    def to_json_dict(self) -> dict:
        """Return the ``mdp --json`` document of [spec §7] (grid arrays indexed ``[i][j]``)."""
        values = self.values_grid()
        return {
            "formula": self.formula,
            "probability": float(self.probability),
            "epsilon": float(self.epsilon),
            "shape": [int(v) for v in self.mdp.shape],
            "cell_size": [float(v) for v in self.mdp.cell_size],
            "initial_cell": [int(v) for v in self.mdp.initial_cell],
            "labels": self.mdp.labels_grid(),
            "values": [[float(v) if np.isfinite(v) else None for v in row] for row in values.tolist()],
            "policy": self.actions_grid(),
            **({"finite_memory": self._finite_memory_dict()} if self.automaton_hoa is not None else {}),
        }

    def _finite_memory_dict(self) -> dict:
        # The whole controller (memory layers and the automaton as memory update) of docs/ltl_mdp.md §3.
        from ltlplan.mdp.product import finite_memory_document

        return finite_memory_document(self)


def synthesize(mdp: GridMDP, formula: str, *, epsilon: float = 1e-6, method: str = "vi") -> Policy:
    """Return a policy maximizing the probability that the run from q0 satisfies ``formula`` ([PPFM §5.2]).

    Reach-avoid formulas ``phi1 U phi2`` and ``F phi2`` (propositional ``phi1``, ``phi2``; the report's
    ``!obstacle U goal1``) are solved here as ``Pmax[!avoid U target]`` with target = cells where ``phi2``
    holds and avoid = cells where neither holds, with a memoryless policy (one memory state). Every other
    formula goes to :func:`_synthesize_general` (product with a deterministic parity automaton).

    Parameters
    ----------
    mdp
        The grid MDP ([PPFM §5.1]).
    formula
        LTL in Spot's syntax over the map's propositions.
    epsilon
        Absolute error bound asked for on every value ([spec §6]).
    method
        ``"vi"`` (sound policy iteration with certified bounds) or ``"lp"`` (the report's eq. 1 with HiGHS).

    Returns
    -------
    Policy

    Raises
    ------
    InputError
        On a bad formula (source ``"formula"``) or a bad ``epsilon`` / ``method``.

    Examples
    --------
    >>> import numpy as np
    >>> from ltlplan.mdp.grid import grid_mdp_from_labels
    >>> free, goal = frozenset({"free"}), frozenset({"goal1"})
    >>> mdp = grid_mdp_from_labels(np.array([[0], [0], [1]]), [free, goal], (0, 0),
    ...                            p_intended=0.9, p_side=0.0)
    >>> policy = synthesize(mdp, "F goal1")
    >>> round(policy.probability, 9), policy.actions_grid()
    (1.0, [['right'], ['right'], [None]])
    """
    from ltlplan.automata import evaluate, parse_formula, reach_avoid_parts
    from ltlplan.mdp.reachability import max_reachability

    canonical = parse_formula(formula, mdp.propositions)
    parts = reach_avoid_parts(canonical)
    if parts is None:
        return _synthesize_general(mdp, canonical, epsilon=epsilon, method=method)
    phi1, phi2 = parts
    target = evaluate(phi2, mdp.label_sets)[mdp.label_index]
    avoid = ~evaluate(phi1, mdp.label_sets)[mdp.label_index] & ~target
    result = max_reachability(mdp.transitions, mdp.row_start, target, epsilon=epsilon, method=method,
                              avoid=avoid)
    values = result.values
    result.check_precision(epsilon)
    return Policy(mdp=mdp, formula=canonical, probability=float(values[mdp.initial]),
                  epsilon=float(result.epsilon), memory_initial=0,
                  memory_next=np.zeros((1, len(mdp.label_sets)), dtype=np.int64),
                  actions=result.choice[None, :].astype(np.int64), values=values[None, :],
                  success=target[None, :], failure=result.prob0[None, :],
                  stats={"method": method, "iterations": result.iterations, "seconds": result.seconds,
                         "lower": float(result.lower[mdp.initial]),
                         "upper": float(result.upper[mdp.initial]),
                         "prob1_states": int(result.prob1.sum()), "prob0_states": int(result.prob0.sum())})


def _synthesize_general(mdp: GridMDP, formula: str, *, epsilon: float, method: str) -> Policy:
    """The single dispatch point for full LTL: the product with a parity automaton ([PPFM §5.2])."""
    from ltlplan.mdp.product import synthesize_ltl

    return synthesize_ltl(mdp, formula, epsilon=epsilon, method=method)
