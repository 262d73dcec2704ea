"""The team branch of ``ltlplan plan``: a scenario with ``team:`` ([spec §11]).

Exit status 0 when a plan was found, 1 when the joint product has none (the JSON with ``"found": false``
and every robot's roadmap is still written, unless ``--waypoints`` or ``--animate`` needs a plan), 2 on
bad input, including a joint product too large for ``--team-mode exact`` and a formula that the scalable
mode cannot decompose.
"""

from __future__ import annotations

import argparse
from typing import Any

import yaml

from ltlplan.cli.common import EXIT_NOT_FOUND, EXIT_OK, Context
from ltlplan.cli.outputs import Target
from ltlplan.errors import InputError

DEFAULT_SAMPLES = 100


def _refuse_single_robot_options(args: argparse.Namespace) -> None:
    """Options that a team scenario sets per robot, or that the exact team mode does not have."""
    if args.robot != "point" or args.turning_radius is not None:
        raise InputError("a team scenario gives each robot's model in its team entry (robot, "
                         "turning_radius)", source="--robot" if args.robot != "point" else "--turning-radius")
    if args.sampler not in ("uniform", "guided"):
        raise InputError(f"the {args.sampler} sampler is for one robot; a team's roadmaps are sampled "
                         "uniform or guided", source="--sampler")
    if args.smv is not None:
        raise InputError("a NuSMV model of a team is not available", source="--smv")
    if args.cost != "length" or args.reverse_penalty is not None:
        # Joint steps share one unit of time ([spec §11]); a team's cost is its robots' path lengths.
        raise InputError("a team's cost is its robots' path lengths (--team-cost sum or max); travel time "
                         "and the reverse penalty are for one robot",
                         source="--cost" if args.cost != "length" else "--reverse-penalty")


def refuse_team_options(args: argparse.Namespace) -> None:
    """On a single-robot scenario, refuse the options that only a team has."""
    if args.team_cost is not None:
        raise InputError("applies only to a scenario with a team", source="--team-cost")
    if args.team_mode is not None:
        raise InputError("applies only to a scenario with a team", source="--team-mode")
    if args.animate is not None:
        raise InputError("applies only to a scenario with a team", source="--animate")


def run_team(args: argparse.Namespace, ctx: Context, team: Any, targets: dict[str, Target | None]) -> int:
    """Plan for ``team`` and write the outputs declared in ``targets`` (``--json``, ``--plot``,
    ``--waypoints``, ``--animate``)."""
    _refuse_single_robot_options(args)
    if targets.get("--waypoints") and team.robots[0].region_map.dim != 2:
        raise InputError(f"waypoints are poses in a planar map frame; this scenario is "
                         f"{team.robots[0].region_map.dim}-D", source="--waypoints")
    from ltlplan.planning.team.planner import plan_team, plan_team_until_found

    out = ctx.outputs
    mode = args.team_mode or "auto"
    common = dict(radius=args.radius, seed=args.seed, team_cost=args.team_cost or "sum",
                  search_budget=args.search_budget, finite=args.finite, team_mode=mode,
                  construction=args.construction, sampler=args.sampler)
    then = {"auto": "exact or scalable mode", "exact": "joint product and lasso search",
            "scalable": "scalable mode"}[mode]
    if args.until_found:
        budget = 10_000 if args.max_samples is None else args.max_samples
        ctx.stage(f"{len(team.robots)} roadmaps growing up to {budget} samples each until a plan, each "
                  f"round the {then}")
        result = plan_team_until_found(team, args.formula, max_samples=budget, **common)
    else:
        samples = DEFAULT_SAMPLES if args.samples is None else args.samples
        ctx.stage(f"{len(team.robots)} roadmaps of {samples} samples, then the {then}")
        result = plan_team(team, args.formula, samples=samples, **common)
    ctx.stage("writing the outputs")
    print_team_plan(result, ctx)
    needs_plan = [o for o in ("--waypoints", "--animate") if targets.get(o)]
    if needs_plan and not result.found:
        ctx.say(f"no plan, so no {' or '.join(needs_plan)}: nothing written ({', '.join(out.given_paths())})")
        out.withdraw()
        return EXIT_NOT_FOUND
    if targets.get("--json"):
        out.write_json(targets["--json"], result.to_json_dict())  # type: ignore[arg-type]
    waypoints = targets.get("--waypoints")
    if waypoints is not None:
        out.write_text(waypoints, team_waypoints_yaml(result))
    plot = targets.get("--plot")
    if plot is not None:
        out.write_figure(plot, lambda ax: result.plot(ax=ax))
    animate = targets.get("--animate")
    if animate is not None:
        out.write_with(animate, lambda tmp: result.animate(tmp))
    return EXIT_OK if result.found else EXIT_NOT_FOUND


def team_waypoints_yaml(result: Any) -> str:
    """One list of poses per robot ([spec §11]), each as ``--waypoints`` writes one robot's ([spec §8])."""
    from ltlplan.planning.waypoints import FRAME_ID, waypoints_dict

    robots = [{"name": name, "poses": waypoints_dict(result.robot_plan(i))["poses"]}
              for i, name in enumerate(result.team.names)]
    return yaml.safe_dump({"frame_id": FRAME_ID, "robots": robots}, sort_keys=False, default_flow_style=None)


def print_team_plan(result: Any, ctx: Context) -> None:
    """Print the summary of a TeamPlan: roadmaps, product, the plan and its timings."""
    sizes = ", ".join(f"{n} {ts.num_states} vertices/{len(ts.edges)} edges"
                      for n, ts in zip(result.team.names, result.roadmaps, strict=True))
    if result.method.startswith("exact"):
        ctx.say(f"team of {result.num_robots}: {sizes}; joint product {result.product_states} states, "
                f"{result.product_edges} edges")
    else:
        shown = sizes if result.num_robots <= 4 else f"{sizes.split(', ')[0]}, ..."
        ctx.say(f"team of {result.num_robots}: {shown}; {result.method}")
    if not result.found:
        ctx.say(f"no plan for {result.formula!r} on these roadmaps; more --samples or a larger --radius may "
                f"find one")
        return
    status = "optimal" if result.optimal else f"best found, optimum >= {result.lower_bound:.6g}"
    lengths = ", ".join(f"{n} {x:.4g}" for n, x in zip(result.team.names, result.robot_lengths(),
                                                       strict=True))
    ctx.say(f"plan: prefix {result.prefix_states.shape[1]} joint steps, cycle "
            f"{result.cycle_states.shape[1]}, cost ({result.team_cost}) {result.cost:.6g} ({status}); "
            f"lengths {lengths}")
    ctx.say("seconds: " + ", ".join(f"{k} {v:.3f}s" for k, v in result.seconds.items()))
