"""The ``ltlplan`` command line: a thin layer over the Python API ([spec §7]).

Exit status: 0 success (``plan``: a plan was found; ``mdp``: the problem was solved), 1 ``plan`` found no
plan, 2 bad input (one message on stderr, no traceback, no output file written).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from ltlplan.errors import InputError

EXIT_OK, EXIT_NOT_FOUND, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _number(text: str, kind: type) -> int | float:
    try:
        return kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None


def _float(text: str) -> float:
    return _number(text, float)


def _positive_int(text: str) -> int:
    value = _number(text, int)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def _nonnegative_int(text: str) -> int:
    value = _number(text, int)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text}")
    return value


def _nonnegative_float(text: str) -> float:
    value = _number(text, float)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative number, got {text}")
    return value


def _positive_float(text: str) -> float:
    value = _number(text, float)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def _output_path(option: str, path: str | None, suffixes: Sequence[str] = ()) -> Path | None:
    """Check an output path before any work is done, so that bad input writes nothing."""
    if path is None:
        return None
    out = Path(path)
    if suffixes and out.suffix.lower() not in suffixes:
        raise InputError(f"{path!r} must end in {' or '.join(suffixes)}", source=option)
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"directory {str(parent)!r} does not exist", source=option)
    if out.is_dir():
        raise InputError(f"{path!r} is a directory", source=option)
    return out


def _write_atomically(path: Path, write: Callable[[Path], None]) -> None:
    """Write through a temporary file in the same directory, then rename: never a half-written file."""
    handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(handle)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files; outputs get the usual permissions
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _write_text(path: Path, text: str) -> None:
    _write_atomically(path, lambda tmp: tmp.write_text(text))


def _write_json(path: Path, data: dict) -> None:
    _write_text(path, json.dumps(data, indent=1) + "\n")


def _write_figure(path: Path, draw: Callable[[object], None]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 6))
    try:
        draw(ax)
        fig.tight_layout()
        _write_atomically(path, lambda tmp: fig.savefig(tmp, dpi=150, format=path.suffix.lstrip(".")))
    finally:
        plt.close(fig)


def _cell_size(values: list[float] | None) -> float | tuple[float, float] | None:
    if values is None:
        return None
    if len(values) not in (1, 2):
        raise InputError(f"give one size H or two sizes HX HY, got {len(values)} values", source="--cell")
    if any(not v > 0 for v in values):
        raise InputError("cell sizes must be positive", source="--cell")
    return values[0] if len(values) == 1 else (values[0], values[1])


def _cmd_plan(args: argparse.Namespace) -> int:
    from ltlplan.planning.planner import plan
    from ltlplan.world.scenario import load_scenario

    json_out = _output_path("--json", args.json)
    plot_out = _output_path("--plot", args.plot, (".png", ".pdf", ".svg"))
    smv_out = _output_path("--smv", args.smv)
    region_map = load_scenario(args.scenario)
    kwargs = dict(samples=args.samples, radius=args.radius, seed=args.seed, sampler=args.sampler,
                  search_budget=args.search_budget)
    if args.until_found:
        kwargs.update(until_found=True, max_samples=args.max_samples)
    result = plan(region_map, args.formula, **kwargs)
    # Everything that can still refuse the input (NuSMV reserved words in --smv) runs before any write.
    smv_text = result.transition_system.to_smv(args.formula) if smv_out else None
    _print_plan(result)
    if json_out:
        _write_json(json_out, result.to_json_dict())
    if smv_out:
        _write_text(smv_out, smv_text)
    if plot_out:
        _write_figure(plot_out, lambda ax: result.plot(ax=ax))
    return EXIT_OK if result.found else EXIT_NOT_FOUND


def _print_plan(result) -> None:
    ts = result.transition_system
    print(f"roadmap: {ts.num_states} vertices, {len(ts.edges)} edges")
    anytime = ts.stats.get("until_found")
    if anytime is not None:
        needed = anytime["samples_needed"]
        print(f"until found: {'no plan within' if needed is None else f'a plan exists after {needed} of'} "
              f"at most {anytime['max_samples']} samples")
    if not result.found:
        print(f"no satisfying trajectory on this roadmap for {result.formula!r}")
        return
    status = "optimal" if result.optimal else f"best found, optimum >= {result.lower_bound:.6g}"
    print(f"plan: prefix {len(result.prefix_states)} states, cycle {len(result.cycle_states)} states, "
          f"cost {result.cost:.6g} ({status})")
    seconds = ", ".join(f"{k} {v:.3f}s" for k, v in result.seconds.items())
    print(f"seconds: {seconds}")


def _cmd_mdp(args: argparse.Namespace) -> int:
    from ltlplan.mdp.grid import grid_mdp
    from ltlplan.mdp.policy import synthesize
    from ltlplan.world.scenario import load_scenario

    json_out = _output_path("--json", args.json)
    plot_out = _output_path("--plot", args.plot, (".png", ".pdf", ".svg"))
    prism_out = _output_path("--prism", args.prism)
    cell = _cell_size(args.cell)
    region_map = load_scenario(args.scenario)
    mdp = grid_mdp(region_map, cell=cell, p_intended=args.p_intended, p_side=args.p_side)
    policy = synthesize(mdp, args.formula, epsilon=args.epsilon, method=args.method)
    simulation = policy.simulate(args.simulate, seed=args.seed, z=1.96) if args.simulate else None
    nx, ny = mdp.shape
    print(f"grid: {nx} x {ny} cells, start cell {tuple(mdp.initial_cell)}")
    print(f"max probability of {args.formula!r}: {policy.probability:.6f} (within {policy.epsilon:.1e})")
    if simulation is not None:
        low, high = simulation.interval
        print(f"simulated {args.simulate} runs: success rate {simulation.success_rate:.4f} "
              f"(95% interval {low:.4f}-{high:.4f})")
    if json_out:
        data = policy.to_json_dict()
        if simulation is not None:
            data["simulation"] = simulation.to_json_dict()
        _write_json(json_out, data)
    if prism_out:
        mdp.to_prism_explicit(prism_out)
    if plot_out:
        _write_figure(plot_out, lambda ax: policy.plot(ax=ax, simulation=simulation))
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    from ltlplan.mdp.grid import grid_mdp
    from ltlplan.mdp.policy import synthesize
    from ltlplan.planning.planner import plan
    from ltlplan.world.builtins import load

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    formula = "G(!obstacle & F goal1 & F goal2 & F goal3)"
    print(f"== [PPFM §4.4]: fig1, {formula}, 100 samples, r = 0.2, seed {args.seed}")
    result = plan(load("fig1"), formula, samples=100, radius=0.2, seed=args.seed)
    _print_plan(result)
    if result.found:
        print(f"verified: {result.verify().ok}")
    _write_figure(out / "fig1_plan.png", lambda ax: result.plot(ax=ax))
    _write_json(out / "fig1_plan.json", result.to_json_dict())
    print(f"wrote {out / 'fig1_plan.png'} and {out / 'fig1_plan.json'}")

    formula = "!obstacle U goal1"
    print(f"\n== [PPFM §5.3]: fig3, {formula}, cells 0.1, p_intended 0.8, p_side 0.1")
    mdp = grid_mdp(load("fig3"), cell=0.1)
    policy = synthesize(mdp, formula)
    simulation = policy.simulate(1000, seed=args.seed)
    print(f"max probability from the start cell: {policy.probability:.4f} (within {policy.epsilon:.0e}); "
          f"the report reports 0.79 on its own, unpublished map")
    print(f"simulated 1000 runs: success rate {simulation.success_rate:.3f}")
    _write_figure(out / "fig3_policy.png", lambda ax: policy.plot(ax=ax, simulation=simulation))
    _write_json(out / "fig3_policy.json", policy.to_json_dict())
    print(f"wrote {out / 'fig3_policy.png'} and {out / 'fig3_policy.json'}")
    return EXIT_OK


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from ltlplan.world.builtins import available, load

    for name in available():
        region_map = load(name)
        print(f"{name}: {region_map.dim}-D, {len(region_map.regions)} regions, "
              f"propositions {', '.join(region_map.propositions)}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``ltlplan`` ([spec §7])."""
    parser = _Parser(prog="ltlplan", description="Robot motion planning from LTL specifications.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("plan", help="plan a trajectory on a PRM roadmap ([PPFM §4])")
    p.add_argument("scenario", help="scenario file (YAML or JSON) or a built-in name (fig1, fig3)")
    p.add_argument("--formula", required=True, help="LTL formula in Spot syntax")
    p.add_argument("--samples", type=_nonnegative_int, default=100, help="number of samples m (default 100)")
    p.add_argument("--radius", type=_positive_float, default=0.2, help="connection radius r (default 0.2)")
    p.add_argument("--seed", type=_nonnegative_int, default=0, help="random seed (default 0)")
    p.add_argument("--sampler", choices=("uniform", "guided"), default="uniform")
    p.add_argument("--search-budget", type=_nonnegative_float, default=None, metavar="SECONDS",
                   help="stop the lasso search after this long with the best plan and a lower bound")
    p.add_argument("--until-found", action="store_true",
                   help="grow the roadmap in batches until a plan exists or --max-samples is spent")
    p.add_argument("--max-samples", type=_positive_int, default=10000)
    p.add_argument("--json", metavar="OUT.json")
    p.add_argument("--plot", metavar="OUT.png")
    p.add_argument("--smv", metavar="OUT.smv", help="the roadmap as a NuSMV model with LTLSPEC !(formula)")
    p.set_defaults(run=_cmd_plan)

    m = sub.add_parser("mdp", help="maximize the probability of a formula on a grid MDP ([PPFM §5])")
    m.add_argument("scenario", help="2-D scenario file (YAML or JSON) or a built-in name")
    m.add_argument("--formula", required=True, help="LTL formula in Spot syntax")
    m.add_argument("--cell", type=_float, nargs="+", default=[0.1], metavar="H",
                   help="cell size H, or HX HY (default 0.1)")
    m.add_argument("--p-intended", type=_float, default=0.8, help="probability of the intended move (0.8)")
    m.add_argument("--p-side", type=_float, default=0.1, help="probability of each ±45° slip (0.1)")
    m.add_argument("--epsilon", type=_positive_float, default=1e-6, help="absolute precision (default 1e-6)")
    m.add_argument("--method", choices=("vi", "interval", "lp"), default="vi",
                   help="vi: policy iteration with certified bounds; interval: interval iteration; lp: eq. 1")
    m.add_argument("--simulate", type=_nonnegative_int, default=0, metavar="N", help="simulate N runs")
    m.add_argument("--seed", type=_nonnegative_int, default=0, help="seed of the simulation")
    m.add_argument("--json", metavar="OUT.json")
    m.add_argument("--plot", metavar="OUT.png")
    m.add_argument("--prism", metavar="PREFIX", help="write PREFIX.tra, PREFIX.lab, PREFIX.sta")
    m.set_defaults(run=_cmd_mdp)

    d = sub.add_parser("demo", help="the report's two examples on the built-in scenarios, figures to disk")
    d.add_argument("--out", default="ltlplan-demo", help="output directory (default ./ltlplan-demo)")
    d.add_argument("--seed", type=_nonnegative_int, default=0)
    d.set_defaults(run=_cmd_demo)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(run=_cmd_scenarios)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ltlplan``; return the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except InputError as exc:
        print(f"ltlplan: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
