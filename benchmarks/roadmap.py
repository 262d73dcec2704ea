"""Benchmark: the modified PRM ([PPFM §4.1], Algorithm 1) on fig1 at growing sample counts.

r is chosen for a mean degree of about ``--neighbours`` (17): a disc of radius r = sqrt(k / (π m)) holds k
of m uniform samples of the unit square. Prints a markdown table.

    python benchmarks/roadmap.py --sizes 1000 10000 100000 --seed 0
"""

from __future__ import annotations

import argparse
import math
import time

from ltlplan.roadmap.prm import build_roadmap
from ltlplan.world.builtins import load


def run(scenario: str, m: int, neighbours: float, seed: int) -> dict:
    region_map = load(scenario)
    area = math.prod(float(hi - lo) for lo, hi in region_map.bounds)
    radius = math.sqrt(neighbours * area / (math.pi * m))
    start = time.perf_counter()
    ts = build_roadmap(region_map, m, radius, seed=seed)
    total = time.perf_counter() - start
    seconds = ts.stats["seconds"]
    return {
        "m": m, "r": radius, "vertices": ts.num_states, "edges": ts.num_edges,
        "degree": 2 * ts.num_edges / ts.num_states, "sampling": seconds["sampling"],
        "neighbours": seconds["neighbour_search"], "checks": seconds["edge_checks"], "total": total,
        "edges_per_s": ts.num_edges / total,
        "pairs_per_s": ts.stats["candidate_pairs"] / max(seconds["edge_checks"], 1e-12),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000], help="sample counts m")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--neighbours", type=float, default=17.0, help="target mean degree")
    parser.add_argument("--scenario", default="fig1", help="built-in scenario name")
    args = parser.parse_args(argv)
    print(f"{args.scenario}, seed {args.seed}, r for ~{args.neighbours:g} neighbours\n")
    print("| m | r | vertices | edges | mean degree | sampling s | neighbour search s | edge checks s "
          "| total s | edges/s | pairs checked/s |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for m in args.sizes:
        row = run(args.scenario, m, args.neighbours, args.seed)
        print(f"| {row['m']:,} | {row['r']:.5f} | {row['vertices']:,} | {row['edges']:,} "
              f"| {row['degree']:.2f} | {row['sampling']:.3f} | {row['neighbours']:.3f} "
              f"| {row['checks']:.3f} | {row['total']:.3f} "
              f"| {row['edges_per_s']:,.0f} | {row['pairs_per_s']:,.0f} |", flush=True)


if __name__ == "__main__":
    main()
