"""Benchmark: LTL planning on the report's example ([PPFM §4.4]) at growing roadmap sizes.

The map is the built-in reconstruction of [PPFM Fig. 1], the formula the report's
``G(!obstacle & F goal1 & F goal2 & F goal3)`` (or ``--formula``). For each m (default 1,000, 10,000,
100,000) the radius is r = sqrt(17 / (π m)), about 17 neighbours per vertex in the free space. Reported per
size: the roadmap's vertices and edges, the product's reachable states and edges, the lasso search's
candidates, exact evaluations and group bounds, wall seconds per stage (roadmap, automaton, product,
search; the search's CPU seconds too, as a check on machines shared with other work), the cost and
whether it is proven optimal, and whether the plan passes ``Plan.verify``. With ``--baseline`` the same
product is also searched the straightforward exact way (two full Dijkstras for every candidate, no
pruning), in the same run, as a timing reference and an independent check of the optimal cost. Run::

    python benchmarks/plan.py [--sizes 1000 10000 100000] [--formula F] [--seed 0] [--budget S]
                              [--baseline] [--json OUT.json]

The markdown table goes to stdout.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
from _fresh import emit  # benchmarks/_fresh.py, beside this script
from scipy.sparse import csgraph

from ltlplan import scenarios
from ltlplan.automata import buchi_automaton
from ltlplan.planning.planner import plan_on_transition_system
from ltlplan.planning.product import ProductGraph, build_product
from ltlplan.roadmap.prm import build_roadmap

SEED_FORMULA = "G(!obstacle & F goal1 & F goal2 & F goal3)"


def straightforward_search(product: ProductGraph, batch: int = 16) -> float:
    """Return the optimal lasso cost the straightforward exact way: for every candidate p, a full forward
    and a full reverse Dijkstra, cost(p) = min_e d(s, e) + d(e, p) + d(p, e) (e = p: p's shortest cycle)."""
    graph, reverse = product.graph, product.graph.T.tocsr()
    ds = csgraph.dijkstra(graph, indices=product.initial, min_only=True)
    _, scc = csgraph.connected_components(graph, directed=True, connection="strong")
    candidates = np.flatnonzero(product.accepting & (np.bincount(scc)[scc] >= 2))
    best = np.inf
    for k in range(0, len(candidates), batch):
        ps = candidates[k:k + batch]
        forward = csgraph.dijkstra(graph, indices=ps)
        total = ds[None, :] + forward + csgraph.dijkstra(reverse, indices=ps)
        for i, p in enumerate(ps):
            lo, hi = reverse.indptr[p], reverse.indptr[p + 1]
            total[i, p] = ds[p] + np.min(forward[i, reverse.indices[lo:hi]] + reverse.data[lo:hi])
        best = min(best, float(total.min()))
    return best


def run_size(m: int, formula: str, seed: int, budget: float | None, baseline: bool = False) -> dict:
    """Plan on fig1 with m samples; return the row of the table."""
    region_map = scenarios.fig1()
    radius = math.sqrt(17.0 / (math.pi * m))
    start = time.perf_counter()
    ts = build_roadmap(region_map, m, radius, seed=seed)
    roadmap_seconds = time.perf_counter() - start
    cpu = time.process_time()
    plan = plan_on_transition_system(ts, formula, search_budget=budget, roadmap_seconds=roadmap_seconds)
    cpu = time.process_time() - cpu
    stats = plan.search_stats
    extra = {}
    if baseline:
        product = build_product(ts, buchi_automaton(formula, ts.propositions))
        start = time.perf_counter()
        extra["baseline_cost"] = straightforward_search(product)
        extra["baseline_seconds"] = time.perf_counter() - start
    return extra | {
        "m": m,
        "radius": radius,
        "vertices": ts.num_states,
        "edges": int(len(ts.edges)),
        "product_states": plan.product_states,
        "product_edges": plan.product_edges,
        "candidates": stats.get("candidates", 0),
        "evaluated": stats.get("evaluated", 0),
        "group_bounds": stats.get("group_bounds", 0),
        "seconds": dict(plan.seconds),
        "synthesis_cpu_seconds": cpu,
        "cost": plan.cost,
        "optimal": plan.optimal,
        "lower_bound": plan.lower_bound,
        "verified": plan.verify(strict=False).ok,
    }


def markdown(rows: list[dict]) -> str:
    head = ("| m | r | vertices | edges | product states | product edges | candidates | evaluated | "
            "group bounds | roadmap s | automaton s | product s | search s | synthesis CPU s | cost | "
            "optimal | verified |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        s = r["seconds"]
        cost = "—" if r["cost"] is None else f"{r['cost']:.4f}"
        lines.append(
            f"| {r['m']:,} | {r['radius']:.4f} | {r['vertices']:,} | {r['edges']:,} | "
            f"{r['product_states']:,} | {r['product_edges']:,} | {r['candidates']:,} | {r['evaluated']} | "
            f"{r['group_bounds']} | "
            f"{s['roadmap']:.2f} | {s['automaton']:.3f} | {s['product']:.2f} | {s['search']:.2f} | "
            f"{r['synthesis_cpu_seconds']:.2f} | {cost} | {r['optimal']} | {r['verified']} |")
    if any("baseline_seconds" in r for r in rows):
        lines += ["", "| m | straightforward search s | its cost | same cost |", "|---|---|---|---|"]
        for r in rows:
            same = r["cost"] is not None and abs(r["cost"] - r["baseline_cost"]) <= 1e-9 * r["cost"]
            lines.append(f"| {r['m']:,} | {r['baseline_seconds']:.2f} | {r['baseline_cost']:.4f} | {same} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--formula", default=SEED_FORMULA)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=float, default=None, help="search budget in seconds (default none)")
    parser.add_argument("--baseline", action="store_true",
                        help="also time the straightforward exact search (slow: minutes at m = 100,000)")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    rows = []
    for m in args.sizes:
        rows.append(run_size(m, args.formula, args.seed, args.budget, args.baseline))
        print(f"m = {m:,} done", file=sys.stderr, flush=True)
    emit(f"fig1, formula `{args.formula}`, seed {args.seed}", markdown(rows), rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
