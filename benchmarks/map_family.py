"""Benchmark: roadmap planning at m = 1,000,000 on a generated family of polygon maps — the worst case.

Fills the table "A generated family of maps" of README.md's Performance section. ``benchmarks/scale.py``
measures two hand-made maps; this script measures a family of generated ones and reports the worst case
of each column over the whole family, not the mean, and whether the search is never slower than the
roadmap on any map.

The maps, exactly how (:func:`family_map`, deterministic in the seed): map s of S (s = 0 … S−1) is the
unit square D = [0, 1]² with k = 5 + round(15 s / (S − 1)) regions (k spread evenly over 5 … 20; k = 5
when S = 1). Of these, n = 3 + s mod 3 are goals (``goal1`` … ``goaln``) and k − n are obstacles
(``obstacle``); x0 = (0.02, 0.02). With ``rng = numpy.random.default_rng(7000 + s)``, obstacles are drawn
in turn, each one of three shapes chosen uniformly:

* a *star*: a random centre, 7 … 18 angles sorted uniformly on [0, 2π), a radius per angle uniform on
  [0.35 ρ, ρ] with ρ uniform on [0.06, 0.13] (star-shaped about its centre, in general not convex);
* a *union of boxes*: two or three axis-parallel boxes (sides uniform on [0.02, 0.16]) that each overlap
  the first one, merged (L, T, U and stair shapes; rejected unless the union is one polygon without holes);
* a *convex hull* of 4 … 9 points uniform in a square of half-side uniform on [0.04, 0.10].

A drawn obstacle is kept when it lies inside [0.02, 0.98]², at least 0.03 from every kept obstacle and at
least 0.05 from x0, and is not a sliver (area >= 0.0015). Obstacles are simply connected and pairwise
apart, and none touches the border of D, so the free space is connected: every goal placed in it is
reachable. Then the goals: each a star (as above, ρ uniform on [0.03, 0.06]) or an axis-parallel square
of side uniform on [0.04, 0.09], equally likely, kept when it lies inside [0.02, 0.98]², at least 0.02
from every obstacle and every other goal, and at least 0.05 from x0. Should 4,000 draws not place every
obstacle, the scale of the remaining ones shrinks by 10 % (never needed by the default family).

Formulas (``--formulas``): the report's ``G(!obstacle & F goal1 & F goal2 & F goal3)`` (``report``) and
:func:`ltlplan.patterns.pattern_formula` over the map's goals with ``G !obstacle``: ``visit`` (first three
goals, any order: its automaton has 2^n states, so n = 3 keeps its product as large as the report's),
``sequenced-visit`` and ``patrol`` over all n goals (3 … 5). The automaton is the default translation of
:func:`ltlplan.automata.buchi_automaton`.

Each configuration (map, formula, m) runs in a fresh Python process, as in ``benchmarks/scale.py``: load the
map (a JSON scenario), build the roadmap (seed ``--seed``, r for about 17 neighbours per vertex:
r = sqrt(17 μ(D) / (π m))), the automaton, the product, the certified lasso search; it reports the wall
seconds of each stage, the total (end to end: load, roadmap, automaton, product, search) and the peak
resident memory (``ru_maxrss``). ``--repeats`` runs of each configuration keep the minimum of each
column (the machine is shared: the minimum is the least disturbed run); costs must agree. Run::

    python benchmarks/map_family.py [--seeds 8] [--only 4 5] [--m 1000000] [--formulas report visit
                                     sequenced-visit patrol] [--repeats 2] [--seed 0] [--code DIR]
                                     [--json OUT.json] [--list]

A 10⁶ configuration took 14 to 43 s and up to 3 GB on the shared 2-core machine; the default run (8 maps
× 4 formulas × 2 repeats) about 30 minutes. ``--m 100000`` is a quick run (about 2 minutes). ``--list``
prints the maps (regions, polygon vertices) without planning. The markdown table goes to stdout: one row
per configuration, then the worst case of each column.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import shapely
from _fresh import PLAN_CHILD, emit, run_child  # benchmarks/_fresh.py, beside this script

REPORT = "G(!obstacle & F goal1 & F goal2 & F goal3)"
KINDS = ("report", "visit", "sequenced-visit", "patrol")
X0 = (0.02, 0.02)
_INNER = shapely.box(0.02, 0.02, 0.98, 0.98)
_ATTEMPTS = 4000



# --------------------------------------------------------------------------------------------------------
# The family
# --------------------------------------------------------------------------------------------------------

def _star(rng: np.random.Generator, centre: np.ndarray, rho: float) -> shapely.Polygon:
    count = int(rng.integers(7, 19))
    angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, count))
    radii = rng.uniform(0.35 * rho, rho, count)
    return shapely.Polygon(centre + np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))


def _boxes(rng: np.random.Generator, centre: np.ndarray, scale: float) -> shapely.Polygon | None:
    def box_at(c: np.ndarray) -> shapely.Polygon:
        w, h = rng.uniform(0.02, 0.16, 2) * scale
        return shapely.box(c[0] - w / 2, c[1] - h / 2, c[0] + w / 2, c[1] + h / 2)

    first = box_at(centre)
    parts = [first]
    for _ in range(int(rng.integers(1, 3))):
        lo, hi = np.array(first.bounds[:2]), np.array(first.bounds[2:])
        for _try in range(20):
            part = box_at(rng.uniform(lo - 0.06 * scale, hi + 0.06 * scale))
            if part.intersection(first).area > 1e-5:
                parts.append(part)
                break
    union = shapely.union_all(parts)
    if not isinstance(union, shapely.Polygon) or len(union.interiors):
        return None
    return shapely.simplify(union, 0.0)  # drops the collinear vertices the union leaves


def _hull(rng: np.random.Generator, centre: np.ndarray, scale: float) -> shapely.Polygon:
    half = rng.uniform(0.04, 0.10) * scale
    pts = centre + rng.uniform(-half, half, (int(rng.integers(4, 10)), 2))
    return shapely.convex_hull(shapely.multipoints(pts))


def family_map(seed: int, seeds: int) -> dict:
    """Map ``seed`` of a family of ``seeds`` maps as a scenario mapping (the module docstring's recipe)."""
    k = 5 + (round(15 * seed / (seeds - 1)) if seeds > 1 else 0)
    n_goals = 3 + seed % 3
    rng = np.random.default_rng(7000 + seed)
    x0 = shapely.Point(X0)
    obstacles: list[shapely.Polygon] = []
    scale, attempts = 1.0, 0
    while len(obstacles) < k - n_goals:
        attempts += 1
        if attempts % _ATTEMPTS == 0:
            scale *= 0.9
        centre = rng.uniform(0.1, 0.9, 2)
        shape = int(rng.integers(3))
        poly: shapely.Polygon | None
        if shape == 0:
            poly = _star(rng, centre, rng.uniform(0.06, 0.13) * scale)
        elif shape == 1:
            poly = _boxes(rng, centre, scale)
        else:
            poly = _hull(rng, centre, scale)
        if (poly is None or not poly.is_valid or poly.area < 0.0015 * scale**2 or not _INNER.contains(poly)
                or poly.distance(x0) < 0.05 or any(poly.distance(o) < 0.03 for o in obstacles)):
            continue
        obstacles.append(poly)
    goals: list[shapely.Polygon] = []
    while len(goals) < n_goals:
        centre = rng.uniform(0.06, 0.94, 2)
        if rng.integers(2):
            poly = _star(rng, centre, rng.uniform(0.03, 0.06))
        else:
            side = rng.uniform(0.04, 0.09)
            poly = shapely.box(*(centre - side / 2), *(centre + side / 2))
        if (not poly.is_valid or not _INNER.contains(poly) or poly.distance(x0) < 0.05
                or any(poly.distance(o) < 0.02 for o in obstacles + goals)):
            continue
        goals.append(poly)

    def ring(p: shapely.Polygon) -> list[list[float]]:
        return np.round(shapely.get_coordinates(p.exterior)[:-1], 6).tolist()

    regions = [{"name": f"O{i}", "labels": ["obstacle"], "polygon": ring(p)} for i, p in enumerate(obstacles)]
    regions += [{"name": f"G{i + 1}", "labels": [f"goal{i + 1}"], "polygon": ring(p)}
                for i, p in enumerate(goals)]
    return {"name": f"family{seed}", "bounds": [[0, 1], [0, 1]], "initial": list(X0), "regions": regions}


def formula_of(kind: str, n_goals: int) -> str:
    """The formula of ``kind`` (:data:`KINDS`) on a map with goals goal1 … goal{n_goals}."""
    from ltlplan.patterns import pattern_formula

    goals = [f"goal{i + 1}" for i in range(n_goals)]
    if kind == "report":
        return REPORT
    if kind == "visit":
        return pattern_formula("visit", goals[:3], ["obstacle"])
    return pattern_formula(kind, goals, ["obstacle"])


# --------------------------------------------------------------------------------------------------------
# Measuring
# --------------------------------------------------------------------------------------------------------

_COLUMNS = ("load", "roadmap", "automaton", "product", "search", "total", "peak_rss_mb")


def measure(path: str, m: int, seed: int, formula: str, code: str | None, repeats: int) -> dict:
    """The minimum of each timing and of the peak memory over ``repeats`` fresh runs; the rest from the
    first; ``same_cost`` whether every run found the same cost."""
    runs = [run_child(PLAN_CHILD, [path, str(m), str(seed), formula], code) for _ in range(max(1, repeats))]
    row = dict(runs[0])
    for key in _COLUMNS:
        row[key] = min(r[key] for r in runs)
    row["same_cost"] = all(r["cost"] == runs[0]["cost"] for r in runs)
    return row


def markdown(rows: list[dict]) -> str:
    head = ("| map | regions | vertices | formula | product states | roadmap s | automaton s | product s | "
            "search s | total s | peak RSS MB | cost |")
    lines = [head, "|---|" + "---:|" * 2 + "---|" + "---:|" * 8]
    for r in rows:
        lines.append(f"| {r['map']} | {r['regions']} | {r['vertices']} | {r['kind']} | "
                     f"{r['product_states']:,} | {r['roadmap']:.2f} | {r['automaton']:.2f} | "
                     f"{r['product']:.2f} | {r['search']:.2f} | {r['total']:.2f} | "
                     f"{r['peak_rss_mb']:,.0f} | {r['cost']:.4f} |")
    worst = {key: max(rows, key=lambda r, key=key: r[key]) for key in _COLUMNS}
    lines.append(f"| **worst** | | | | {max(r['product_states'] for r in rows):,} | "
                 + " | ".join(f"**{worst[key][key]:.2f}** ({worst[key]['map']}, {worst[key]['kind']})"
                              for key in ("roadmap", "automaton", "product", "search", "total"))
                 + f" | **{worst['peak_rss_mb']['peak_rss_mb']:,.0f}** ({worst['peak_rss_mb']['map']}, "
                 f"{worst['peak_rss_mb']['kind']}) | |")
    ratio = max(rows, key=lambda r: r["search"] / r["roadmap"])
    lines.append("")
    lines.append(f"search <= roadmap on every configuration: {all(r['search'] <= r['roadmap'] for r in rows)}"
                 f" (largest search / roadmap {ratio['search'] / ratio['roadmap']:.2f}, {ratio['map']}, "
                 f"{ratio['kind']}); every lasso certified optimal: {all(r['optimal'] for r in rows)}; "
                 f"costs equal across repeats: {all(r['same_cost'] for r in rows)}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8, help="maps 0 … S-1")
    parser.add_argument("--only", type=int, nargs="+", help="run only these maps of the family")
    parser.add_argument("--m", type=int, default=1_000_000)
    parser.add_argument("--formulas", nargs="+", default=list(KINDS), choices=KINDS)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0, help="the roadmap's sampling seed")
    parser.add_argument("--code", default=None, help="import ltlplan from this directory instead")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    parser.add_argument("--list", action="store_true", help="print the maps and stop")
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for s in args.only if args.only is not None else range(args.seeds):
            scenario = family_map(s, args.seeds)
            regions = scenario["regions"]
            vertices = sum(len(r["polygon"]) for r in regions)
            n_goals = sum(1 for r in regions if r["labels"][0] != "obstacle")
            if args.list:
                print(f"{scenario['name']}: {len(regions)} regions ({n_goals} goals), {vertices} vertices")
                continue
            path = str(Path(tmp) / f"{scenario['name']}.json")
            Path(path).write_text(json.dumps(scenario), encoding="utf-8")
            for kind in args.formulas:
                formula = formula_of(kind, n_goals)
                row = measure(path, args.m, args.seed, formula, args.code, args.repeats)
                rows.append({"map": scenario["name"], "regions": len(regions), "vertices": vertices,
                             "kind": kind, "formula": formula, "m": args.m} | row)
                print(f"{scenario['name']} {kind}: total {row['total']:.2f} s, search {row['search']:.2f} s, "
                      f"roadmap {row['roadmap']:.2f} s, {row['peak_rss_mb']:.0f} MB, cost {row['cost']:.4f}",
                      file=sys.stderr, flush=True)
    if args.list:
        return 0
    emit(f"m = {args.m:,}, seed {args.seed}, r for ~17 neighbours, {args.seeds} maps, min of "
         f"{args.repeats} runs", markdown(rows), rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
