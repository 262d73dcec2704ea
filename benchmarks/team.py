"""Teams of robots ([spec §11]): the exact mode on fig1, the scalable mode on the depot.

**Exact mode.** Two configurations on the built-in ``fig1_team`` map (the robots start at the two bottom
corners and, for the third, at (0.3, 0.7)): 2 robots × 300 samples and 3 robots × 60 samples, each robot
with its own roadmap. The formula asks every robot to visit its own goal infinitely often while keeping out
of obstacles; the run is certified (the joint product is searched exactly) and every plan is verified
(``TeamPlan.verify``). The script prints one markdown table, the one in ``docs/teams.md`` § Benchmark::

    python benchmarks/team.py                       # both configurations, seed 1
    python benchmarks/team.py --radius2 0.1 --radius3 0.22 --seed 2

Wall-clock seconds are per stage (roadmaps, product, search) and include the compiled kernels' warm-up
only in the first run of a process (a warm-up plan of 2 × 40 samples runs first); each column is the
least over ``--repeats`` runs (default 3; the 3 × 60 configuration one fewer), the machine's timings
varying by tens of per cent from run to run. A third row is the
reference of the issue's target, measured in the same run: one robot on ``fig1`` with the report's formula
and about as many product edges as the 2 × 300 team (m = edges / 40, fig1's product edges per sample at
r = sqrt(17 μ(D) / (π m)), as in ``benchmarks/scale.py``); "µs per edge" is (product + search) seconds
per product edge.

**Scalable mode.** ``--scalable`` plans teams of 10, 30 and 100 point robots (``--robots``) on the built-in
``depot`` map (Nav2's occupancy grid, 30.2 m × 15.35 m; disks of radius 0.2 m, walls and keepout mask grown
by it) with ``plan_team(..., team_mode="auto")``, which refuses the exact mode's joint product and takes the
scalable mode. The robots' starts are spread over the depot's floor: the vertices of one reference roadmap
(4,000 samples, r = 0.8 m, seed 0) that are labelled ``free`` only, lie in the component of the depot's own
x0 once obstacle and keepout vertices are removed, and have at least the median number of such neighbours;
from those, farthest-point sampling from the depot's x0. The formula, of TL-RRT*'s kind, gives robot K a
visit or a patrol of its own (in turn ``G F rK.dock_a``, ``F rK.charger``, ``G F rK.dock_b``, ``F
rK.dock_a``), adds "some robot" tasks over plain labels (``G F dock_b``, ``F charger``), ``G !obstacle & G
!keepout``, and a mutual exclusion: r1 and r2 both patrol the charger (``G F r1.charger & G F r2.charger``)
but never together (``G !(r1.charger & r2.charger)``). Separation ``--separation-depot`` (default 0; at 0.5
m the 10-robot team is refused, docs/teams.md). Each robot's roadmap has ``--samples`` samples (default
3,000) and radius ``--radius-depot`` (default 0.8 m; with 2,000 samples some starts have no roadmap path to
a zone). It prints the table of
``docs/teams.md`` § The scalable mode (the README's scalable-team rows are taken from it)::

    python benchmarks/team.py --scalable                          # 10, 30 and 100 robots, seed 1
    python benchmarks/team.py --scalable --robots 100 --profile   # and cProfile's top functions

The seconds are end to end (``plan_team``: roadmaps, the per-robot plans, the schedule) and, separately,
the verification that ``plan_team`` runs before it returns (``TeamPlan.verify``: Spot on the joint word,
every robot's steps, the separation); the building of the team scenario (the reference roadmap) is not
counted. "cost / bound" is the cost over the proven lower bound of the scalable mode.

**Guided against uniform.** ``--guided`` plans the depot team of ``--robots`` (the first size given) with
each sampler (``plan_team(..., sampler=...)``, :mod:`ltlplan.planning.team.guidance`) for each of
``--guided-samples`` per robot and ``--seeds`` seeds, and prints how many found a plan (a refusal of the
scalable mode, a robot whose roadmap cannot do an allocated task, counts as not found), the median seconds
and the median cost of the found ones: the table of ``docs/teams.md`` § The guided sampler for a team::

    python benchmarks/team.py --guided --robots 10 --guided-samples 500 1000 2000 --seeds 1 2 3
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time

import numpy as np
import yaml

GOALS = ("goal1", "goal3", "goal2")
STARTS = ([0.02, 0.02], [0.98, 0.02], [0.3, 0.7])


def single_reference(edges: int, seed: int) -> dict:
    """One robot on fig1 with about ``edges`` product edges (module docstring): the reference row."""
    import math

    from ltlplan.automata import buchi_automaton
    from ltlplan.planning.product import build_product
    from ltlplan.planning.search import cheapest_lasso
    from ltlplan.roadmap.prm import build_roadmap
    from ltlplan.world.builtins import load

    m = max(1000, int(edges / 40))
    region_map = load("fig1")
    radius = math.sqrt(17.0 / (math.pi * m))
    start = time.perf_counter()
    ts = build_roadmap(region_map, m, radius, seed=seed)
    t_roadmap = time.perf_counter() - start
    automaton = buchi_automaton("G(!obstacle & F goal1 & F goal2 & F goal3)")
    start = time.perf_counter()
    product = build_product(ts, automaton)
    t_product = time.perf_counter() - start
    start = time.perf_counter()
    lasso = cheapest_lasso(product)
    t_search = time.perf_counter() - start
    return {"robots": 1, "samples": m, "radius": radius, "found": lasso.found, "optimal": lasso.optimal,
            "cost": lasso.cost, "states": product.num_states, "edges": product.num_edges,
            "seconds": t_roadmap + t_product + t_search, "t_roadmap": t_roadmap, "t_product": t_product,
            "t_search": t_search}


def run(robots: int, samples: int, radius: float, seed: int, separation: float) -> dict:
    """Plan once for ``robots`` robots; return the row of the table."""
    from importlib import resources

    from ltlplan.planning.team.planner import plan_team

    data = yaml.safe_load((resources.files("ltlplan.world") / "data" / "fig1_team.yaml").read_text())
    data["team"] = [{"name": f"r{i + 1}", "initial": STARTS[i]} for i in range(robots)]
    data["separation"] = separation
    formula = "G !obstacle & " + " & ".join(f"G F r{i + 1}.{GOALS[i]}" for i in range(robots))
    start = time.perf_counter()
    plan = plan_team(data, formula, samples=samples, radius=radius, seed=seed)
    total = time.perf_counter() - start
    if plan.found:
        plan.verify()
    return {"robots": robots, "samples": samples, "radius": radius, "found": plan.found,
            "optimal": plan.optimal, "cost": plan.cost, "states": plan.product_states,
            "edges": plan.product_edges, "seconds": total, **{f"t_{k}": v for k, v in plan.seconds.items()}}


def depot_starts(robots: int) -> np.ndarray:
    """``robots`` starts spread over the depot's floor (module docstring), the depot's own x0 first."""
    from scipy.sparse.csgraph import connected_components

    from ltlplan.roadmap.prm import build_roadmap
    from ltlplan.world.scenario import load_scenario

    depot = load_scenario("depot")
    ts = build_roadmap(depot, 4000, 0.8, seed=0)
    floor = np.flatnonzero([not (labels & {"obstacle", "keepout"}) for labels in ts.labels])
    graph = ts.adjacency.tocsr()[floor][:, floor]
    _, component = connected_components(graph, directed=False)
    degree = np.asarray((graph > 0).sum(axis=1)).ravel()
    keep = floor[(component == component[0]) & (degree >= np.median(degree))]
    points = ts.positions[[v for v in keep if ts.labels[v] == frozenset({"free"})]]
    chosen = [int(np.argmin(np.linalg.norm(points - depot.initial, axis=1)))]
    dist = np.linalg.norm(points - points[chosen[0]], axis=1)
    for _ in range(robots - 1):
        chosen.append(int(np.argmax(dist)))
        dist = np.minimum(dist, np.linalg.norm(points - points[chosen[-1]], axis=1))
    return points[chosen]


def depot_team(robots: int, separation: float):
    """The depot with ``robots`` point robots r1, r2, ... at :func:`depot_starts`."""
    from importlib import resources

    from ltlplan.world.team import team_from_dict

    with resources.as_file(resources.files("ltlplan.world") / "data") as root:
        data = yaml.safe_load((root / "depot.yaml").read_text())
        del data["initial"]
        data["team"] = [{"name": f"r{i + 1}", "initial": [float(x), float(y)]}
                        for i, (x, y) in enumerate(depot_starts(robots))]
        data["separation"] = separation
        return team_from_dict(data, source="depot (benchmark team)", base_dir=root)


def depot_formula(robots: int) -> str:
    """The scalable benchmark's formula (module docstring)."""
    own = ("G F {r}.dock_a", "F {r}.charger", "G F {r}.dock_b", "F {r}.dock_a")
    parts = ["G !obstacle", "G !keepout", *(own[i % 4].format(r=f"r{i + 1}") for i in range(robots)),
             "G F dock_b", "F charger", "G F r1.charger", "G F r2.charger", "G !(r1.charger & r2.charger)"]
    return " & ".join(parts)


def run_scalable(robots: int, samples: int, radius: float, seed: int, separation: float,
                 profile: bool = False) -> dict:
    """Plan the depot team once (``team_mode="auto"``); the row of the scalable table."""
    from ltlplan.planning.team.planner import plan_team

    team = depot_team(robots, separation)
    formula = depot_formula(robots)
    profiler = cProfile.Profile() if profile else None
    start = time.perf_counter()
    if profiler is not None:
        profiler.enable()
    plan = plan_team(team, formula, samples=samples, radius=radius, seed=seed, team_mode="auto")
    if profiler is not None:
        profiler.disable()
    total = time.perf_counter() - start
    if profiler is not None:
        pstats.Stats(profiler, stream=sys.stderr).sort_stats("cumulative").print_stats(30)
    check = plan.verify() if plan.found else None
    verify = plan.seconds.get("verify", float("nan"))
    return {"robots": robots, "samples": samples, "radius": radius, "found": plan.found,
            "verified": bool(check and check.ok), "cost": plan.cost, "bound": plan.lower_bound,
            "optimal": plan.optimal, "method": plan.method, "seconds": total, "verify": verify,
            "planning": total - verify, **{f"t_{k}": v for k, v in plan.seconds.items()}}


def scalable_table(rows: list[dict]) -> str:
    """The markdown table of the scalable section."""
    lines = ["| robots | samples per robot | r (m) | found | verified | cost (m) | lower bound (m) "
             "| cost / bound | roadmaps s | per-robot plans s | schedule s | verify s | total s |",
             "|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        cost = f"{r['cost']:.1f}" if r["cost"] is not None else "-"
        ratio = f"{r['cost'] / r['bound']:.3f}" if r["cost"] is not None and r["bound"] > 0 else "-"
        lines.append(f"| {r['robots']} | {r['samples']} | {r['radius']:g} | {r['found']} | {r['verified']} | "
                     f"{cost} | {r['bound']:.1f} | {ratio} | {r.get('t_roadmap', 0):.1f} | "
                     f"{r.get('t_robots', 0):.1f} | {r.get('t_schedule', 0):.1f} | {r['verify']:.1f} | "
                     f"{r['seconds']:.1f} |")
    return "\n".join(lines)


def guided_table(robots: int, sizes: list[int], seeds: list[int], radius: float) -> str:
    """The markdown table of ``--guided`` (module docstring)."""
    from ltlplan.errors import InputError
    from ltlplan.planning.team.planner import plan_team

    team, formula = depot_team(robots, 0.0), depot_formula(robots)
    lines = ["| samples per robot | sampler | found | median s | median cost (m) |",
             "|---:|---|---:|---:|---:|"]
    for samples in sizes:
        for sampler in ("uniform", "guided"):
            seconds, costs = [], []
            for seed in seeds:
                start = time.perf_counter()
                try:
                    plan = plan_team(team, formula, samples=samples, radius=radius, seed=seed,
                                     sampler=sampler)
                    if plan.found:
                        costs.append(float(plan.cost))
                except InputError:
                    pass
                seconds.append(time.perf_counter() - start)
            cost = f"{float(np.median(costs)):.1f}" if costs else "-"
            lines.append(f"| {samples} | {sampler} | {len(costs)} / {len(seeds)} | "
                         f"{float(np.median(seconds)):.1f} | {cost} |")
            print(lines[-1], file=sys.stderr, flush=True)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--radius2", type=float, default=0.12, help="radius of the 2 × 300 run")
    parser.add_argument("--radius3", type=float, default=0.25, help="radius of the 3 × 60 run")
    parser.add_argument("--separation", type=float, default=0.05)
    parser.add_argument("--scalable", action="store_true", help="the scalable section on the depot instead")
    parser.add_argument("--robots", type=int, nargs="+", default=[10, 30, 100],
                        help="team sizes (--scalable)")
    parser.add_argument("--samples", type=int, default=3000, help="samples per robot (--scalable)")
    parser.add_argument("--radius-depot", type=float, default=0.8, help="radius in metres (--scalable)")
    parser.add_argument("--separation-depot", type=float, default=0.0, help="metres (--scalable)")
    parser.add_argument("--profile", action="store_true", help="cProfile each scalable run (to stderr)")
    parser.add_argument("--guided", action="store_true", help="guided against uniform on the depot instead")
    parser.add_argument("--guided-samples", type=int, nargs="+", default=[500, 1000, 2000])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="seeds (--guided)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="runs of each exact configuration, the least time of each column kept (3 × 60: "
                        "one fewer)")
    args = parser.parse_args(argv)
    if args.guided:
        print(guided_table(args.robots[0], args.guided_samples, args.seeds, args.radius_depot))
        return 0
    if args.scalable:
        found = []
        for robots in args.robots:
            found.append(run_scalable(robots, args.samples, args.radius_depot, args.seed,
                                      args.separation_depot, args.profile))
            print(scalable_table(found[-1:]).splitlines()[-1], file=sys.stderr, flush=True)
            if not found[-1]["found"]:
                print(found[-1]["method"], file=sys.stderr)
        print(scalable_table(found))
        return 0
    run(2, 40, 0.3, args.seed, args.separation)   # warm-up: numba loads its cached kernels here

    def least(runs: list[dict]) -> dict:
        """The first run with each time column replaced by its minimum over the runs."""
        return {**runs[0], **{k: min(r[k] for r in runs) for k in runs[0] if k.startswith("t_") or
                              k == "seconds"}}

    pair = least([run(2, 300, args.radius2, args.seed, args.separation) for _ in range(args.repeats)])
    rows = [pair, least([run(3, 60, args.radius3, args.seed, args.separation)
                         for _ in range(max(1, args.repeats - 1))]),
            least([single_reference(pair["edges"], args.seed) for _ in range(args.repeats)])]
    print("| robots × samples | r | found | certified | cost | product states | product edges | roadmaps s "
          "| product s | search s | total s | µs per edge |")
    print("|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        cost = f"{r['cost']:.4f}" if r["cost"] is not None else "-"
        per_edge = 1e6 * (r["t_product"] + r["t_search"]) / max(r["edges"], 1)
        print(f"| {r['robots']} × {r['samples']:,} | {r['radius']:.3g} | {r['found']} | {r['optimal']} | "
              f"{cost} | "
              f"{r['states']:,} | {r['edges']:,} | {r['t_roadmap']:.2f} | {r['t_product']:.2f} | "
              f"{r['t_search']:.2f} | {r['seconds']:.2f} | {per_edge:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
