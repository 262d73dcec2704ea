"""Car-like robots: success rate against m and cost against the turning radius ρ ([spec §9]).

For each scenario (fig1 and narrow_passage of ``ltlplan.experiments.suite``) × sampler (uniform, guided) ×
robot, the planner of [PPFM §4] is run on ``--seeds`` seeds:

* **success against m**: the share of seeds with a plan, for m on ``--samples``, for the point robot and
  the Dubins and Reeds–Shepp cars at ρ = ``--rho`` (default 0.05);
* **cost against ρ**: the median cost of the plans found at m = ``--cost-samples``, for ρ on ``--rhos``
  (ρ = 0 means the point robot; the cars for ρ > 0).

Every plan found is verified (``Plan.verify``: OMPL's own interpolation, the edge rule, Spot's word check).
The connection radius is ``--radius-factor`` times the scenario's radius of the sweep (a car needs longer
edges to turn). The script prints two markdown tables, the ones in ``docs/car_like.md`` § Benchmark::

    python benchmarks/car_like.py --seeds 5

A guided run for a car that the guided sampler cannot do yet is reported as ``n/a``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Sequence

ROBOTS = ("point", "dubins", "reeds-shepp")


def run_once(scenario: str, sampler: str, robot: str, rho: float, samples: int, seed: int,
             radius: float) -> tuple[bool | None, float | None, float]:
    """One planning run: (found, cost, seconds); found is None when the combination is not available."""
    from ltlplan.experiments.suite import SCENARIOS
    from ltlplan.planning.planner import plan

    bench = SCENARIOS[scenario]
    kwargs = {} if robot == "point" else {"robot": robot, "turning_radius": rho}
    start = time.perf_counter()
    try:
        result = plan(bench.path(), bench.formula, samples=samples, radius=radius, seed=seed, sampler=sampler,
                      **kwargs)
    except (TypeError, ValueError) as exc:
        if sampler == "guided" and robot != "point":
            return None, None, time.perf_counter() - start
        raise exc
    seconds = time.perf_counter() - start
    if result.found:
        result.verify()
    return result.found, result.cost, seconds


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=["fig1", "narrow_passage"])
    parser.add_argument("--samplers", nargs="+", default=["uniform", "guided"])
    parser.add_argument("--samples", nargs="+", type=int, default=[200, 400, 800])
    parser.add_argument("--cost-samples", type=int, default=800)
    parser.add_argument("--rho", type=float, default=0.05)
    parser.add_argument("--rhos", nargs="+", type=float, default=[0.0, 0.02, 0.05, 0.1])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--radius-factor", type=float, default=1.75)
    args = parser.parse_args(argv)
    from ltlplan.experiments.suite import SCENARIOS

    print(f"## Success rate against m (ρ = {args.rho:g}; share of {args.seeds} seeds with a plan; "
          "median seconds)\n")
    print("| scenario | sampler | robot | " + " | ".join(f"m = {m}" for m in args.samples) + " |")
    print("|---|---|---|" + "---|" * len(args.samples))
    for scenario in args.scenarios:
        radius = SCENARIOS[scenario].radius * args.radius_factor
        for sampler in args.samplers:
            for robot in ROBOTS:
                cells = []
                for m in args.samples:
                    runs = [run_once(scenario, sampler, robot, args.rho, m, s, radius)
                            for s in range(args.seeds)]
                    if any(found is None for found, _, _ in runs):
                        cells.append("n/a")
                        continue
                    rate = sum(bool(found) for found, _, _ in runs) / len(runs)
                    cells.append(f"{rate:.2f} ({statistics.median(t for _, _, t in runs):.1f} s)")
                print(f"| {scenario} (r = {radius:g}) | {sampler} | {robot} | " + " | ".join(cells) + " |")
                sys.stdout.flush()

    print(f"\n## Median cost against ρ (m = {args.cost_samples}; ρ = 0: point robot; plans found / seeds)\n")
    heads = [f"ρ = {rho:g}" for rho in args.rhos]
    print("| scenario | sampler | robot | " + " | ".join(heads) + " |")
    print("|---|---|---|" + "---|" * len(heads))
    for scenario in args.scenarios:
        radius = SCENARIOS[scenario].radius * args.radius_factor
        for sampler in args.samplers:
            for robot in ("dubins", "reeds-shepp"):
                cells = []
                for rho in args.rhos:
                    who = "point" if rho == 0 else robot
                    runs = [run_once(scenario, sampler, who, rho, args.cost_samples, s, radius)
                            for s in range(args.seeds)]
                    if any(found is None for found, _, _ in runs):
                        cells.append("n/a")
                        continue
                    costs = [c for found, c, _ in runs if found and c is not None]
                    cells.append(f"{statistics.median(costs):.3f} ({len(costs)}/{len(runs)})" if costs
                                 else f"– (0/{len(runs)})")
                print(f"| {scenario} | {sampler} | {robot} | " + " | ".join(cells) + " |")
                sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
