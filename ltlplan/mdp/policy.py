"""Finite-memory policies on the grid MDP, their synthesis and simulation ([PPFM §5.2, §5.3]; [spec §6–§7]).

A :class:`Policy` is a finite-memory controller: a memory state ``m`` (for full LTL, the state of a
deterministic automaton; for reach-avoid formulas, one memory state) updated on the label of every visited
cell, and an action per (memory, cell). Memoryless reach-avoid is the case ``M == 1``.

Reading convention ([spec §4]): the memory reads the label of every visited cell, the initial one
included, so at the start the memory is ``memory_next[memory_initial, label_index[q0]]``.

Data flows one way: :mod:`ltlplan.mdp.grid` builds the MDP, :mod:`ltlplan.mdp.reachability` (reach-avoid)
or :mod:`ltlplan.mdp.product` (full LTL) return arrays, and this module assembles the :class:`Policy` and
its JSON. :func:`synthesize` is the one place that decides which route a formula takes.

Precision ([spec §6]): each policy's ``epsilon`` is the bound the solver certified, for the values and for
the policy attaining them. When the ``epsilon`` asked for is below what floating point can certify, the
achieved (larger) bound is reported and a :class:`~ltlplan.errors.PrecisionWarning` says so; a smaller
bound than the certified one is never reported.

The module is about 580 lines: the policy, its simulation, both synthesis routes and the controller
document are one object and the functions that make it; the solvers it calls live elsewhere.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ltlplan.errors import AbstractionWarning, InputError, PrecisionWarning
from ltlplan.mdp.grid import GridMDP
from ltlplan.sizing import check_memory
from ltlplan.stats import wilson_interval  # the one Wilson interval; re-exported here
from ltlplan.world.inputs import flag_parameter, integer_parameter, real_parameter, shown

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ltlplan.automata import ParityAutomaton
    from ltlplan.mdp.product import LTLSolution

# Runs stepped together by ``Policy.simulate``: bounds its working memory (about 250 bytes per run of the
# batch at each step, some 16 MB) whatever ``runs`` is (``runs=10**8`` in one batch once took 22 GB);
# batch ``k > 0`` draws from ``default_rng([seed, k])``, so results depend on the seed alone.
SIMULATION_BATCH = 1 << 16
# Bytes per run of a batch at one step: a dozen (runs,) int64/float arrays and four (runs, width) ones.
_BYTES_PER_RUN = 160
_BYTES_PER_OUTCOME = 32  # one (runs, width) array, per possible outcome of a step
# Sample runs whose cells are recorded, and the steps kept of each: 200 x 20 000 x two int32, stacked once.
_RECORDED_RUNS, _HISTORY_CAP = 200, 20_000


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
    finite
        Whether the formula is read on finite traces (LTLf, [spec §12]): the probability is that of
        satisfying it on some finite prefix of the run.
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
    finite: bool = False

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
                 keep: int = 3, z: float = 4.0,
                 progress: Callable[[int, int], object] | None = None) -> SimulationResult:
        """Simulate ``runs`` runs from q0, deterministic by ``seed`` ([PPFM §5.3]).

        A run ends satisfied on reaching a ``success`` pair, violated on a ``failure`` pair; after
        ``max_steps`` steps (default ``100 (nx + ny) + 10000``) it is undecided and counted as not satisfied;
        almost-sure policies can still need long runs (slip-by-slip progress past obstacles). Runs step
        together in batches of :data:`SIMULATION_BATCH`, so memory stays bounded (a few tens of MB) for any
        ``runs``; the batches and their random streams depend on ``seed`` alone, so the result is the same
        however the work is reported or stopped. Before any step the memory of one batch and of the sample
        trajectories is estimated and checked against the memory available ([spec §10]); the number of
        steps is at most ``runs * max_steps``.

        Parameters
        ----------
        runs
            Number of runs, a positive integer.
        seed
            Seed of numpy's generator (a non-negative integer).
        max_steps
            Step cap per run, a positive integer.
        keep
            Sample trajectories kept per outcome (from the first 200 runs; a sample run longer than
            20 000 steps is kept truncated).
        z
            Width of the Wilson interval in standard errors, positive.
        progress
            Called as ``progress(done, runs)`` after each batch; the command line reports it and stops an
            interrupted run there. Whatever it raises ends the simulation.

        Returns
        -------
        SimulationResult

        Raises
        ------
        InputError
            On a bad argument, naming it (``runs``, ``seed``, ``max_steps``, ``keep``, ``z``).
        JobTooLargeError
            When the estimated memory exceeds what is available (parameter ``runs``).

        Examples
        --------
        >>> import numpy as np
        >>> from ltlplan.mdp.grid import grid_mdp_from_labels
        >>> mdp = grid_mdp_from_labels(np.array([[0], [1]]), [frozenset({"free"}), frozenset({"goal1"})])
        >>> sim = synthesize(mdp, "F goal1").simulate(100, seed=1)
        >>> sim.successes, sim.undecided
        (100, 0)
        >>> synthesize(mdp, "F goal1").simulate(1.5)
        Traceback (most recent call last):
        ...
        ltlplan.errors.InputError: runs: must be a positive integer, got 1.5
        """
        mdp = self.mdp
        nx, ny = mdp.shape
        runs = integer_parameter(runs, "runs", minimum=1)
        if max_steps is None:
            max_steps = 100 * (nx + ny) + 10000
        max_steps = integer_parameter(max_steps, "max_steps", minimum=1)
        seed = integer_parameter(seed, "seed")
        keep = integer_parameter(keep, "keep")
        z = real_parameter(z, "z", above=0)
        if progress is not None and not callable(progress):
            raise InputError(f"must be a function progress(done, runs), got {progress!r}", source="progress")
        self._check_simulation_size(runs, max_steps, keep)
        successes = failures = 0
        trajectories: list[dict] = []
        for batch, start in enumerate(range(0, runs, SIMULATION_BATCH)):
            rng = np.random.default_rng(seed if batch == 0 else [seed, batch])
            status, samples = self._simulate_batch(rng, min(SIMULATION_BATCH, runs - start), max_steps,
                                                   record=keep if batch == 0 else 0)
            successes += int((status == 1).sum())
            failures += int((status == 2).sum())
            trajectories.extend(samples)
            if progress is not None:
                progress(min(start + SIMULATION_BATCH, runs), runs)
        return SimulationResult(runs=runs, successes=successes, failures=failures,
                                undecided=runs - successes - failures, success_rate=successes / runs,
                                interval=wilson_interval(successes, runs, z), trajectories=trajectories,
                                seed=seed, max_steps=max_steps)

    def _check_simulation_size(self, runs: int, max_steps: int, keep: int) -> None:
        """Refuse a simulation whose batch and sample trajectories would not fit in memory ([spec §10])."""
        P = self.mdp.transitions
        width = int(np.diff(P.indptr).max()) if P.shape[0] else 1
        batch = min(runs, SIMULATION_BATCH)
        needed = batch * (_BYTES_PER_RUN + _BYTES_PER_OUTCOME * width)
        if keep:
            needed += 2 * min(runs, _RECORDED_RUNS) * min(max_steps, _HISTORY_CAP) * 8
        check_memory(f"a simulation of {runs:.3g} runs of up to {max_steps:.3g} steps (at most "
                     f"{float(runs) * max_steps:.2g} steps, in batches of {batch} runs)", needed,
                     parameter="runs")

    def _simulate_batch(self, rng: np.random.Generator, runs: int, max_steps: int,
                        record: int) -> tuple[np.ndarray, list[dict]]:
        """Step ``runs`` runs together; return their status (1 satisfied, 2 violated, 0 undecided) and up to
        ``record`` sample trajectories of each outcome from the first 200 runs."""
        mdp = self.mdp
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
        recorded = min(runs, _RECORDED_RUNS) if record else 0
        history_cap = _HISTORY_CAP  # steps kept per sample run: bounds the memory of very long runs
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
            if recorded and steps < history_cap and active[0] < recorded:
                history_s.append(state[:recorded].astype(np.int32))
                history_m.append(memory[:recorded].astype(np.int32))
                length[active[active < recorded]] += 1
        trajectories = []
        if recorded:
            hs, hm = np.stack(history_s, axis=1), np.stack(history_m, axis=1)
            outcome_names = {1: "satisfied", 2: "violated", 0: "undecided"}
            for code in (1, 2, 0):
                for r in np.flatnonzero(status[:recorded] == code)[:record].tolist():
                    cells = np.column_stack(mdp.cell_of(hs[r, :length[r]]))
                    trajectories.append({"cells": cells, "points": mdp.cell_centers[hs[r, :length[r]]],
                                         "memory": hm[r, :length[r]], "outcome": outcome_names[code]})
        return status, trajectories

    def plot(self, ax=None, **kwargs):
        """Draw the policy ([PPFM Fig. 4]): see :func:`ltlplan.viz.mdp.plot_policy`."""
        from ltlplan.viz.mdp import plot_policy

        return plot_policy(self, ax=ax, **kwargs)

    def to_json_dict(self, grids: bool = True) -> dict:
        """Return the ``mdp --json`` document of [spec §7] (grid arrays indexed ``[i][j]``); with
        ``"finite": true`` for a finite mission ([spec §12]). ``grids=False`` leaves ``labels``,
        ``values`` and ``policy`` as None, in their places (for :meth:`json_document`)."""
        values = self.values_grid() if grids else None
        return {
            "formula": self.formula,
            "probability": float(self.probability),
            "epsilon": float(self.epsilon),
            "shape": [int(v) for v in self.mdp.shape],
            "cell_size": [float(v) for v in self.mdp.cell_size],
            "initial_cell": [int(v) for v in self.mdp.initial_cell],
            "labels": self.mdp.labels_grid() if grids else None,
            "values": ([[float(v) if np.isfinite(v) else None for v in row] for row in values.tolist()]
                       if values is not None else None),
            "policy": self.actions_grid() if grids else None,
            **({"finite_memory": self._finite_memory_dict()} if self.automaton_hoa is not None else {}),
            **({"finite": True} if self.finite else {}),
            # A window of the whole grid (mdp --crop): grid arrays are indexed from its first cell.
            **({"window": {"offset": [int(v) for v in self.mdp.offset],
                           "full_shape": [int(v) for v in self.mdp.full_shape]}}
               if self.mdp.full_shape is not None else {}),
        }

    def json_document(self) -> dict:
        """:meth:`to_json_dict` with its grid arrays (``labels``, ``values``, ``policy``) as
        :class:`~ltlplan.mdp.jsonout.GridRows`, which the command line writes row by row: the same
        document (``json.loads`` of its text equals :meth:`to_json_dict`), written some ten times faster.

        Examples
        --------
        >>> import json, numpy as np
        >>> from ltlplan.cli.outputs import json_text
        >>> from ltlplan.mdp.grid import grid_mdp_from_labels
        >>> mdp = grid_mdp_from_labels(np.array([[0], [1]]), [frozenset({"free"}), frozenset({"goal1"})])
        >>> policy = synthesize(mdp, "F goal1")
        >>> json.loads(json_text(policy.json_document())) == policy.to_json_dict()
        True
        """
        from ltlplan.mdp.jsonout import GridRows

        mdp = self.mdp
        s = np.arange(mdp.num_states)
        m = self.cell_memory()
        a = np.asarray(self.actions)[m, s]
        none = (a < 0) | np.asarray(self.failure)[m, s]
        document = self.to_json_dict(grids=False)
        document["labels"] = GridRows(index=np.asarray(mdp.label_index).reshape(mdp.shape),
                                      items=[sorted(ls) for ls in mdp.label_sets])
        document["values"] = GridRows(numbers=self.values_grid())
        document["policy"] = GridRows(index=np.where(none, len(mdp.actions), a).reshape(mdp.shape),
                                      items=[*mdp.actions, None])
        return document

    def _finite_memory_dict(self) -> dict:
        # The whole controller (memory layers and the automaton as memory update) of docs/ltl_mdp.md §3.
        return finite_memory_document(self)


def synthesize(mdp: GridMDP, formula: str, *, epsilon: float = 1e-6, method: str = "vi",
               finite: bool = False) -> Policy:
    """Return a policy maximizing the probability that the run from q0 satisfies ``formula`` ([PPFM §5.2]).

    Reach-avoid formulas ``phi1 U phi2`` and ``F phi2`` (propositional ``phi1``, ``phi2``; the report's
    ``!obstacle U goal1``) are solved here as ``Pmax[!avoid U target]`` with target = cells where ``phi2``
    holds and avoid = cells where neither holds, with a memoryless policy (one memory state). Every other
    formula goes to :func:`synthesize_ltl` (product with a deterministic parity automaton); this function
    is the one place that decides. With ``finite`` the formula is LTLf ([spec §12]) and always takes the
    product route, with the parity automaton of "some finite prefix of the run satisfies it"
    (:func:`ltlplan.automata.finite_parity_automaton`).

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
    finite
        Read ``formula`` on finite traces (LTLf): maximize the probability of reaching an accepting state
        of its deterministic finite automaton.

    Returns
    -------
    Policy

    Raises
    ------
    InputError
        On a bad formula (source ``"formula"``) or a bad ``epsilon`` / ``method``.

    Warns
    -----
    PrecisionWarning
        When ``epsilon`` is below what floating point can certify; ``Policy.epsilon`` is then the larger
        bound actually certified.
    AbstractionWarning
        When the probability is 0 because no run can satisfy the formula on the grid's labels
        (:func:`ltlplan.mdp.product.why_zero_on_grid`).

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
    >>> round(synthesize(mdp, "F goal1", finite=True).probability, 9)
    1.0
    """
    from ltlplan.automata import parse_formula
    from ltlplan.mdp.product import why_zero_on_grid
    from ltlplan.mdp.reachability import check_solver_options

    check_grid_mdp(mdp)
    epsilon = check_solver_options(epsilon, method)  # before Spot and the product: bad input, no work
    finite = flag_parameter(finite, "finite")
    canonical = parse_formula(formula, mdp.propositions)
    # A probability of 0 that no policy or noise explains is said, with why ([spec §10]); the numbers
    # are those of the solver all the same.
    why = why_zero_on_grid(mdp, canonical, finite=bool(finite))
    if why is not None:
        warnings.warn(f"{why}, so the probability is 0", AbstractionWarning, stacklevel=2)
    if finite:
        return synthesize_ltl(mdp, canonical, epsilon=epsilon, method=method, finite=True)
    return _synthesize(mdp, canonical, epsilon, method)


def check_grid_mdp(mdp: object) -> None:
    """Refuse anything but a :class:`GridMDP` as the ``mdp`` of a synthesis, in one message naming it.

    Examples
    --------
    >>> check_grid_mdp("fig3")
    Traceback (most recent call last):
    ...
    ltlplan.errors.InputError: mdp: expected a GridMDP (grid_mdp gives one), got 'fig3'
    """
    if not isinstance(mdp, GridMDP):
        raise InputError(f"expected a GridMDP (grid_mdp gives one), got {shown(mdp)}", source="mdp")


def _synthesize(mdp: GridMDP, canonical: str, epsilon: float, method: str) -> Policy:
    """:func:`synthesize` on checked input: reach-avoid by reachability, the rest by the product."""
    from ltlplan.automata import evaluate, reach_avoid_parts
    from ltlplan.mdp.reachability import max_reachability

    parts = reach_avoid_parts(canonical)
    if parts is None:
        return synthesize_ltl(mdp, canonical, epsilon=epsilon, method=method)
    phi1, phi2 = parts
    target = evaluate(phi2, mdp.label_sets)[mdp.label_index]
    avoid = ~evaluate(phi1, mdp.label_sets)[mdp.label_index] & ~target
    result = max_reachability(mdp.transitions, mdp.row_start, target, epsilon=epsilon, method=method,
                              avoid=avoid)
    values = result.values
    return Policy(mdp=mdp, formula=canonical, probability=float(values[mdp.initial]),
                  epsilon=_certified(result.certified_epsilon, epsilon), memory_initial=0,
                  memory_next=np.zeros((1, len(mdp.label_sets)), dtype=np.int64),
                  actions=result.choice[None, :].astype(np.int64), values=values[None, :],
                  success=target[None, :], failure=result.prob0[None, :],
                  stats={"method": method, "iterations": result.iterations, "seconds": result.seconds,
                         "lower": float(result.lower[mdp.initial]),
                         "upper": float(result.upper[mdp.initial]),
                         "prob1_states": int(result.prob1.sum()), "prob0_states": int(result.prob0.sum())})


def synthesize_ltl(mdp: GridMDP, formula: str, *, epsilon: float = 1e-6, method: str = "vi",
                   finite: bool = False) -> Policy:
    """Return a finite-memory policy maximizing the probability of an LTL ``formula`` ([PPFM §5.2]).

    The full-LTL route, which :func:`synthesize` takes for every formula that is not reach-avoid; called
    directly it solves any formula (reach-avoid ones included) through the product, which cross-checks the
    two routes. The memory is the state of the complete deterministic parity automaton of ``formula``; it
    is updated on the label of every visited cell, the start cell included ([spec §4]), exactly as
    :meth:`Policy.simulate` carries it. Values are computed for every cell as start ([spec §6]), each within
    the reported ``epsilon``. With ``finite`` the formula is LTLf ([spec §12]) and the automaton is
    :func:`ltlplan.automata.finite_parity_automaton`: its complete DFA with the accepting states made
    absorbing (priority 0), so that the parity route computes the maximum probability of reaching an
    accepting state of the DFA, i.e. of satisfying the formula on some finite prefix of the run.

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
    finite
        Read ``formula`` on finite traces (LTLf).

    Returns
    -------
    Policy
        Arrays indexed ``[memory, cell]``. Pairs that no run from any start cell can reach have value NaN,
        action ``-1`` and neither ``success`` nor ``failure`` set.

    Raises
    ------
    InputError
        On a syntax error or an unknown proposition (source ``"formula"``); a product too large for the
        memory (:class:`~ltlplan.errors.JobTooLargeError`, parameter ``cell``).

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
    from ltlplan.automata import finite_parity_automaton, parity_automaton
    from ltlplan.mdp.product import solve_ltl
    from ltlplan.mdp.reachability import check_solver_options

    check_grid_mdp(mdp)
    check_solver_options(epsilon, method)  # before Spot and the product: bad input, no work
    finite = flag_parameter(finite, "finite")
    automaton = (finite_parity_automaton if finite else parity_automaton)(formula, mdp.propositions)
    solution = solve_ltl(mdp, automaton, epsilon=epsilon, method=method)
    policy = _ltl_policy(mdp, automaton, solution, method=method,
                         epsilon=_certified(solution.reachability.certified_epsilon, epsilon))
    policy.finite = bool(finite)
    return policy


def _ltl_policy(mdp: GridMDP, automaton: ParityAutomaton, solution: LTLSolution, *, method: str,
                epsilon: float) -> Policy:
    """Lay the product-state arrays of ``solution`` out as ``[memory, cell]`` grids of a :class:`Policy`."""
    product = solution.product
    q, s = product.num_memory, product.num_cells
    values = np.full((q, s), np.nan)
    actions = np.full((q, s), -1, dtype=np.int64)
    success = np.zeros((q, s), dtype=bool)
    failure = np.zeros((q, s), dtype=bool)
    values[product.memory, product.cell] = solution.values
    actions[product.memory, product.cell] = solution.choice
    success[product.memory, product.cell] = solution.success
    failure[product.memory, product.cell] = solution.failure
    probability = float(solution.values[product.start[int(mdp.initial)]])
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
    return Policy(mdp=mdp, formula=automaton.formula, probability=probability, epsilon=epsilon,
                  memory_initial=int(automaton.initial),
                  memory_next=automaton.successors_for(mdp.label_sets).T.copy(), actions=actions,
                  values=values, success=success, failure=failure, automaton_hoa=automaton.hoa, stats=stats)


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

    Examples
    --------
    >>> import numpy as np
    >>> from ltlplan.mdp.grid import grid_mdp_from_labels
    >>> mdp = grid_mdp_from_labels(np.array([[0, 1]]), [frozenset({"a"}), frozenset({"b"})])
    >>> doc = finite_memory_document(synthesize(mdp, "G F a & G F b"))
    >>> doc["label_sets"], doc["label_index"]
    ([['a'], ['b']], [[0, 1]])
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


def _certified(achieved: float, asked: float) -> float:
    """The epsilon to report: the certified bound, with a PrecisionWarning where it misses the one asked."""
    achieved = float(achieved)
    if not achieved <= float(asked):
        warnings.warn(PrecisionWarning(
            f"epsilon: asked for {float(asked):.3g}, but floating point certifies the values only within "
            f"{achieved:.3g}; reporting {achieved:.3g}"), stacklevel=3)
    return achieved

