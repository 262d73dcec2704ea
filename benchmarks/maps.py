"""Benchmark: planning on a real occupancy-grid map ([spec §8]) against the report's example at the same m.

The map is the built-in ``depot`` (Nav2's depot, 604 × 307 pixels at 0.05 m, its keepout mask, two docks
and a charger; robot radius 0.2 m) with the formula
``G !obstacle & G !keepout & G F dock_a & G F dock_b & G F charger``; the reference is ``fig1`` with the
report's ``G(!obstacle & F goal1 & F goal2 & F goal3)``. For each m (default 10,000 and 100,000) the
radius is r = sqrt(17 · area(D) / (π m)), about 17 neighbours per vertex on both maps, so the roadmaps
have about the same number of edges. Reported per map and size: the derived regions and polygon
vertices, seconds to load the map (pixels → polygons → grown obstacle → partition), to build the roadmap,
to plan (automaton + product + search), and to verify the plan (with the raster re-check on the depot),
the end-to-end seconds, and the ratio depot / fig1. Then the grid MDP on the depot at ``--cell``
(default 0.05 m, one MDP cell per map cell: the depot's 307 rows admit no larger square cell that
divides the extent), with its labelling and transition seconds, and the policy synthesis for
``(!obstacle & !keepout) U dock_a``. Run::

    python benchmarks/maps.py [--sizes 10000 100000] [--cell 0.05] [--seed 0] [--json OUT.json]

The markdown tables go to stdout; they fill the "Maps" table of the README.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings

import numpy as np
import shapely

from ltlplan import scenarios
from ltlplan.errors import AbstractionWarning
from ltlplan.planning.planner import plan
from ltlplan.world.regions import RegionMap

FORMULAS = {
    "depot": "G !obstacle & G !keepout & G F dock_a & G F dock_b & G F charger",
    "fig1": "G(!obstacle & F goal1 & F goal2 & F goal3)",
}
MDP_FORMULA = "(!obstacle & !keepout) U dock_a"


def _load(name: str) -> tuple[RegionMap, float]:
    t = time.perf_counter()
    region_map = scenarios.load(name)
    return region_map, time.perf_counter() - t


def run_size(name: str, m: int, seed: int) -> dict:
    """Plan on one map at one size; return the row of the table."""
    region_map, load_s = _load(name)
    area = float(np.prod(region_map.bounds[:, 1] - region_map.bounds[:, 0]))
    radius = math.sqrt(17 * area / (math.pi * m))
    t = time.perf_counter()
    result = plan(region_map, FORMULAS[name], samples=m, radius=radius, seed=seed)
    plan_s = time.perf_counter() - t
    t = time.perf_counter()
    check = result.verify(strict=False)
    verify_s = time.perf_counter() - t
    vertices = int(sum(shapely.get_num_coordinates(r.geometry) for r in region_map.regions))
    return {
        "map": name, "m": m, "radius": radius, "regions": len(region_map.regions), "vertices": vertices,
        "edges": int(len(result.transition_system.edges)), "load_s": load_s,
        "roadmap_s": result.seconds.get("roadmap", float("nan")),
        "search_s": sum(result.seconds.get(k, 0.0) for k in ("automaton", "product", "search")),
        "verify_s": verify_s, "total_s": load_s + plan_s + verify_s, "found": bool(result.found),
        "cost": result.cost, "verified": bool(check.ok), "raster": check.passed.get("raster"),
    }


def run_mdp(cell: float) -> dict:
    """Grid MDP and policy on the depot; return the row."""
    import ltlplan as lp

    region_map, _ = _load("depot")
    with warnings.catch_warnings():
        # Thin keepout slivers next to the grown walls hold no whole cell: expected, not the benchmark.
        warnings.simplefilter("ignore", AbstractionWarning)
        t = time.perf_counter()
        mdp = lp.grid_mdp(region_map, cell=cell)
        build_s = time.perf_counter() - t
    t = time.perf_counter()
    policy = lp.synthesize(mdp, MDP_FORMULA)
    synth_s = time.perf_counter() - t
    secs = mdp.stats.get("seconds", {})
    return {"cell": cell, "states": mdp.num_states, "labels_s": secs.get("labels"),
            "transitions_s": secs.get("transitions"), "build_s": build_s, "synthesize_s": synth_s,
            "probability": float(policy.probability)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000])
    parser.add_argument("--cell", type=float, default=0.05)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    rows = []
    print("| map | m | r | regions | vertices | edges | load s | roadmap s | plan s | verify s | total s "
          "| × fig1 | cost | verified |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for m in args.sizes:
        ref = run_size("fig1", m, args.seed)
        row = run_size("depot", m, args.seed)
        for r in (ref, row):
            ratio = r["total_s"] / ref["total_s"]
            cost = f"{r['cost']:.3f}" if r["cost"] is not None else "—"
            print(f"| {r['map']} | {m:,} | {r['radius']:.3g} | {r['regions']} | {r['vertices']:,} "
                  f"| {r['edges']:,} | {r['load_s']:.2f} | {r['roadmap_s']:.2f} | {r['search_s']:.2f} "
                  f"| {r['verify_s']:.2f} | {r['total_s']:.2f} | {ratio:.2f} | {cost} | {r['verified']} |")
            sys.stdout.flush()
        rows += [ref, row]
    mdp = run_mdp(args.cell)
    print()
    print(f"| MDP on depot | cell | states | labels s | transitions s | synthesize s | P({MDP_FORMULA}) |")
    print("|---|---|---|---|---|---|---|")
    print(f"| depot | {mdp['cell']:g} | {mdp['states']:,} | {mdp['labels_s']:.2f} "
          f"| {mdp['transitions_s']:.2f} | {mdp['synthesize_s']:.2f} | {mdp['probability']:.4f} |")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"plans": rows, "mdp": mdp}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
