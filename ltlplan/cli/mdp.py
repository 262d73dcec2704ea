"""``ltlplan mdp``: the maximum probability of a formula on a grid MDP, and a policy attaining it.

[PPFM §5]; [spec §5, §6, §7]. Exit status 0 whenever the problem was solved, whatever the probability,
and 2 on bad input.
"""

from __future__ import annotations

import argparse

from ltlplan.cli.common import (
    EXIT_OK,
    FIGURE_SUFFIXES,
    Context,
    finite_float,
    nonnegative_int,
    positive_float,
    probability,
    seed,
)
from ltlplan.errors import InputError

# Library parameter → option, so that messages (and size refusals) name what the user types.
OPTIONS = {"cell": "--cell", "p_intended": "--p-intended", "p_side": "--p-side", "epsilon": "--epsilon",
           "method": "--method", "runs": "--simulate", "seed": "--seed", "formula": "--formula",
           "finite": "--finite", "crop": "--crop"}
MEMORY_ADVICE = "raise --cell or lower --simulate"
PRISM_EXTENSIONS = ("tra", "lab", "sta")


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``mdp`` subcommand."""
    m = commands.add_parser("mdp", help="maximize the probability of a formula on a grid MDP ([PPFM §5])")
    m.add_argument("scenario",
                   help="2-D scenario file (YAML or JSON) or a built-in name (see 'ltlplan scenarios')")
    m.add_argument("--formula", required=True, help="LTL formula in Spot syntax")
    m.add_argument("--finite", action="store_true",
                   help="read the formula on finite traces (LTLf): the probability of satisfying it on "
                        "some finite prefix of the run")
    m.add_argument("--cell", type=finite_float, nargs="+", default=[0.1], metavar="H",
                   help="cell size H, or HX HY (default 0.1)")
    m.add_argument("--p-intended", type=probability, default=0.8,
                   help="probability of the intended move (default 0.8)")
    m.add_argument("--p-side", type=probability, default=0.1,
                   help="probability of each ±45° slip (default 0.1)")
    m.add_argument("--epsilon", type=positive_float, default=1e-6,
                   help="absolute precision of the probabilities (default 1e-6)")
    m.add_argument("--method", choices=("vi", "interval", "lp"), default="vi",
                   help="vi: policy iteration with certified bounds; interval: interval iteration; lp: eq. 1")
    m.add_argument("--crop", action="store_true",
                   help="solve on the window of cells x0 can reach before touching an obstacle (for a "
                        "formula that touching one decides, like '!obstacle U goal'); the values there are "
                        "those of the whole grid")
    m.add_argument("--simulate", type=nonnegative_int, default=0, metavar="N", help="simulate N runs")
    m.add_argument("--seed", type=seed, default=0, help="seed of the simulation (default 0)")
    m.add_argument("--json", metavar="OUT.json", help="values and policy as JSON ('-': standard output)")
    m.add_argument("--plot", metavar="OUT.png", help="a figure of values and policy (.png, .pdf or .svg)")
    m.add_argument("--prism", metavar="PREFIX", help="the MDP as PREFIX.tra, PREFIX.lab, PREFIX.sta")
    m.set_defaults(run=run, options=OPTIONS, memory_advice=MEMORY_ADVICE, engines=("ltlplan.automata",))


def cell_size(values: list[float]) -> float | tuple[float, float]:
    """``--cell H`` or ``--cell HX HY``, each positive."""
    if len(values) not in (1, 2):
        raise InputError(f"give one size H or two sizes HX HY, got {len(values)} values", source="--cell")
    if any(not v > 0 for v in values):
        raise InputError(f"cell sizes must be positive, got {' '.join(map(str, values))}", source="--cell")
    return values[0] if len(values) == 1 else (values[0], values[1])


def run(args: argparse.Namespace, ctx: Context) -> int:
    """Run ``ltlplan mdp``."""
    cell = cell_size(args.cell)
    out = ctx.outputs
    json_out = out.add("--json", args.json, stdout=True)
    plot_out = out.add("--plot", args.plot, suffixes=FIGURE_SUFFIXES)
    prism_out = out.add_prefix("--prism", args.prism, PRISM_EXTENSIONS)
    out.add_input(args.scenario, "the scenario file")
    out.prepare()

    from ltlplan.mdp.grid import grid_mdp
    from ltlplan.mdp.policy import synthesize
    from ltlplan.world.scenario import load_scenario

    ctx.stage("reading the scenario")
    with out.reading("read by the scenario"):
        region_map = load_scenario(args.scenario)
    ctx.stage("building the grid MDP")
    mdp = grid_mdp(region_map, cell=cell, p_intended=args.p_intended, p_side=args.p_side)
    if args.crop:
        if args.finite:
            raise InputError("applies to formulas on infinite runs, not the finite traces of --finite",
                             source="--crop")
        from ltlplan.mdp.crop import crop_grid_mdp

        mdp = crop_grid_mdp(mdp, args.formula)
    ctx.stage(f"solving ({mdp.num_states} cells)")
    policy = synthesize(mdp, args.formula, epsilon=args.epsilon, method=args.method, finite=args.finite)
    simulation = None
    if args.simulate:
        ctx.stage(f"simulating {args.simulate} runs")
        simulation = policy.simulate(
            args.simulate, seed=args.seed, z=1.96,
            progress=lambda done, runs: ctx.tick(f"simulated {done:,} of {runs:,} runs"))
    ctx.stage("writing the outputs")
    nx, ny = mdp.shape
    window = ""
    if mdp.full_shape is not None:
        window = (f" (a window of the {mdp.full_shape[0]} x {mdp.full_shape[1]} grid from its cell "
                  f"{tuple(mdp.offset)})")
    ctx.say(f"grid: {nx} x {ny} cells{window}, start cell {tuple(mdp.initial_cell)}")
    reading = " on finite traces" if args.finite else ""
    ctx.say(f"max probability of {args.formula!r}{reading}: {policy.probability:.6f} "
            f"(within {policy.epsilon:.1e})")
    if simulation is not None:
        low, high = simulation.interval
        ctx.say(f"simulated {args.simulate} runs: success rate {simulation.success_rate:.4f} "
                f"(95% interval {low:.4f}-{high:.4f})")
    if json_out:
        data = policy.json_document()   # the grid arrays written row by row (ltlplan.mdp.jsonout)
        if simulation is not None:
            data["simulation"] = simulation.to_json_dict()
        out.write_json(json_out, data)
    if prism_out:
        from ltlplan.mdp.export import write_prism_explicit

        out.write_group(prism_out, lambda paths: write_prism_explicit(mdp, paths))
    if plot_out:
        out.write_figure(plot_out, lambda ax: policy.plot(ax=ax, simulation=simulation))
    return EXIT_OK
