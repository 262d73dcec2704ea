"""Benchmark: the optimal lasso cost against m with PRM*'s radius (``radius="auto"``).

Fills the table "Convergence with PRM*'s radius" of ``docs/planning.md`` and draws
``docs/figures/cost_convergence.png``. For each m and seed the roadmap uses r(m) = γ (log n / n)^(1/d),
n = m + 1, γ = 1.1 × Karaman & Frazzoli's bound 2 (1 + 1/d)^(1/d) (μ(X_free)/ζ_d)^(1/d)
(:func:`ltlplan.roadmap.prm.prm_star_radius`), and the planner returns the certified cheapest lasso of
that roadmap for ``--formula`` (default the report's ``G(!obstacle & F goal1 & F goal2 & F goal3)``).
PRM* is asymptotically optimal, so the costs decrease towards the cost of the best continuous plan; the
table shows the mean and spread over seeds and the change from the previous m. Each configuration runs
in a fresh process (peak memory per row). Run::

    python benchmarks/convergence.py [--scenario fig1] [--sizes 1000 3000 ... 1000000] [--seeds 0 1 2]
                                     [--large 100000] [--figure docs/figures/cost_convergence.png]
                                     [--json OUT.json] [--add EARLIER.json ...]

``--add`` merges the rows of earlier ``--json`` outputs into the table and the figure, so that a long sweep
can run in pieces (each under a few minutes).

Sizes of at least ``--large`` run with the first seed only. With PRM*'s radius a vertex has about
7.3 log n neighbours (83 at n = 10⁶ on fig1, against 17 in ``benchmarks/scale.py``), so m = 10⁶ needs
about 4·10⁷ roadmap edges, several minutes and more than 10 GB; the memory check refuses it where it
would not fit.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from _fresh import emit, run_child  # benchmarks/_fresh.py, beside this script

FORMULA = "G(!obstacle & F goal1 & F goal2 & F goal3)"
ROOT = Path(__file__).resolve().parent.parent

_CHILD = r"""
import json, resource, sys, time
from ltlplan.planning.planner import plan
scenario, m, seed, formula = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
t0 = time.perf_counter()
p = plan(scenario, formula, samples=m, radius="auto", seed=seed)
print(json.dumps({"cost": p.cost, "optimal": p.optimal, "radius": p.radius,
                  "edges": int(len(p.transition_system.edges)), "seconds": time.perf_counter() - t0,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def run_one(scenario: str, m: int, seed: int, formula: str) -> dict:
    """One run in a fresh process (so that its peak memory is its own)."""
    return run_child(_CHILD, [scenario, str(m), str(seed), formula])


def summarize(rows: list[dict]) -> list[dict]:
    """Per m: mean cost over seeds, its spread, and the relative change from the previous m."""
    out: list[dict] = []
    for m in sorted({r["m"] for r in rows}):
        costs = [r["cost"] for r in rows if r["m"] == m and r["cost"] is not None]
        same = [r for r in rows if r["m"] == m]
        mean = sum(costs) / len(costs) if costs else float("nan")
        prev = out[-1]["mean"] if out else None
        out.append({"m": m, "radius": same[0]["radius"], "edges": same[0]["edges"], "seeds": len(same),
                    "found": len(costs), "mean": mean, "min": min(costs, default=float("nan")),
                    "max": max(costs, default=float("nan")),
                    "change": None if prev is None else (mean - prev) / prev,
                    "seconds": max(r["seconds"] for r in same),
                    "peak_rss_mb": max(r["peak_rss_mb"] for r in same),
                    "optimal": all(r["optimal"] for r in same if r["cost"] is not None)})
    return out


def markdown(summary: list[dict]) -> str:
    head = ("| m | r | edges | seeds (found) | mean cost | min | max | change | all optimal | seconds | "
            "peak RSS MB |")
    lines = [head, "|" + "---:|" * (head.count("|") - 1)]
    for s in summary:
        change = "—" if s["change"] is None else f"{100 * s['change']:+.2f} %"
        lines.append(f"| {s['m']:,} | {s['radius']:.5f} | {s['edges']:,} | {s['seeds']} ({s['found']}) | "
                     f"{s['mean']:.4f} | {s['min']:.4f} | {s['max']:.4f} | {change} | {s['optimal']} | "
                     f"{s['seconds']:.1f} | {s['peak_rss_mb']:,.0f} |")
    return "\n".join(lines)


def figure(rows: list[dict], summary: list[dict], path: str, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    found = [r for r in rows if r["cost"] is not None]
    ax.scatter([r["m"] for r in found], [r["cost"] for r in found], s=12, color="0.6", label="one seed")
    ax.plot([s["m"] for s in summary], [s["mean"] for s in summary], "o-", color="C0",
            label="mean over seeds")
    ax.set_xscale("log")
    ax.set_xlabel("samples m")
    ax.set_ylabel("optimal lasso cost on the roadmap")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="fig1")
    parser.add_argument("--sizes", type=int, nargs="*",
                        default=[1000, 3000, 10000, 30000, 100000, 300000, 1000000])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--large", type=int, default=100000, help="from this m on, the first seed only")
    parser.add_argument("--formula", default=FORMULA)
    parser.add_argument("--figure", default=str(ROOT / "docs/figures/cost_convergence.png"))
    parser.add_argument("--json", help="also write the rows to this JSON file")
    parser.add_argument("--add", nargs="*", default=[], help="rows of earlier --json outputs to include")
    args = parser.parse_args(argv)
    rows = []
    for path in args.add:
        with open(path, encoding="utf-8") as fh:
            rows += json.load(fh)["rows"]
    for m in args.sizes:
        for seed in (args.seeds[:1] if m >= args.large else args.seeds):
            rows.append({"m": m, "seed": seed} | run_one(args.scenario, m, seed, args.formula))
            print(f"m = {m:,} seed {seed}: cost {rows[-1]['cost']}", file=sys.stderr, flush=True)
    summary = summarize(rows)
    emit(f"{args.scenario}, formula `{args.formula}`, radius='auto' (PRM*, 1.1 × the bound)",
         markdown(summary), {"rows": rows, "summary": summary}, args.json)
    if args.figure:
        figure(rows, summary, args.figure, f"{args.scenario}: {args.formula}, PRM* radius")
    return 0


if __name__ == "__main__":
    sys.exit(main())
