"""Planning for a team: roadmaps → joint product → certified lasso search → TeamPlan [spec §11].

The exact mode is described here; a team whose joint product does not fit the size guard goes to the
scalable mode (:mod:`ltlplan.planning.team.scalable`), or either is forced with ``team_mode``.

Every robot gets its own roadmap from :func:`ltlplan.roadmap.prm.build_roadmap` on its own map (its x0, its
footprint) with its own motion model and its own samples: robot 0 uses the run's seed (so a team of one is
exactly the single-robot run), robot i > 0 the seed ``SeedSequence([seed, i])`` derives, which is
deterministic and independent of the other robots. The joint product
(:func:`ltlplan.planning.team.product.joint_product`) is then searched by the one certified search,
:func:`ltlplan.planning.search.cheapest_lasso`, and every plan is verified
(:meth:`~ltlplan.planning.team.plan.TeamPlan.verify`) before it is returned.

Costs. ``team_cost="sum"`` (the sum of the robots' walked lengths) is additive over joint steps, so the
search's optimum is the team's optimum: certified. ``team_cost="max"`` (the largest walked length) is not
additive, and this mode does not search it exactly: it runs the certified search twice, with the summed
and with the per-step largest lengths as weights, and reports the candidate lasso of smaller largest
length. It is marked ``optimal=False`` unless that length meets the proven lower bound
(optimal sum) / k — since the largest of k numbers is at least their mean — and ``stats.method`` says so.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlplan.automata import formula_propositions
from ltlplan.errors import InputError, JobTooLargeError
from ltlplan.motion.base import motion_model
from ltlplan.planning.guided.guided import guided_roadmap
from ltlplan.planning.missions import check_construction, mission_automaton
from ltlplan.planning.planner import _shortest_period, check_search_budget
from ltlplan.planning.search import Lasso, cheapest_lasso, cheapest_path
from ltlplan.planning.team.guidance import guidance_formula
from ltlplan.planning.team.plan import TeamPlan
from ltlplan.planning.team.product import RobotGraph, check_joint_vertices, joint_product
from ltlplan.planning.team.scalable import plan_scalable
from ltlplan.roadmap.prm import build_roadmap, resolve_radius
from ltlplan.roadmap.sampling import check_sampler
from ltlplan.world.inputs import flag_parameter, integer_parameter, real_parameter
from ltlplan.world.team import Team, load_team, share_map_caches

if TYPE_CHECKING:
    from ltlplan.roadmap.transys import TransitionSystem

TEAM_COSTS = ("sum", "max")
TEAM_MODES = ("auto", "exact", "scalable")


def robot_seed(seed: int, index: int) -> int:
    """Robot ``index``'s roadmap seed (module docstring): ``seed`` for robot 0, derived for the others.

    Examples
    --------
    >>> robot_seed(7, 0), robot_seed(7, 1) == robot_seed(7, 1), robot_seed(7, 1) != robot_seed(7, 2)
    (7, True, True)
    """
    if index == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint32)[0])


def check_team_formula(formula: str, team: Team) -> str:
    """Return the formula stripped, or refuse ([spec §4]) a proposition the team does not have."""
    used = formula_propositions(formula)
    known = set(team.propositions)
    unknown = [p for p in used if p not in known]
    if unknown:
        plural = "propositions" if len(unknown) > 1 else "proposition"
        robots = {p.split(".", 1)[0] for p in unknown if "." in p} - set(team.names)
        why = f" (no robot named {', '.join(sorted(robots))}; the team is {', '.join(team.names)})" \
            if robots else ""
        raise InputError(f"unknown {plural} {', '.join(repr(p) for p in unknown)} in {formula!r}{why}; "
                         f"the scenario has: {', '.join(sorted(known))}", source="formula")
    return formula.strip()


def _check_options(team_cost: str, search_budget: float | None, team_mode: str = "auto") -> float | None:
    """Refuse a bad ``team_cost``, ``team_mode`` or ``search_budget``; return the budget (float or None)."""
    if team_cost not in TEAM_COSTS:
        raise InputError(f"must be one of {', '.join(TEAM_COSTS)}, got {team_cost!r}", source="team_cost")
    if team_mode not in TEAM_MODES:
        raise InputError(f"must be one of {', '.join(TEAM_MODES)}, got {team_mode!r}", source="team_mode")
    return check_search_budget(search_budget)


def check_team_sampler(sampler: object) -> str:
    """Return ``sampler`` if a team can use it: ``"uniform"`` or ``"guided"``.

    Examples
    --------
    >>> check_team_sampler("guided")
    'guided'
    """
    if sampler in ("uniform", "guided"):
        return str(sampler)
    check_sampler(sampler)  # an unknown name: the message lists the samplers
    raise InputError(f"the {sampler} sampler is for one robot; a team's roadmaps are sampled 'uniform' or "
                     "'guided'", source="sampler")


def plan_team_for(scenario: Any, formula: str, **options: Any) -> TeamPlan:
    """:func:`ltlplan.plan` on a team scenario: :func:`plan_team`, or with ``until_found``
    :func:`plan_team_until_found`, refusing the options that are per robot in a team (``robot``,
    ``turning_radius``)."""
    until_found = flag_parameter(options.pop("until_found", False), "until_found")
    max_samples = options.pop("max_samples", 10_000)
    defaults = {"robot": "point", "turning_radius": None}
    for name, default in defaults.items():
        if name in options and options.pop(name) != default:
            raise InputError("not available for a team scenario (each robot's model is in its team "
                             "entry)", source=name)
    if until_found:
        options.pop("samples", None)
        return plan_team_until_found(scenario, formula, max_samples=max_samples, **options)
    if max_samples != 10_000:
        raise InputError("applies only with until_found", source="max_samples")
    return plan_team(scenario, formula, **options)


def plan_team_until_found(scenario: Any, formula: str, *, radius: float = 0.2, seed: int = 0,
                          max_samples: int = 10_000, batch: int = 50, growth: float = 2.0,
                          **options: Any) -> TeamPlan:
    """The anytime mode for a team: plan with ``batch`` samples per robot, then with ``growth`` times as
    many, until a plan is found or ``max_samples`` per robot were tried (the last round is cut to exactly
    ``max_samples``).

    Every round rebuilds each robot's roadmap from the same per-robot seed, so for point robots a round's
    samples extend the previous round's (the uniform sampler draws them in order; the guided one draws
    each round anew, guided by that round's roadmap) and the rounds cost at
    most ``growth / (growth − 1)`` times the last one. Each round is :func:`plan_team` (the exact mode
    when the joint product fits, else, with ``team_mode="auto"``, the scalable one), so a found plan is
    certified or bounded exactly as there. ``radius`` is a fixed connection radius (``"auto"`` needs a
    sample count). The plan's ``until_found`` says ``stopped`` (``"found"`` or ``"max_samples"``), the
    ``rounds`` (samples per robot in each) and the ``seconds`` of all rounds. A formula no roadmap of the
    team can satisfy spends every round: the loop has no satisfiability check of its own for teams.

    Examples
    --------
    >>> p = plan_team_until_found("fig1_team", "G !obstacle & G F r1.goal1 & G F r2.goal3", radius=0.3,
    ...                           batch=10, max_samples=200)
    >>> p.found, p.until_found["stopped"], p.until_found["rounds"][-1] == p.samples
    (True, 'found', True)
    """
    if isinstance(radius, str):
        raise InputError("radius='auto' needs a sample count; the anytime mode (until_found) grows it",
                         source="radius")
    max_samples = integer_parameter(max_samples, "max_samples", minimum=1)
    batch = integer_parameter(batch, "batch", minimum=1)
    growth = real_parameter(growth, "growth", above=1.0)
    team = load_team(scenario)  # read once (maps and masks), refused before any round if bad
    rounds: list[int] = []
    start = time.perf_counter()
    size = min(batch, max_samples)
    while True:
        rounds.append(size)
        plan = plan_team(team, formula, samples=size, radius=radius, seed=seed, **options)
        if plan.found or size >= max_samples:
            break
        size = min(max_samples, max(size + 1, int(math.ceil(size * growth))))
    return dataclasses.replace(plan, until_found={"stopped": "found" if plan.found else "max_samples",
                                                   "max_samples": max_samples, "rounds": rounds,
                                                   "seconds": time.perf_counter() - start})


def plan_team(scenario: Any, formula: str, *, samples: int = 100, radius: float | str = 0.2, seed: int = 0,
              team_cost: str = "sum", search_budget: float | None = None, finite: bool = False,
              team_mode: str = "auto", construction: str = "spot", sampler: str = "uniform") -> TeamPlan:
    """Plan for a team ([spec §11]): the certified cheapest lasso of the joint product (exact mode), or,
    when that product is too large, the scalable mode (:mod:`ltlplan.planning.team.scalable`).

    Parameters
    ----------
    scenario
        A team scenario (file, mapping, built-in name) or a :class:`~ltlplan.world.team.Team`.
    formula
        LTL over ``NAME.label`` (robot NAME is in a region with that label) and plain labels (some robot).
    samples, radius, seed
        Each robot's roadmap: m samples, connection radius r (or ``"auto"``), the run's seed.
    team_cost
        ``"sum"`` (default, certified) or ``"max"`` (module docstring).
    search_budget
        Seconds for each lasso search (None: no limit).
    finite
        Read the formula on finite traces ([spec §12]): the cheapest joint path that satisfies it and stops
        (one Dijkstra search of the joint product with the finite-word automaton; exact mode only).
    team_mode
        ``"auto"`` (default: exact when the joint product fits the size guard, scalable otherwise),
        ``"exact"`` or ``"scalable"``; ``stats.method`` says which ran.
    construction
        ``"spot"`` (default) or ``"auto"``: how the automaton is made
        (:func:`~ltlplan.planning.missions.mission_automaton`).
    sampler
        ``"uniform"`` (default) or ``"guided"``: each robot's roadmap guided by what the formula asks of
        that robot (:mod:`ltlplan.planning.team.guidance`); the planning on the roadmaps is the same.

    Raises
    ------
    InputError
        A bad team, formula or parameter; a formula the scalable mode cannot decompose (naming the
        conjunct); with ``team_mode="exact"``, :class:`~ltlplan.errors.JobTooLargeError` when the joint
        product would not fit in memory.

    Examples
    --------
    >>> p = plan_team("fig1_team", "G !obstacle & G F r1.goal1 & G F r2.goal3", samples=40, radius=0.3)
    >>> p.found, p.optimal, bool(p.verify())
    (True, True, True)
    """
    team = load_team(scenario)
    text = check_team_formula(formula, team)
    _check_options(team_cost, search_budget, team_mode)   # before the roadmaps: refusals before heavy work
    check_construction(construction)
    sampler = check_team_sampler(sampler)
    start = time.perf_counter()
    roadmaps = []
    maps = [robot.region_map for robot in team.robots]
    for i, robot in enumerate(team.robots):
        share_map_caches(maps, i)
        model = motion_model(robot.robot, robot.turning_radius)
        model.space(robot.region_map)
        r = resolve_radius(radius, robot.region_map, samples, model)
        guide = guidance_formula(text, team, i) if sampler == "guided" else None
        if guide is None:
            ts = build_roadmap(robot.region_map, samples, r, seed=robot_seed(seed, i), robot=model)
        else:
            ts = guided_roadmap(robot.region_map, guide, samples, r, seed=robot_seed(seed, i), robot=model)
            ts.stats["guidance"] = guide
        roadmaps.append(ts)
    seconds = {"roadmap": time.perf_counter() - start}
    return plan_on_roadmaps(team, roadmaps, text, team_cost=team_cost, search_budget=search_budget,
                            seconds=seconds, samples=samples, seed=seed, finite=finite, team_mode=team_mode,
                            construction=construction)


def plan_on_roadmaps(team: Team, roadmaps: Sequence[TransitionSystem], formula: str, *,
                     team_cost: str = "sum",
                     search_budget: float | None = None, seconds: dict[str, float] | None = None,
                     samples: int | None = None, seed: int | None = None, finite: bool = False,
                     team_mode: str = "auto", construction: str = "spot") -> TeamPlan:
    """The synthesis of :func:`plan_team` on given roadmaps (one per robot, in the team's order; hand-made
    ones in tests): joint product, certified search, TeamPlan.

    Examples
    --------
    >>> from ltlplan.roadmap.transys import TransitionSystem
    >>> team = load_team("fig1_team")
    >>> line = [TransitionSystem.from_region_indices(np.array([r.initial, r.initial + [0, 0.05]]),
    ...                                              np.array([[0, 1]]), r.region_map) for r in team.robots]
    >>> p = plan_on_roadmaps(dataclasses.replace(team, separation=0.0), line, "G F (r1.free & r2.free)")
    >>> p.cost, p.prefix_states.tolist(), p.cycle_states.tolist()    # one robot shuttles, the other waits
    (0.1, [[], []], [[0, 1], [0, 0]])
    """
    text = check_team_formula(formula, team)
    search_budget = _check_options(team_cost, search_budget, team_mode)
    if len(roadmaps) != len(team.robots):
        raise InputError(f"expected one roadmap per robot ({len(team.robots)}), got {len(roadmaps)}",
                         source="roadmaps")
    seconds = dict(seconds or {})
    options: dict[str, Any] = dict(team_cost=team_cost, search_budget=search_budget, seconds=seconds,
                                   samples=samples, seed=seed)
    if team_mode == "scalable":
        if finite:
            raise InputError("the scalable mode plans lassos; a finite mission of a team takes the exact "
                             "mode", source="team_mode")
        return _scalable(team, roadmaps, text, "", **options)
    graphs = [RobotGraph.from_transition_system(r.name, ts) for r, ts in zip(team.robots, roadmaps,
                                                                                strict=True)]
    try:
        # The joint vertices first: a large team is refused before its formula is even translated.
        check_joint_vertices(graphs)
        start = time.perf_counter()
        automaton = mission_automaton(text, finite=finite, construction=construction)
        seconds["automaton"] = time.perf_counter() - start
        start = time.perf_counter()
        joint = joint_product(graphs, automaton, team.separation, with_max=team_cost == "max")
    except JobTooLargeError as exc:
        if team_mode == "exact" or finite:   # the scalable mode plans lassos only
            raise
        # [spec §11]: a joint product too large for the exact mode is the scalable mode's.
        return _scalable(team, roadmaps, text, f" (the exact mode's joint product does not fit: {exc})",
                         **options)
    product = joint.product
    seconds["product"] = time.perf_counter() - start
    start = time.perf_counter()
    search = cheapest_path if finite else cheapest_lasso
    lasso = search(product, search_budget=search_budget)
    method = "exact: certified cheapest lasso of the joint product"
    candidates = [lasso]
    if team_cost == "max" and lasso.found:
        assert joint.max_graph is not None
        candidates.append(search(dataclasses.replace(product, graph=joint.max_graph),
                                 search_budget=search_budget))
        method = ("exact product, max cost not searched exactly: the better of the sum-optimal and the "
                  "per-step-max-optimal lassos; lower bound = optimal sum / robots")
    seconds["search"] = time.perf_counter() - start
    uses_cars = any(ts.robot.has_heading for ts in roadmaps)
    common: dict[str, Any] = dict(
        formula=text, team=team, roadmaps=tuple(roadmaps), team_cost=team_cost, method=method,
        automaton_states=automaton.num_states, automaton_construction=automaton.construction,
        product_states=product.num_states,
        product_edges=product.num_edges, seconds=seconds, samples=samples,
        radius=roadmaps[0].stats.get("radius"), seed=seed, search_stats=dict(lasso.stats),
        separation_check=("none" if team.separation <= 0 or len(team.robots) < 2 else
                          "sampled along the curves (spacing <= min(separation/4, rho/20), with that "
                          "spacing as margin) for pairs with a car, exact for two point robots" if uses_cars
                          else "exact (closed-form minimum over each step)"), finite=finite)
    k = len(team.robots)
    empty = np.zeros((k, 0), dtype=np.int64)
    if not lasso.found:
        return TeamPlan(found=False, prefix_states=empty, cycle_states=empty, cost=None,
                        optimal=lasso.optimal, lower_bound=float(lasso.lower_bound), **common)
    best: TeamPlan | None = None
    for candidate in candidates:
        plan = _from_lasso(joint, candidate, common)
        if best is None or (plan.cost or 0.0) < (best.cost or 0.0):
            best = plan
    assert best is not None and best.cost is not None
    if team_cost == "sum":
        lower = best.cost if lasso.optimal else min(float(lasso.lower_bound), best.cost)
        return _verified(dataclasses.replace(best, optimal=lasso.optimal, lower_bound=lower))
    lower = float(lasso.lower_bound) / k
    optimal = best.cost <= lower * (1 + 1e-12)
    return _verified(dataclasses.replace(best, optimal=optimal, lower_bound=best.cost if optimal else lower))


def _scalable(team: Team, roadmaps: Sequence[TransitionSystem], formula: str, why: str, *, team_cost: str,
              search_budget: float | None, seconds: dict[str, float], samples: int | None,
              seed: int | None) -> TeamPlan:
    """The scalable mode's plan (:func:`~ltlplan.planning.team.scalable.plan_scalable`), verified; its
    ``method`` says the mode and ``why`` it ran."""
    # The exact mode is a remedy only where it was not the one that refused (``why`` is empty).
    remedy = "more --samples give each robot more plans to choose from" + (
        "" if why else ", or --team-mode exact for a team whose joint product fits")
    out = plan_scalable(team, roadmaps, formula, team_cost=team_cost, search_budget=search_budget,
                        remedy=remedy)
    seconds.update(out.pop("seconds"))
    k = len(team.robots)
    empty = np.zeros((k, 0), dtype=np.int64)
    lower = float(out["lower_bound"])
    common: dict[str, Any] = dict(
        formula=formula, team=team, roadmaps=tuple(roadmaps), team_cost=team_cost,
        method=out["method"] + why, seconds=seconds, samples=samples,
        radius=roadmaps[0].stats.get("radius"), seed=seed,
        separation_check=("none" if team.separation <= 0 or k < 2 else
                          "scheduled: exact closed-form minimum over each joint step, pair by pair"))
    if not out["found"]:
        return TeamPlan(found=False, prefix_states=empty, cycle_states=empty, cost=None,
                        optimal=not np.isfinite(lower), lower_bound=lower, **common)
    plan = TeamPlan(found=True, prefix_states=out["prefix_states"], cycle_states=out["cycle_states"],
                    cost=0.0, **common)
    lengths = plan.robot_lengths()
    cost = float(lengths.sum() if team_cost == "sum" else lengths.max())
    optimal = cost <= lower * (1 + 1e-12)
    return _verified(dataclasses.replace(plan, cost=cost, optimal=optimal,
                                         lower_bound=cost if optimal else min(lower, cost)))


def _verified(plan: TeamPlan) -> TeamPlan:
    """Every plan is verified before it is returned (a failure is a bug: PlanVerificationError)."""
    start = time.perf_counter()
    plan.verify()
    plan.seconds["verify"] = time.perf_counter() - start
    return plan


def _from_lasso(joint: Any, lasso: Lasso, common: dict[str, Any]) -> TeamPlan:
    """The TeamPlan of a product lasso: per-robot rows, a joint cycle walked k times reported once."""
    prefix = joint.robot_vertices(lasso.prefix)
    cycle = joint.robot_vertices(lasso.cycle)
    # The joint vertex of each cycle state: a cycle that repeats a shorter one is reported once ([spec §4]).
    period = _shortest_period(joint.product.ts_states[lasso.cycle])
    cycle = cycle[:, :period]
    plan = TeamPlan(found=True, prefix_states=prefix, cycle_states=cycle, cost=0.0, **common)
    lengths = plan.robot_lengths()
    cost = float(lengths.sum() if common["team_cost"] == "sum" else lengths.max())
    return dataclasses.replace(plan, cost=cost)
