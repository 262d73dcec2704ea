"""Benchmark: roadmap planning end to end at large m — seconds per stage and peak memory.

Fills the table "Scale" of ``docs/planning.md``. For each map and m, one fresh Python process builds the
roadmap (r for about 17 neighbours per vertex: r = sqrt(17 μ(D) / (π m))), the product with the Büchi
automaton of ``--formula`` (default the report's ``G(!obstacle & F goal1 & F goal2 & F goal3)``) and runs
the certified lasso search; it reports the wall seconds of each stage and its peak resident memory
(``getrusage(RUSAGE_SELF).ru_maxrss``). Each configuration runs ``--repeats`` times and the table keeps
the minimum of each column (the machine is shared: the minimum is the least disturbed run). With
``--code DIR`` the child processes import ltlplan from DIR instead (for instance an unpacked
``git archive`` of an older commit), so that two versions can be measured in the same run. Run::

    python benchmarks/scale.py [--maps fig1 many_goals] [--sizes 1000 10000 100000 300000 1000000]
                               [--repeats 2] [--seed 0] [--code DIR] [--json OUT.json]

``many_goals`` is ``ltlplan/experiments/data/many_goals.yaml`` (nine regions and the free space: ten).
A 10⁶ configuration takes about a minute and 2.5 GB; the markdown table goes to stdout.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from _fresh import PLAN_CHILD, emit, run_child  # benchmarks/_fresh.py, beside this script

FORMULA = "G(!obstacle & F goal1 & F goal2 & F goal3)"
ROOT = Path(__file__).resolve().parent.parent
MAPS = {"fig1": "fig1", "many_goals": str(ROOT / "ltlplan/experiments/data/many_goals.yaml")}



def run_one(scenario: str, m: int, seed: int, formula: str, code: str | None) -> dict:
    """One configuration in a fresh process (so that its peak memory is its own)."""
    return run_child(PLAN_CHILD, [scenario, str(m), str(seed), formula], code)


def measure(scenario: str, m: int, seed: int, formula: str, code: str | None, repeats: int) -> dict:
    """The minimum of each timing and of the peak memory over ``repeats`` runs; the rest from the first."""
    runs = [run_one(scenario, m, seed, formula, code) for _ in range(max(1, repeats))]
    row = dict(runs[0])
    for key in ("roadmap", "product", "search", "peak_rss_mb"):
        row[key] = min(r[key] for r in runs)
    row["same_cost"] = all(r["cost"] == runs[0]["cost"] for r in runs)
    return row


def markdown(rows: list[dict]) -> str:
    head = ("| map | m | edges | product states | product edges | roadmap s | product s | search s | "
            "total s | peak RSS MB | cost | optimal |")
    lines = [head, "|" + "---:|" * (head.count("|") - 1)]
    for r in rows:
        total = r["roadmap"] + r["product"] + r["search"]
        lines.append(f"| {r['map']} | {r['m']:,} | {r['edges']:,} | {r['product_states']:,} | "
                     f"{r['product_edges']:,} | {r['roadmap']:.2f} | {r['product']:.2f} | "
                     f"{r['search']:.2f} | "
                     f"{total:.2f} | {r['peak_rss_mb']:,.0f} | {r['cost']:.4f} | {r['optimal']} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", nargs="+", default=list(MAPS), help="fig1, many_goals or scenario files")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000, 300000, 1000000])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--formula", default=FORMULA)
    parser.add_argument("--code", default=None, help="import ltlplan from this directory instead")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    rows = []
    for name in args.maps:
        for m in args.sizes:
            row = measure(MAPS.get(name, name), m, args.seed, args.formula, args.code, args.repeats)
            rows.append({"map": name, "m": m} | row)
            print(f"{name} m = {m:,} done", file=sys.stderr, flush=True)
    emit(f"formula `{args.formula}`, seed {args.seed}, r for ~17 neighbours, min of {args.repeats} runs",
         markdown(rows), rows, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
