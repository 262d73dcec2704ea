"""``ltlplan sweep``: success rate against the number of samples, per sampler ([PPFM §4.1.1, §4.3]).

``ltlplan sweep SCENARIO [SCENARIO ...] --formula F`` runs :func:`ltlplan.experiments.sweep.sweep` over
scenario × sampler × m × seed and writes into ``--out DIR`` (created if missing): ``runs.csv``,
``summary.csv``, ``summary.json``, ``m90.md`` and ``samples_vs_success.png`` (not with ``--no-plot``), all
or none like every output ([spec §10]); the 90 % table (m and seconds per run) is printed. A SCENARIO that
names a benchmark of :data:`ltlplan.experiments.suite.SCENARIOS` brings its own formula and radius, which
``--formula`` and ``--radius`` override; ``--robot`` and ``--turning-radius`` plan for a car ([spec §9])
in every case. Scenario files are passed to the runs by absolute path, so workers started elsewhere (a
Dask cluster) read the same files. Runs go to ``--workers`` local processes or to the Dask cluster at
``--scheduler``. Exit status 0 when the sweep ran (whatever the success rates), 2 on bad input.
"""

from __future__ import annotations

import argparse
import functools
import os
import shutil
import sys
import tempfile
from pathlib import Path

from ltlplan.cli import exports
from ltlplan.cli.common import (
    EXIT_OK,
    Context,
    nonnegative_float,
    nonnegative_int,
    positive_float,
    positive_int,
    seed,
)
from ltlplan.experiments import DEFAULT_GRID  # the package alone: the parser of every command builds this
from ltlplan.roadmap.sampling import COMPARED, SAMPLERS

OUTPUT_FILES = ("runs.csv", "summary.csv", "summary.json", "m90.md", "samples_vs_success.png")
DEFAULT_RADIUS = 0.2

OPTIONS = {"cases": "SCENARIO", "scenarios": "SCENARIO", "formula": "--formula", "radius": "--radius",
           "samplers": "--samplers", "sampler": "--samplers", "grid": "--m", "seeds": "--seeds",
           "workers": "--workers", "scheduler": "--scheduler", "stop_after_full": "--stop-after-full",
           "search_budget": "--search-budget", "robot": "--robot", "turning_radius": "--turning-radius"}
MEMORY_ADVICE = "lower the largest --m or --workers"


def register(commands: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` subcommand."""
    p = commands.add_parser("sweep", help="success rate against the number of samples, uniform and guided")
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                   help="scenario file, built-in name, or benchmark name (fig1, narrow_passage, small_goals, "
                        "many_goals, boxes3d, maze: these bring their formula and radius)")
    p.add_argument("--formula", default=None, help="LTL formula in Spot syntax (for every SCENARIO)")
    p.add_argument("--radius", type=positive_float, default=None,
                   help=f"connection radius r (default: the benchmark's, else {DEFAULT_RADIUS})")
    p.add_argument("--samplers", nargs="+", choices=SAMPLERS, default=list(COMPARED))
    p.add_argument("--robot", choices=("point", "dubins", "reeds-shepp"), default="point",
                   help="point, or a car (dubins, reeds-shepp) with --turning-radius, for every SCENARIO; "
                        "a car's --radius is a path length")
    p.add_argument("--turning-radius", type=positive_float, default=None, metavar="RHO",
                   help="turning radius of --robot dubins / reeds-shepp")
    p.add_argument("--m", nargs="+", type=positive_int, default=list(DEFAULT_GRID), metavar="M",
                   help="sample counts (default: %(default)s)")
    p.add_argument("--seeds", type=positive_int, default=20, metavar="N", help="seeds per point (default 20)")
    p.add_argument("--first-seed", type=seed, default=0, help="first seed (default 0)")
    p.add_argument("--out", default="sweep-results", metavar="DIR",
                   help="output directory (default ./sweep-results)")
    p.add_argument("--workers", type=positive_int, default=None, metavar="N",
                   help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask cluster whose scheduler is at ADDRESS (tcp://host:port)")
    p.add_argument("--stop-after-full", type=nonnegative_int, default=1, metavar="K",
                   help="skip larger m once a sampler succeeded on every seed at K consecutive grid points "
                        "(0: never; default 1)")
    p.add_argument("--search-budget", type=nonnegative_float, default=None, metavar="SECONDS",
                   help="seconds for each cheapest-lasso search (default: no limit)")
    p.add_argument("--no-plot", action="store_true", help="no figure")
    exports.add_sweep_options(p)  # --ompl-log ([spec §13])
    p.set_defaults(run=run, options=OPTIONS, memory_advice=MEMORY_ADVICE,
                   engines=("ltlplan.roadmap.prm", "ltlplan.automata"))


def _cases(args: argparse.Namespace) -> list:
    from ltlplan.errors import InputError
    from ltlplan.experiments.suite import SCENARIOS
    from ltlplan.experiments.sweep import SweepCase

    cases = []
    for given in args.scenarios:
        if given in SCENARIOS:
            case = SweepCase.benchmark(given)
            formula = args.formula or case.formula
            radius = args.radius or case.radius
            cases.append(SweepCase(case.name, case.scenario, formula, radius, args.robot,
                                   args.turning_radius))
            continue
        from ltlplan.world import builtins

        if not Path(given).exists() and given not in builtins.available():
            raise InputError(f"cannot read file: no such file (and no benchmark or built-in scenario of that "
                             f"name; the benchmarks are {', '.join(SCENARIOS)}, the built-ins "
                             f"{', '.join(builtins.available())})", source=given)
        if args.formula is None:
            raise InputError(f"{given!r} is not a benchmark, so give the formula to run it with",
                             source="--formula")
        name = Path(given).stem if Path(given).suffix else given
        cases.append(SweepCase(name, given, args.formula, args.radius or DEFAULT_RADIUS, args.robot,
                               args.turning_radius))
    return cases


def run(args: argparse.Namespace, ctx: Context) -> int:
    """Run ``ltlplan sweep``."""
    names = [n for n in OUTPUT_FILES if not (args.no_plot and n.endswith(".png"))]
    files = ctx.outputs.add_directory("--out", args.out, names)
    for given in args.scenarios:
        if os.path.exists(given):
            ctx.outputs.add_input(given, "a scenario file")
    given_cases = _cases(args)
    logs = exports.SweepLogs.declare(args, ctx.outputs, given_cases)
    ctx.outputs.prepare()

    from ltlplan.experiments.sweep import check_cases, sweep, sweep_config, write_outputs

    cases = check_cases(given_cases)  # every scenario loaded and formula parsed before the first run
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    workers = args.workers or os.cpu_count() or 1
    grid = sorted(set(args.m))
    where = f"the Dask cluster at {args.scheduler}" if args.scheduler else f"{workers} local process(es)"
    ctx.stage(f"{len(cases)} scenario(s) x {len(args.samplers)} sampler(s) x {len(grid)} m x "
              f"{len(seeds)} seeds on {where}")

    def log(line: str) -> None:
        if ctx.progress:
            print(f"ltlplan: {line}", file=sys.stderr, flush=True)

    rows = sweep(cases, grid, seeds, samplers=args.samplers, workers=workers, scheduler=args.scheduler,
                 stop_after_full=args.stop_after_full, search_budget=args.search_budget,
                 progress=ctx.progress, log=log)
    config = sweep_config(cases, grid, seeds, args.samplers, stop_after_full=args.stop_after_full,
                          search_budget=args.search_budget, workers=workers, scheduler=args.scheduler)
    with tempfile.TemporaryDirectory(prefix="ltlplan-sweep-") as tmp:
        document = write_outputs(rows, tmp, [c.name for c in cases], grid, config, args.samplers,
                                 plot=not args.no_plot)
        for name in names:
            ctx.outputs.write_with(files[name], functools.partial(shutil.copyfile, Path(tmp) / name))
    logs.write(ctx, rows, cases, seeds)
    ctx.say(f"{len(rows)} runs")
    ctx.say(document["m90_markdown"].rstrip("\n"))
    ctx.say(f"writing {', '.join(str(Path(args.out) / n) for n in names)}")
    return EXIT_OK
