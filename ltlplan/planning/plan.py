"""Results of planning: :class:`Plan`, which can check and draw itself ([PPFM §4.3–4.4]; [spec §4, §7]).

A plan is a lasso of the roadmap T: ``prefix_states`` (starting at vertex 0) followed by ``cycle_states``
repeated forever. :meth:`Plan.verify` re-checks it from first principles, sharing no code with the search:
the edges against T, the segments against the continuous map, the cost against the walked length, and
the word against the formula with Spot's own word acceptance.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ltlplan.automata import accepts_lasso
from ltlplan.roadmap.transys import TransitionSystem

if TYPE_CHECKING:
    from matplotlib.axes import Axes


class PlanVerificationError(AssertionError):
    """A plan failed :meth:`Plan.verify`; ``check`` holds the full report."""

    def __init__(self, check: PlanCheck) -> None:
        self.check = check
        super().__init__("plan failed verification: " + "; ".join(check.failures))


@dataclass(frozen=True)
class PlanCheck:
    """Report of :meth:`Plan.verify`.

    Attributes
    ----------
    passed
        Name of each check that ran and whether it passed: ``structure`` (lasso shape, [spec §4]),
        ``edges`` (every step is an edge of T), ``labels`` (T's labels agree with the map), ``simple``
        (every segment is simple in the map, [spec §2]), ``radius`` (no segment longer than r), ``cost``
        (the reported cost is the walked length) and ``accepted`` (Spot accepts the lasso's word).
    failures
        One message per failed check, naming the offending step.
    skipped
        Checks that could not run, with the reason (a hand-made T has no map and no radius).
    """

    passed: dict[str, bool] = field(default_factory=dict)
    failures: tuple[str, ...] = ()
    skipped: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """Whether every check that ran passed."""
        return not self.failures

    def __bool__(self) -> bool:
        return self.ok


@dataclass(frozen=True, eq=False)
class Plan:
    """A motion plan: the cheapest accepting lasso of the roadmap T for an LTL formula ([PPFM §4.3]).

    Attributes
    ----------
    found
        Whether T has a trajectory satisfying the formula (exact, whatever the search budget).
    formula
        The formula, in Spot's syntax.
    prefix_states, cycle_states
        Vertex indices of T ([spec §4]): the prefix starts at vertex 0 and is empty only when
        ``cycle_states[0] == 0``; the cycle is never empty when found. Both empty when not found.
    cost
        Euclidean length of every edge walked once (prefix, the edge into the cycle, the cycle and its
        closing edge); None when not found.
    optimal
        Whether ``cost`` is proven minimal over the accepting lassos of T × B ([spec §4]). False only when
        a ``search_budget`` ran out.
    lower_bound
        Certified lower bound on the optimal cost (``== cost`` when optimal, ``inf`` when not found).
    transition_system
        The roadmap T the plan runs on.
    automaton_states
        Number of states of the Büchi automaton B.
    product_states, product_edges
        Size of the reachable part of T × B.
    seconds
        Seconds per stage: ``roadmap``, ``automaton``, ``product``, ``search``.
    samples, radius, seed, sampler
        The roadmap's parameters (None for a hand-made T).
    search_stats
        Counters of the lasso search (:class:`ltlplan.planning.product.Lasso`).

    Examples
    --------
    >>> from ltlplan.planning.planner import plan
    >>> p = plan("fig1", "G !obstacle & G F goal1", samples=100, seed=0)
    >>> p.found, int(p.prefix_states[0]), p.verify().ok
    (True, 0, True)
    >>> sorted(p.to_json_dict())
    ['cost', 'cycle', 'cycle_states', 'formula', 'found', 'prefix', 'prefix_states', 'roadmap', 'stats']
    """

    found: bool
    formula: str
    prefix_states: np.ndarray
    cycle_states: np.ndarray
    cost: float | None
    optimal: bool
    lower_bound: float
    transition_system: TransitionSystem
    automaton_states: int = 0
    product_states: int = 0
    product_edges: int = 0
    seconds: dict[str, float] = field(default_factory=dict)
    samples: int | None = None
    radius: float | None = None
    seed: int | None = None
    sampler: str | None = None
    search_stats: dict = field(default_factory=dict)

    @property
    def prefix(self) -> np.ndarray:
        """(len(prefix_states), n) coordinates of the prefix."""
        return self.transition_system.points[self.prefix_states]

    @property
    def cycle(self) -> np.ndarray:
        """(len(cycle_states), n) coordinates of the cycle."""
        return self.transition_system.points[self.cycle_states]

    def walked_steps(self) -> np.ndarray:
        """Return the (k, 2) vertex pairs walked once, in order: prefix, into the cycle, cycle, closing."""
        if not self.found:
            return np.zeros((0, 2), dtype=np.int64)
        walk = np.concatenate([self.prefix_states, self.cycle_states, self.cycle_states[:1]]).astype(np.int64)
        return np.stack([walk[:-1], walk[1:]], axis=1)

    def verify(self, *, strict: bool = True) -> PlanCheck:
        """Check the plan independently of the search that produced it ([PPFM §4.3]; [spec §2–§4]).

        The checks: the lasso's shape ([spec §4]); every step, including last(prefix) → cycle[0] and
        last(cycle) → cycle[0], is an edge of T; T's labels agree with ``region_map.label`` at the
        vertices; every segment is simple in the continuous map (``region_map.simple_edges``) and no
        longer than the radius; the reported cost equals the walked length (relative 1e-9); and the word
        J(prefix) J(cycle)^ω is accepted by Spot (:func:`ltlplan.automata.accepts_lasso`), with the labels
        recomputed from the map when there is one. A plan with ``found=False`` only has its shape checked.

        Parameters
        ----------
        strict
            Raise :class:`PlanVerificationError` when a check fails (default); otherwise return the
            report either way.

        Returns
        -------
        PlanCheck
        """
        ts = self.transition_system
        passed: dict[str, bool] = {}
        failures: list[str] = []
        skipped: list[str] = []

        def record(name: str, problem: str | None) -> None:
            passed[name] = problem is None
            if problem is not None:
                failures.append(f"{name}: {problem}")

        prefix = np.asarray(self.prefix_states, dtype=np.int64)
        cycle = np.asarray(self.cycle_states, dtype=np.int64)
        record("structure", _structure_problem(self.found, prefix, cycle, self.cost, ts.num_states))
        if self.found and passed["structure"]:
            steps = self.walked_steps()
            record("edges", _edge_problem(ts, steps))
            starts, ends = ts.points[steps[:, 0]], ts.points[steps[:, 1]]
            lengths = np.linalg.norm(ends - starts, axis=1)
            region_map = ts.region_map
            walk = np.concatenate([prefix, cycle])
            if region_map is None:
                skipped += ["labels: no region map", "simple: no region map"]
                labels = [ts.label_sets[k] for k in ts.label_index[walk]]
            else:
                labels = region_map.label(ts.points[walk])
                in_t = [ts.label_sets[k] for k in ts.label_index[walk]]
                wrong = [i for i, (a, b) in enumerate(zip(labels, in_t, strict=True)) if a != b]
                record("labels", None if not wrong else
                       f"vertex {walk[wrong[0]]} is labelled {sorted(in_t[wrong[0]])} in T but "
                       f"{sorted(labels[wrong[0]])} in the map")
                simple = np.asarray(region_map.simple_edges(starts, ends), dtype=bool)
                bad = np.flatnonzero(~simple)
                record("simple", None if not len(bad) else
                       f"step {bad[0]} ({steps[bad[0], 0]} -> {steps[bad[0], 1]}) is not a simple edge")
            radius = self.radius if self.radius is not None else ts.stats.get("radius")
            if radius is None:
                skipped.append("radius: radius unknown")
            else:
                # The roadmap compares the length of the i < j orientation: use the same arithmetic.
                lo, hi = np.minimum(steps[:, 0], steps[:, 1]), np.maximum(steps[:, 0], steps[:, 1])
                canonical = np.linalg.norm(ts.points[hi] - ts.points[lo], axis=1)
                long = np.flatnonzero(canonical > radius)
                record("radius", None if not len(long) else
                       f"step {long[0]} has length {canonical[long[0]]:.6g} > r = {radius:.6g}")
            walked = float(lengths.sum())
            record("cost", None if abs(walked - float(self.cost)) <= 1e-9 * max(1.0, walked) else
                   f"reported {self.cost!r} but the walk is {walked!r} long")
            accepted = accepts_lasso(self.formula, labels[:len(prefix)], labels[len(prefix):])
            record("accepted", None if accepted else "Spot rejects the word prefix (cycle)^ω")
        check = PlanCheck(passed=passed, failures=tuple(failures), skipped=tuple(skipped))
        if strict and not check.ok:
            raise PlanVerificationError(check)
        return check

    def to_json_dict(self) -> dict:
        """Return the ``plan --json`` object of [spec §7].

        ``found``, ``formula``, ``cost`` (null when not found), ``prefix_states``, ``cycle_states``,
        ``prefix``, ``cycle`` (coordinates), ``roadmap`` (:meth:`TransitionSystem.to_json_dict`) and
        ``stats``: samples, radius, seed, sampler, seconds per stage, and the search's optimal, lower_bound
        (null when infinite), automaton and product sizes.
        """
        lower = self.lower_bound if np.isfinite(self.lower_bound) else None
        return {
            "found": bool(self.found),
            "formula": self.formula,
            "cost": float(self.cost) if self.found and self.cost is not None else None,
            "prefix_states": [int(v) for v in self.prefix_states],
            "cycle_states": [int(v) for v in self.cycle_states],
            "prefix": self.prefix.tolist(),
            "cycle": self.cycle.tolist(),
            "roadmap": self.transition_system.to_json_dict(),
            "stats": {
                "samples": self.samples,
                "radius": self.radius,
                "seed": self.seed,
                "sampler": self.sampler,
                "seconds": {k: float(v) for k, v in self.seconds.items()},
                "optimal": bool(self.optimal),
                "lower_bound": None if lower is None else float(lower),
                "automaton_states": int(self.automaton_states),
                "product_states": int(self.product_states),
                "product_edges": int(self.product_edges),
            },
        }

    def plot(self, ax: Axes | None = None, **kwargs) -> Axes:
        """Draw the plan over its map and roadmap ([PPFM Fig. 2 (f)]): :func:`~ltlplan.viz.plan.plot_plan`."""
        from ltlplan.viz.plan import plot_plan

        return plot_plan(self, ax=ax, **kwargs)


def _structure_problem(found: bool, prefix: np.ndarray, cycle: np.ndarray, cost: float | None,
                       num_states: int) -> str | None:
    """Return what is wrong with the lasso's shape ([spec §4]), or None."""
    if not found:
        if len(prefix) or len(cycle) or cost is not None:
            return "a plan that was not found must have empty prefix and cycle and no cost"
        return None
    if len(cycle) == 0:
        return "the cycle is empty"
    if cost is None or not np.isfinite(cost):
        return f"the cost {cost!r} is not a finite number"
    walk = np.concatenate([prefix, cycle])
    if walk.min() < 0 or walk.max() >= num_states:
        return f"a state lies outside 0..{num_states - 1}"
    if len(prefix) == 0 and cycle[0] != 0:
        return f"the prefix is empty but the cycle starts at {cycle[0]}, not at vertex 0"
    if len(prefix) and prefix[0] != 0:
        return f"the prefix starts at {prefix[0]}, not at vertex 0"
    return None


def _edge_problem(ts: TransitionSystem, steps: np.ndarray) -> str | None:
    """Return the first step that is not an edge of T, or None."""
    n = ts.num_states
    lo, hi = np.minimum(steps[:, 0], steps[:, 1]), np.maximum(steps[:, 0], steps[:, 1])
    known = ts.edges[:, 0].astype(np.int64) * n + ts.edges[:, 1]
    bad = np.flatnonzero(~np.isin(lo * n + hi, known))
    if len(bad):
        return f"step {bad[0]} ({steps[bad[0], 0]} -> {steps[bad[0], 1]}) is not an edge of T"
    return None
