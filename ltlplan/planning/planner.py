"""Planning end to end: scenario → roadmap T → Büchi automaton B → T × B → cheapest lasso → Plan ([PPFM §4]).

The stages are separate functions so that other planners (a guided sampler, an anytime loop that grows
the roadmap) can reuse them:

* :func:`plan` — the verb: a scenario and a formula in, a :class:`~ltlplan.planning.plan.Plan` out;
* :func:`plan_on_transition_system` — the synthesis of [PPFM §4.3] on a given roadmap T;
* :func:`plan_from_lasso` — turn a product lasso into a Plan in T's vertices.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlplan.automata import (
    BuchiAutomaton,
    FiniteAutomaton,
    implies_never,
    parse_formula,
    unsatisfiable_reason,
)
from ltlplan.errors import InputError
from ltlplan.motion.base import MotionModel, motion_model
from ltlplan.patterns import PatternAutomaton
from ltlplan.planning.missions import check_construction, mission_automaton, omega_automaton
from ltlplan.planning.plan import Plan
from ltlplan.planning.product import ProductGraph, build_product
from ltlplan.planning.search import Lasso, cheapest_lasso, cheapest_path
from ltlplan.roadmap.prm import Sampler, build_roadmap, check_radius, resolve_radius
from ltlplan.roadmap.sampling import check_sampler
from ltlplan.roadmap.transys import TransitionSystem
from ltlplan.world.inputs import flag_parameter, integer_parameter, real_parameter
from ltlplan.world.regions import RegionMap
from ltlplan.world.team import Team, load_team_or_map
from ltlplan.world.travel import travel_cost

if TYPE_CHECKING:
    from ltlplan.planning.team.plan import TeamPlan
    from ltlplan.roadmap.reachable import ReachableSampler


def check_search_budget(search_budget: float | None) -> float | None:
    """Return the budget in seconds as a float, or raise InputError unless it is None or a finite number
    >= 0 (the same number check as every real parameter, :func:`~ltlplan.world.inputs.real_parameter`).

    Examples
    --------
    >>> check_search_budget(None), check_search_budget(np.float32(2))
    (None, 2.0)
    >>> check_search_budget(-1)
    Traceback (most recent call last):
    ...
    ltlplan.errors.InputError: search_budget: must be a non-negative number of seconds, got -1
    """
    if search_budget is None:
        return None
    return real_parameter(search_budget, "search_budget", minimum=0, noun="number of seconds")


def plan(
    scenario: RegionMap | Team | str | os.PathLike | Mapping,
    formula: str,
    *,
    samples: int = 100,
    radius: float | str = 0.2,
    seed: int = 0,
    sampler: Sampler = "uniform",
    search_budget: float | None = None,
    until_found: bool = False,
    max_samples: int = 10_000,
    robot: str | MotionModel = "point",
    turning_radius: float | None = None,
    team_cost: str = "sum",
    finite: bool = False,
    team_mode: str = "auto",
    cost: str = "length",
    reverse_penalty: float = 1.0,
    construction: str = "spot",
) -> Plan | TeamPlan:
    """Plan a trajectory that satisfies an LTL formula on a scenario ([PPFM §4], Problem 3.1).

    Builds the roadmap of [PPFM §4.1–4.2] (Algorithm 1), translates the formula to a state-based Büchi
    automaton, and returns the cheapest accepting lasso of their product ([PPFM §4.3]; [spec §4]).
    ``sampler="guided"`` biases the samples towards what the automaton needs
    (:func:`ltlplan.planning.guided.guided.guided_roadmap`); ``sampler="reachable"`` draws them uniformly
    from the free space connected to x0, for a formula that implies ``G !obstacle``
    (:func:`reachable_sampler_for`); ``until_found=True`` grows the roadmap in
    batches until a lasso exists or ``max_samples`` are spent
    (:func:`ltlplan.planning.guided.anytime.plan_until_found`; ``samples`` is then unused).

    Parameters
    ----------
    scenario
        A RegionMap, a scenario file (YAML or JSON, [spec §1]), a mapping, or a built-in name (``"fig1"``).
    formula
        LTL over the scenario's propositions, in Spot's syntax ([spec §1, §4]).
    samples
        m, the number of PRM samples besides x0.
    radius
        r, the connection radius, or ``"auto"``: PRM*'s radius for ``samples``
        (:func:`ltlplan.roadmap.prm.prm_star_radius`; for a car, over its poses; not with ``until_found``).
    seed
        Seed of the sampler; the same seed gives the same plan.
    sampler
        ``"uniform"``, ``"guided"``, ``"reachable"`` or a batch sampler callable (:mod:`ltlplan.roadmap.prm`).
    search_budget
        Seconds for the lasso search, None for no limit; see :func:`ltlplan.planning.search.cheapest_lasso`.
    until_found, max_samples
        The anytime mode and its sample budget.
    robot
        ``"point"`` (default, [spec §3]), ``"dubins"`` or ``"reeds-shepp"`` ([spec §9]; 2-D scenarios), or
        a :class:`~ltlplan.motion.base.MotionModel`.
    turning_radius
        ρ > 0 of a car-like robot.
    team_cost
        A team scenario's cost, ``"sum"`` or ``"max"``; with a team the result is a
        :class:`~ltlplan.planning.team.plan.TeamPlan` (:func:`ltlplan.planning.team.planner.plan_team`).
    finite
        Read ``formula`` on finite traces (LTLf, [spec §12]): the plan is the cheapest path from x0 whose
        finite word satisfies it, with no cycle (:func:`~ltlplan.planning.search.cheapest_path`, one
        Dijkstra search, always certified optimal; ``search_budget`` does not apply). Not with
        ``sampler="guided"`` or ``until_found``, which steer by the Büchi automaton.
    team_mode
        A team scenario's planner: ``"auto"`` (exact when the joint product fits, else scalable),
        ``"exact"`` or ``"scalable"`` (:mod:`ltlplan.planning.team.scalable`).
    cost
        What a step costs: ``"length"`` (default, [spec §4]) or ``"time"``, its travel time
        ∫ ds / v at v = min(max_speed, the speed masks' limit) ([spec §8]; the map needs ``max_speed``,
        :mod:`ltlplan.world.travel`). The plan is certified cheapest for that cost; the connection radius
        stays a bound on length.
    reverse_penalty
        K ≥ 1 (default 1), ``robot="reeds-shepp"`` only: a metre (with ``cost="time"``, a second) driven in
        reverse costs K. The edge's curve stays OMPL's length-shortest path; its cost is that curve's
        penalised cost, so optimality is over the roadmap with those curves ([spec §9]).
    construction
        ``"spot"`` (default): Spot's translation, the B of [spec §4]; ``"auto"``: a formula that is a
        mission pattern (a visit, sequenced or ordered visit, patrol or sequenced patrol of goals, with
        ``G !o``: :mod:`ltlplan.patterns`) gets its automaton written directly, in microseconds, and the
        plan is certified cheapest over that product, whose optimum may be lower than Spot's
        (:mod:`ltlplan.planning.missions`). ``stats.automaton`` says which was used.

    Every parameter after ``formula`` is keyword-only; passing ``samples`` … ``search_budget`` by
    position still works, with a DeprecationWarning.

    Returns
    -------
    Plan or TeamPlan

    Raises
    ------
    InputError
        Bad scenario, formula (syntax, unknown proposition), or parameter.

    Examples
    --------
    >>> p = plan("fig1", "G(!obstacle & F goal1 & F goal2 & F goal3)", samples=200, radius=0.2, seed=0)
    >>> p.found, p.optimal, bool(p.verify())
    (True, True, True)
    >>> car = plan("fig1", "F goal1 & G !obstacle", samples=300, radius=0.4, robot="dubins",
    ...            turning_radius=0.05, seed=0)
    >>> car.found, bool(car.verify())
    (True, True)
    >>> once = plan("fig1", "G !obstacle & F(goal1 & F goal2)", samples=200, seed=0, finite=True)
    >>> once.cycle_states.tolist(), int(once.prefix_states[0]), bool(once.verify())
    ([], 0, True)
    """
    region_map = load_team_or_map(scenario)
    if isinstance(region_map, Team):  # a team of robots ([spec §11]): the joint planner
        from ltlplan.planning.team.planner import plan_team_for

        if not (isinstance(cost, str) and cost == "length") or reverse_penalty != 1:
            # A team's cost is the sum or the largest of its robots' path lengths ([spec §11]).
            raise InputError("a team's cost is its robots' path lengths (team_cost sum or max); travel "
                             "time and the reverse penalty are for one robot",
                             source="cost" if cost != "length" else "reverse_penalty")

        return plan_team_for(region_map, formula, samples=samples, radius=radius, seed=seed, sampler=sampler,
                             search_budget=search_budget, until_found=until_found, max_samples=max_samples,
                             robot=robot, turning_radius=turning_radius, team_cost=team_cost, finite=finite,
                             team_mode=team_mode, construction=construction)
    if team_cost != "sum":
        raise InputError("applies only to a scenario with a team", source="team_cost")
    if team_mode != "auto":
        raise InputError("applies only to a scenario with a team", source="team_mode")
    finite = flag_parameter(finite, "finite")
    until_found = flag_parameter(until_found, "until_found")
    construction = check_construction(construction)
    if finite and (until_found or (isinstance(sampler, str) and sampler == "guided")):
        raise InputError("finite missions take a uniform roadmap of a given size; the guided sampler and "
                         "the anytime mode steer by the Büchi automaton",
                         source="until_found" if until_found else "sampler")
    # Every parameter is checked before the formula reaches Spot, with the messages the roadmap builder
    # would give later ([spec §10]: one message naming the parameter, no work done on bad input).
    radius = check_radius(radius)
    if until_found:
        max_samples = integer_parameter(max_samples, "max_samples", minimum=1)
    else:
        samples = integer_parameter(samples, "samples")
    integer_parameter(seed, "seed")
    search_budget = check_search_budget(search_budget)
    check_sampler(sampler, allow_callable=not until_found)
    model = motion_model(robot, turning_radius)
    model.space(region_map)  # refuses a car on an n-D map before any work
    costing = travel_cost(region_map, cost, reverse_penalty)
    model.check_cost(costing)
    car = model.has_heading
    if until_found and isinstance(radius, str):
        raise InputError("radius='auto' needs a sample count; the anytime mode (until_found) grows it",
                         source="radius")
    text = parse_formula(formula, region_map.propositions)
    if until_found:
        from ltlplan.planning.guided.anytime import plan_until_found  # it imports this module

        steering = omega_automaton(text, region_map.propositions, construction=construction)
        return plan_until_found(region_map, steering, radius=radius, seed=seed, sampler=sampler,  # type: ignore[arg-type]
                                max_samples=max_samples, search_budget=search_budget, robot=model,
                                cost=costing)
    automaton = None
    start = time.perf_counter()
    radius = resolve_radius(radius, region_map, samples, model)
    reachable = None
    if isinstance(sampler, str) and sampler == "reachable":
        reachable = reachable_sampler_for(region_map, text, finite=bool(finite))
    if isinstance(sampler, str) and sampler == "guided":
        from ltlplan.planning.guided.guided import guided_roadmap

        automaton = omega_automaton(text, region_map.propositions, construction=construction)
        extra: dict[str, Any] = {"robot": model} if car else {}
        ts = guided_roadmap(region_map, automaton, samples, radius, seed=seed, **extra)
    else:
        ts = build_roadmap(region_map, samples, radius, seed=seed, sampler=reachable or sampler, robot=model)
        if reachable is not None:
            ts.stats["reachable_fraction"] = reachable.cells.fraction
    ts = ts.with_cost(costing)
    roadmap_seconds = time.perf_counter() - start
    result = plan_on_transition_system(ts, text, search_budget=search_budget, automaton=automaton,
                                       roadmap_seconds=roadmap_seconds, finite=bool(finite),
                                       construction=construction)
    if not result.found:
        # Only a failed run pays for the check; a found plan proves the formula satisfiable anyway.
        record_no_plan(ts, why_no_trajectory(region_map, text, finite=bool(finite)), finite=bool(finite))
    return result


def reachable_sampler_for(region_map: RegionMap, formula: str, *, finite: bool = False) -> ReachableSampler:
    """The ``"reachable"`` batch sampler for ``formula`` on ``region_map``, or refuse where it is unsound.

    Sampling only the free space connected to x0 (:mod:`ltlplan.roadmap.reachable`) gives the same
    distribution of results as uniform sampling on D exactly when no plan can use a sample outside it,
    which holds for a formula that implies ``G !obstacle`` (the map's ``obstacle_label``): decided by Spot
    over the map's letters, starting with J(x0) (:func:`ltlplan.automata.implies_never`; on finite traces
    with ``finite``). Any other formula is refused, as is a map that is not 2-D.

    Raises
    ------
    InputError
        ``source="sampler"``, one message saying why.

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> reachable_sampler_for(fig1(), "G !obstacle & F goal1").__name__
    'reachable'
    >>> reachable_sampler_for(fig1(), "F goal1")
    Traceback (most recent call last):
    ...
    ltlplan.errors.InputError: sampler: 'reachable' samples only the free space connected to x0, which ...
    """
    label = region_map.obstacle_label
    x0 = np.asarray(region_map.initial, dtype=float)[:region_map.dim].reshape(1, -1)
    if not implies_never(formula, label, region_map.propositions, map_letters(region_map),
                         frozenset(region_map.label(x0)[0]), finite=finite):
        raise InputError(f"'reachable' samples only the free space connected to x0, which is sound only for "
                         f"a formula that implies G !{label}; {formula!r} lets a plan touch {label!r} "
                         "(use sampler uniform)", source="sampler")
    from ltlplan.roadmap.reachable import ReachableSampler, reachable_cells  # scipy.ndimage: only here

    return ReachableSampler(reachable_cells(region_map))


def map_letters(region_map: RegionMap) -> tuple[frozenset[str], ...]:
    """The label sets that points of D carry ([spec §1]): every letter a trajectory can read.

    Each region has positive area (a region of zero area is refused, a map's zone that lost its area
    becomes an unused label, [spec §8]), so each region's label set is carried by its interior points. The
    free label is a letter iff the free region is not empty: D minus the closed regions is open in D, so
    it is empty exactly when its measure is 0. In 2-D that is shapely's area of the free region; an n-D
    map is made of boxes, whose breakpoints cut D into cells on which the label is constant, and a cell
    centre in no region shows a free cell (beyond about 10⁶ cells the free label is kept, which can only
    make the impossibility test below weaker, never wrong). Unused labels hold nowhere and are in no letter.
    """
    letters = list(dict.fromkeys(region.labels for region in region_map.regions))
    if _free_region_nonempty(region_map):
        letters.append(frozenset({region_map.free_label}))
    return tuple(letters)


_MAX_FREE_CELLS = 1 << 20  # cells of the n-D box decomposition that map_letters may visit


def _free_region_nonempty(region_map: RegionMap) -> bool:
    if not region_map.regions:
        return True
    if region_map.dim == 2:
        return float(region_map.free_geometry.area) > 0.0
    boxes = [r.box for r in region_map.regions]
    if any(box is None for box in boxes):  # pragma: no cover - n-D regions are boxes ([spec §1])
        return True
    bounds = np.asarray(region_map.bounds, dtype=float)
    cuts = [np.unique(np.clip(np.concatenate([[lo, hi], *[box[k] for box in boxes if box is not None]]),
                              lo, hi))
            for k, (lo, hi) in enumerate(bounds)]
    if np.prod([len(c) - 1 for c in cuts], dtype=float) > _MAX_FREE_CELLS:
        return True
    centres = np.meshgrid(*[(c[1:] + c[:-1]) / 2 for c in cuts], indexing="ij")
    points = np.stack([g.ravel() for g in centres], axis=1)
    return bool((region_map.region_index(points) == region_map.free_index).any())


def why_no_trajectory(region_map: RegionMap, formula: str, *, finite: bool = False) -> str | None:
    """None, or why no trajectory on any roadmap of ``region_map`` can satisfy ``formula`` ([spec §10]).

    Every vertex of every roadmap carries one letter of :func:`map_letters` and the word starts with
    J(x0) ([spec §4]), so if no word over those letters starting with J(x0) satisfies the formula
    (:func:`ltlplan.automata.unsatisfiable_reason`, exact), no roadmap of any size, for any robot, has a
    plan. The converse does not hold: adjacency is ignored (a goal walled off from x0 passes this test),
    so None promises nothing. With ``finite`` the words are finite (LTLf, [spec §12]): a path that stops
    reads a finite word over the same letters, starting with J(x0).

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> why_no_trajectory(fig1(), "G !obstacle & F goal1") is None
    True
    >>> why_no_trajectory(fig1(), "F(goal1 & goal2)")
    "no trajectory can satisfy 'F(goal1 & goal2)' on fig1's labels: the only label sets are ..."
    >>> why_no_trajectory(fig1(), "F goal1 & G !goal1", finite=True)
    "no trajectory can satisfy 'F goal1 & G !goal1' on fig1's labels: the formula has no model at all"
    """
    x0 = np.asarray(region_map.initial, dtype=float)[:region_map.dim].reshape(1, -1)
    first = frozenset(region_map.label(x0)[0])
    reason = unsatisfiable_reason(formula, map_letters(region_map), first, start="x0",
                                  propositions=region_map.propositions, finite=finite)
    if reason is None:
        return None
    return f"no trajectory can satisfy {formula!r} on {region_map.name or 'the scenario'}'s labels: {reason}"


def record_no_plan(ts: TransitionSystem, impossible: str | None, *, finite: bool = False) -> None:
    """Say in ``ts.stats`` (the plan JSON's ``stats``) why a run found no plan: ``satisfiable_on_labels``
    and ``reason``, ``impossible`` (:func:`why_no_trajectory`) or that this roadmap has no lasso (no
    satisfying path, for a finite mission)."""
    what = "satisfying path" if finite else "accepting lasso"
    ts.stats["satisfiable_on_labels"] = impossible is None
    ts.stats["reason"] = impossible or f"this roadmap has no {what}; a larger or different one may"


def plan_on_transition_system(
    ts: TransitionSystem,
    formula: str,
    *,
    search_budget: float | None = None,
    automaton: BuchiAutomaton | FiniteAutomaton | PatternAutomaton | None = None,
    roadmap_seconds: float | None = None,
    finite: bool = False,
    construction: str = "spot",
) -> Plan:
    """Synthesize the cheapest satisfying lasso of a given transition system ([PPFM §4.3]; [spec §4]).

    With ``finite`` the formula is LTLf and the result the cheapest satisfying path that stops
    ([spec §12]): the product with the finite-word automaton and :func:`cheapest_path`.

    Parameters
    ----------
    ts
        The roadmap T (from :func:`ltlplan.roadmap.prm.build_roadmap`, or hand-made).
    formula
        LTL over ``ts.propositions``.
    search_budget
        Seconds for the lasso search (None: no limit).
    automaton
        B, when the caller already has it (an anytime loop translates the formula once); with ``finite``
        a :class:`~ltlplan.automata.FiniteAutomaton`. Default: :func:`mission_automaton`.
    roadmap_seconds
        Seconds the roadmap took, for the Plan's per-stage timings; default ``ts.stats``' total.
    finite
        Read the formula on finite traces (LTLf).
    construction
        How B is made when ``automaton`` is None (:func:`~ltlplan.planning.missions.mission_automaton`).

    Returns
    -------
    Plan

    Examples
    --------
    >>> ts = TransitionSystem.from_arrays([[0, 0], [1, 0], [1.5, 0], [1.9, 0]], [[0, 1], [1, 2], [2, 3]],
    ...                                   [{"a"}, {"a"}, {"b"}, {"a"}])
    >>> p = plan_on_transition_system(ts, "G F b")
    >>> p.prefix_states.tolist(), p.cycle_states.tolist(), p.cost
    ([0], [1, 2], 2.0)
    >>> p = plan_on_transition_system(ts, "F b", finite=True)
    >>> p.prefix_states.tolist(), p.cycle_states.tolist(), p.cost
    ([0, 1, 2], [], 1.5)
    """
    search_budget = check_search_budget(search_budget)
    seconds = {"roadmap": float(roadmap_seconds if roadmap_seconds is not None
                                else ts.stats.get("seconds", {}).get("total", 0.0))}
    start = time.perf_counter()
    if automaton is None:
        automaton = mission_automaton(formula, ts.propositions, finite=finite, construction=construction)
    if finite != isinstance(automaton, FiniteAutomaton):
        raise ValueError("a finite mission takes a FiniteAutomaton, an infinite one a BuchiAutomaton")
    seconds["automaton"] = time.perf_counter() - start
    start = time.perf_counter()
    product = build_product(ts, automaton)
    seconds["product"] = time.perf_counter() - start
    start = time.perf_counter()
    lasso = cheapest_path(product) if finite else cheapest_lasso(product, search_budget=search_budget)
    seconds["search"] = time.perf_counter() - start
    return plan_from_lasso(ts, automaton, product, lasso, seconds, finite=finite)


def _shortest_period(cycle: np.ndarray) -> int:
    """Return the least d dividing len(cycle) such that the cycle is its first d states repeated."""
    m = len(cycle)
    for d in range(1, m):
        if m % d == 0 and np.array_equal(cycle, np.tile(cycle[:d], m // d)):
            return d
    return m


def plan_from_lasso(ts: TransitionSystem, automaton: BuchiAutomaton | FiniteAutomaton | PatternAutomaton,
                    product: ProductGraph, lasso: Lasso, seconds: dict[str, float], *,
                    finite: bool = False) -> Plan:
    """Return the Plan of a product lasso, in T's vertices ([spec §4]); with ``finite``, of a product path
    (:func:`~ltlplan.planning.search.cheapest_path`, empty cycle, [spec §12]).

    The prefix and cycle are the T components of the product states. When the product cycle walks one
    cycle of T several times (the automaton needing more than one round), the T cycle is reported once:
    the word is the same, and the cost reported is that of what is reported ([spec §4]).
    """
    stats = ts.stats
    common: dict[str, Any] = dict(
        formula=automaton.formula,
        transition_system=ts,
        automaton_states=automaton.num_states,
        automaton_construction=automaton.construction,
        product_states=product.num_states,
        product_edges=product.num_edges,
        seconds=dict(seconds),
        samples=stats.get("samples"),
        radius=stats.get("radius"),
        seed=stats.get("seed"),
        sampler=stats.get("sampler"),
        search_stats=dict(lasso.stats),
        finite=finite,
    )
    empty = np.zeros(0, dtype=np.int64)
    if not lasso.found:
        return Plan(found=False, prefix_states=empty, cycle_states=empty, cost=None, optimal=lasso.optimal,
                    lower_bound=float(lasso.lower_bound), **common)
    vertex = product.ts_states
    prefix = vertex[lasso.prefix]
    cycle = vertex[lasso.cycle]
    cost = float(lasso.cost)
    period = _shortest_period(cycle)
    if period < len(cycle):
        cycle = cycle[:period]
        walk = np.concatenate([prefix, cycle, cycle[:1]])
        cost = float(ts.step_costs(walk[:-1], walk[1:]).sum())
    lower = cost if lasso.optimal else min(float(lasso.lower_bound), cost)
    return Plan(found=True, prefix_states=prefix, cycle_states=cycle, cost=cost, optimal=lasso.optimal,
                lower_bound=lower, **common)
