"""Samples versus success: how many PRM samples uniform and LTL-guided sampling need ([PPFM §4.1.1, §4.3]).

For every scenario × sampler × m on a log grid and many seeds, the roadmap of [PPFM §4.1] is built with m
samples, the cheapest accepting lasso of T × B is searched ([PPFM §4.3]), and the run counts as a success
when a plan exists. The script reports the success rate with Wilson 95 % intervals, the median cost of
the plans found and the median seconds per run, and the smallest m at which each sampler reaches 90 %
success (with the ratio uniform / guided) as a markdown table.

Runs are spread over the machine's cores (``concurrent.futures`` processes) with a tqdm progress bar, or
over an existing Dask cluster with ``--scheduler ADDRESS``. Outputs, under ``--out``:

* ``runs.csv`` — one row per run;
* ``summary.csv`` and ``summary.json`` — one row per scenario × sampler × m (the JSON also holds the
  configuration and the 90 % table);
* ``m90.md`` — the 90 % table;
* ``samples_vs_success.png`` — success rate against m (log axis), one line per sampler, one panel per
  scenario, with the Wilson intervals shaded.

Once a sampler succeeds on every seed at ``--stop-after-full`` consecutive grid points of a scenario, its
larger m are not run (its curve ends there; probabilistic completeness, [PPFM §4.3], says it stays near 1).
Example::

    python benchmarks/samples_vs_success.py --seeds 100 --out benchmarks/results
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import math
import os
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCENARIO_DIR = HERE / "scenarios"
DEFAULT_GRID = (25, 50, 100, 200, 400, 800, 1600, 3200, 6400)
SAMPLERS = ("uniform", "guided")


@dataclass(frozen=True)
class BenchmarkScenario:
    """A benchmark: a scenario (file under ``scenarios/`` or built-in name), its formula and radius."""

    name: str
    source: str
    formula: str
    radius: float
    note: str = ""

    def path(self) -> str:
        """The scenario as :func:`~ltlplan.world.scenario.load_scenario` takes it (a path or a built-in)."""
        candidate = SCENARIO_DIR / self.source
        return str(candidate) if candidate.suffix in (".yaml", ".yml", ".json") else self.source


# The scenario schema has no formula key ([spec §1]), so formula and radius live here.
SCENARIOS: dict[str, BenchmarkScenario] = {
    s.name: s
    for s in (
        BenchmarkScenario("fig1", "fig1", "G(!obstacle & F goal1 & F goal2 & F goal3)", 0.2,
                          "the report's Fig. 1 example (built-in), [PPFM §4.4]"),
        BenchmarkScenario("narrow_passage", "narrow_passage.yaml", "G !obstacle & G F goal1 & G F home", 0.12,
                          "a 0.03 gap through a wall 0.1 thick"),
        BenchmarkScenario("small_goals", "small_goals.yaml",
                          "G !obstacle & G F goal1 & G F goal2 & G F goal3", 0.15,
                          "three goals of 0.64 % of D each"),
        BenchmarkScenario("many_goals", "many_goals.yaml",
                          "G !obstacle & F(goal1 & F(goal2 & F(goal3 & F(goal4 & F(goal5 & F goal6)))))",
                          0.15, "six goals of 1 % of D, visited in order"),
        BenchmarkScenario("boxes3d", "boxes3d.yaml", "G !obstacle & G F goal1 & G F goal2", 0.25,
                          "3-D: pillars and a slab, two goals of 0.34 % of D"),
        BenchmarkScenario("maze", "maze.yaml", "G !obstacle & F goal1", 0.1,
                          "a serpentine maze, goal at the far end"),
    )
}


# ------------------------------------------------------------------------------------------------------
# One run
# ------------------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=32)
def _region_map(source: str):
    from ltlplan.world.scenario import load_scenario

    return load_scenario(source)


def run_task(task: tuple[str, str, str, float, str, int, int, float | None]) -> dict:
    """Run one (scenario, sampler, m, seed): build the roadmap, search the lasso, check the plan.

    ``task`` is ``(scenario name, scenario source, formula, radius, sampler, m, seed, search_budget)``,
    plain data so that it pickles to any worker.
    """
    from ltlplan.planning.planner import plan_on_transition_system
    from ltlplan.roadmap.guided import guided_roadmap
    from ltlplan.roadmap.prm import build_roadmap

    name, source, formula, radius, sampler, m, seed, budget = task
    region_map = _region_map(source)
    start = time.perf_counter()
    if sampler == "guided":
        ts = guided_roadmap(region_map, formula, m, radius, seed=seed)
    else:
        ts = build_roadmap(region_map, m, radius, seed=seed, sampler=sampler)
    roadmap_seconds = time.perf_counter() - start
    plan = plan_on_transition_system(ts, formula, search_budget=budget, roadmap_seconds=roadmap_seconds)
    seconds = time.perf_counter() - start
    verified = bool(plan.verify(strict=False)) if plan.found else None
    return {
        "scenario": name, "sampler": sampler, "m": m, "seed": seed, "found": bool(plan.found),
        "cost": float(plan.cost) if plan.found else None, "optimal": bool(plan.optimal),
        "verified": verified, "seconds": seconds, "roadmap_seconds": roadmap_seconds,
        "vertices": ts.num_states, "edges": int(len(ts.edges)),
    }


# ------------------------------------------------------------------------------------------------------
# Statistics
# ------------------------------------------------------------------------------------------------------


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95 % by default); (0, 1) when n = 0."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # At k = 0 and k = n the interval ends exactly at 0 and 1; say so without rounding error.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def summarize(rows: Iterable[dict]) -> list[dict]:
    """One row per scenario × sampler × m: runs, successes, rate, Wilson 95 %, median cost and seconds."""
    groups: dict[tuple[str, str, int], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["scenario"], row["sampler"], int(row["m"])), []).append(row)
    out = []
    for (scenario, sampler, m), runs in sorted(groups.items()):
        found = [r for r in runs if r["found"]]
        low, high = wilson_interval(len(found), len(runs))
        costs = [float(r["cost"]) for r in found]
        out.append({
            "scenario": scenario, "sampler": sampler, "m": m, "runs": len(runs), "successes": len(found),
            "rate": len(found) / len(runs), "wilson_low": low, "wilson_high": high,
            "median_cost": statistics.median(costs) if costs else None,
            "median_seconds": statistics.median(float(r["seconds"]) for r in runs),
            "verified_failures": sum(1 for r in found if r.get("verified") is False),
        })
    return out


def m_at_rate(summary: Sequence[dict], scenario: str, sampler: str, level: float = 0.9) -> dict:
    """The smallest grid m whose success rate reaches ``level``, and a log-linear interpolation of it.

    Returns ``{"m": grid value or None, "m_interpolated": float or None}``; None when no grid point
    reaches the level.
    """
    rows = sorted((r for r in summary if r["scenario"] == scenario and r["sampler"] == sampler),
                  key=lambda r: r["m"])
    previous = None
    for row in rows:
        if row["rate"] >= level:
            if previous is None or previous["rate"] >= level:
                return {"m": row["m"], "m_interpolated": float(row["m"])}
            # Interpolate in log m between the last grid point below the level and this one.
            lo, hi = math.log(previous["m"]), math.log(row["m"])
            t = (level - previous["rate"]) / (row["rate"] - previous["rate"])
            return {"m": row["m"], "m_interpolated": math.exp(lo + t * (hi - lo))}
        previous = row
    return {"m": None, "m_interpolated": None}


def m90_table(summary: Sequence[dict], scenarios: Sequence[str], samplers: Sequence[str] = SAMPLERS,
              level: float = 0.9) -> list[dict]:
    """Per scenario: the m at which each sampler first reaches ``level`` success, and uniform / guided."""
    table = []
    for scenario in scenarios:
        row: dict = {"scenario": scenario}
        for sampler in samplers:
            row[sampler] = m_at_rate(summary, scenario, sampler, level)
        u, g = row.get("uniform", {}).get("m_interpolated"), row.get("guided", {}).get("m_interpolated")
        row["ratio"] = u / g if u and g else None
        ug, gg = row.get("uniform", {}).get("m"), row.get("guided", {}).get("m")
        row["ratio_grid"] = ug / gg if ug and gg else None
        table.append(row)
    return table


def markdown_table(table: Sequence[dict], grid: Sequence[int], level: float = 0.9) -> str:
    """The 90 % table as markdown: grid m (interpolated m) per sampler and the uniform / guided ratio."""
    top = max(grid)
    pct = f"{level:.0%}"

    def cell(entry: dict) -> str:
        if entry.get("m") is None:
            return f"> {top}"
        return f"{entry['m']} ({entry['m_interpolated']:.0f})"

    lines = [f"| scenario | uniform m at {pct} | guided m at {pct} | uniform / guided |", "|---|---|---|---|"]
    for row in table:
        if row["ratio"] is not None:
            ratio = f"{row['ratio']:.2f} (grid {row['ratio_grid']:.2f})"
        elif row["uniform"].get("m") is None and row["guided"].get("m") is not None:
            ratio = f"> {top / row['guided']['m_interpolated']:.1f}"
        else:
            ratio = "n/a"
        lines.append(f"| {row['scenario']} | {cell(row['uniform'])} | {cell(row['guided'])} | {ratio} |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------------------
# Running the sweep
# ------------------------------------------------------------------------------------------------------


class _NoProgress:
    """Stands in for a tqdm bar when progress is off, so tqdm is only needed when it is shown."""

    def __enter__(self) -> _NoProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def update(self, n: int = 1) -> None:
        return None

    def set_description(self, text: str) -> None:
        return None


def _progress(total: int, enabled: bool):
    if not enabled:
        return _NoProgress()
    from tqdm import tqdm

    return tqdm(total=total, unit="run", dynamic_ncols=True, file=sys.stderr)


def _run_local(tasks: list[tuple], pool: ProcessPoolExecutor | None, bar) -> list[dict]:
    out = []
    if pool is None:
        for task in tasks:
            out.append(run_task(task))
            bar.update()
        return out
    futures = [pool.submit(run_task, task) for task in tasks]
    for future in as_completed(futures):
        out.append(future.result())
        bar.update()
    return out


def _run_dask(tasks: list[tuple], client, bar) -> list[dict]:
    from distributed import as_completed as dask_completed

    futures = client.map(run_task, tasks, pure=False)
    out = []
    for future in dask_completed(futures):
        out.append(future.result())
        bar.update()
    return out


def sweep(scenarios: Sequence[str], grid: Sequence[int], seeds: Sequence[int], *,
          samplers: Sequence[str] = SAMPLERS, workers: int | None = None, client=None,
          stop_after_full: int = 1, search_budget: float | None = None, progress: bool = True,
          log: Callable[[str], None] | None = None) -> list[dict]:
    """Run every scenario × sampler × m × seed and return the per-run rows.

    The grid is walked in increasing m; a (scenario, sampler) pair whose success rate was 1 on
    ``stop_after_full`` consecutive grid points (0: never stop) skips the larger m.
    """
    unknown = [s for s in scenarios if s not in SCENARIOS]
    if unknown:
        raise SystemExit(f"unknown scenario(s) {', '.join(unknown)}; known: {', '.join(SCENARIOS)}")
    grid = sorted(set(int(m) for m in grid))
    active = {(s, p): 0 for s in scenarios for p in samplers}  # consecutive full-success grid points
    rows: list[dict] = []
    workers = workers or os.cpu_count() or 1
    pool = None
    if client is None and workers > 1:
        # Spawned, not forked, workers: OMPL and Spot are not fork-safe in every build. One pool for the
        # whole sweep, so each worker imports them once.
        import multiprocessing

        pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        _sweep_levels(scenarios, grid, seeds, samplers, active, rows, pool, client, stop_after_full,
                      search_budget, progress, log)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    return rows


def _sweep_levels(scenarios, grid, seeds, samplers, active, rows, pool, client, stop_after_full,
                  search_budget, progress, log) -> None:
    for m in grid:
        groups = [g for g, full in active.items() if stop_after_full <= 0 or full < stop_after_full]
        if not groups:
            break
        tasks = [(s, SCENARIOS[s].path(), SCENARIOS[s].formula, SCENARIOS[s].radius, p, m, seed,
                  search_budget) for s, p in groups for seed in seeds]
        start = time.perf_counter()
        with _progress(len(tasks), progress) as bar:
            bar.set_description(f"m={m}")
            level = _run_dask(tasks, client, bar) if client is not None else _run_local(tasks, pool, bar)
        rows.extend(level)
        for group in groups:
            found = [r["found"] for r in level if (r["scenario"], r["sampler"]) == group]
            active[group] = active[group] + 1 if all(found) else 0
        if log:
            wins = {g: 0 for g in groups}
            for r in level:
                wins[(r["scenario"], r["sampler"])] += bool(r["found"])
            rates = ", ".join(f"{s}/{p}: {wins[(s, p)]}/{len(seeds)}" for s, p in groups)
            log(f"m={m}: {time.perf_counter() - start:.0f} s; {rates}")


# ------------------------------------------------------------------------------------------------------
# Outputs
# ------------------------------------------------------------------------------------------------------


def _write_csv(path: Path, rows: Sequence[dict]) -> None:
    fields = list(rows[0]) if rows else []
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def plot_success(summary: Sequence[dict], scenarios: Sequence[str], path: Path,
                 samplers: Sequence[str] = SAMPLERS) -> None:
    """Success rate against m (log axis), one line per sampler, one panel per scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    cols = min(3, len(scenarios))
    rows_n = math.ceil(len(scenarios) / cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(4.2 * cols, 3.4 * rows_n), squeeze=False, sharey=True)
    styles = {"uniform": ("tab:gray", "o"), "guided": ("tab:blue", "s")}
    grid = sorted({r["m"] for r in summary})
    ticks = [m for m in grid if m in (25, 50, 100, 200, 400, 800, 1600, 3200, 6400)] or grid
    try:
        for ax, scenario in zip(axes.ravel(), scenarios, strict=False):
            for sampler in samplers:
                pts = sorted((r for r in summary if r["scenario"] == scenario and r["sampler"] == sampler),
                             key=lambda r: r["m"])
                if not pts:
                    continue
                colour, marker = styles.get(sampler, (None, "^"))
                m = [r["m"] for r in pts]
                ax.plot(m, [r["rate"] for r in pts], marker=marker, color=colour, label=sampler, ms=4)
                ax.fill_between(m, [r["wilson_low"] for r in pts], [r["wilson_high"] for r in pts],
                                color=colour, alpha=0.2, lw=0)
            ax.axhline(0.9, color="k", lw=0.6, ls=":")
            ax.set_xscale("log")
            if grid:
                ax.set_xlim(grid[0] / 1.15, grid[-1] * 1.15)
            ax.set_xticks(ticks, [str(m) for m in ticks])
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.set_ylim(-0.02, 1.02)
            ax.set_title(scenario)
            ax.set_xlabel("samples m")
            ax.grid(True, which="both", alpha=0.3)
        for ax in axes[:, 0]:
            ax.set_ylabel("success rate")
        for ax in axes.ravel()[len(scenarios):]:
            ax.set_visible(False)
        axes.ravel()[0].legend(loc="lower right")
        fig.tight_layout()
        fig.savefig(path, dpi=120)
    finally:
        plt.close(fig)


def write_outputs(rows: Sequence[dict], out: Path, scenarios: Sequence[str], grid: Sequence[int],
                  config: dict, samplers: Sequence[str] = SAMPLERS, plot: bool = True) -> dict:
    """Write runs.csv, summary.csv, summary.json, m90.md and the figure; return the JSON document."""
    out.mkdir(parents=True, exist_ok=True)
    rows = sorted(rows, key=lambda r: (r["scenario"], r["sampler"], r["m"], r["seed"]))
    summary = summarize(rows)
    table = m90_table(summary, scenarios, samplers)
    _write_csv(out / "runs.csv", rows)
    _write_csv(out / "summary.csv", summary)
    markdown = markdown_table(table, grid)
    (out / "m90.md").write_text(markdown)
    document = {"config": config, "summary": summary, "m90": table, "m90_markdown": markdown}
    (out / "summary.json").write_text(json.dumps(document, indent=1))
    if plot:
        plot_success(summary, scenarios, out / "samples_vs_success.png", samplers)
    return document


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), metavar="NAME",
                        help=f"scenarios to run (default: all of {', '.join(SCENARIOS)})")
    parser.add_argument("--m", nargs="+", type=int, default=list(DEFAULT_GRID), metavar="M",
                        help="sample counts (default: %(default)s)")
    parser.add_argument("--seeds", type=int, default=100, help="seeds per point (default: %(default)s)")
    parser.add_argument("--first-seed", type=int, default=0, help="first seed (default: %(default)s)")
    parser.add_argument("--samplers", nargs="+", default=list(SAMPLERS), choices=SAMPLERS)
    parser.add_argument("--out", type=Path, default=HERE / "results", help="output folder")
    parser.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on the Dask cluster at ADDRESS instead of local processes")
    parser.add_argument("--stop-after-full", type=int, default=1, metavar="K",
                        help="skip larger m once a sampler succeeded on every seed at K consecutive grid "
                             "points (0: never; default %(default)s)")
    parser.add_argument("--search-budget", type=float, default=None,
                        help="seconds for each cheapest-lasso search (default: no limit)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-plot", action="store_true", help="no figure")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    client = None
    if args.scheduler:
        from distributed import Client

        client = Client(args.scheduler)
    start = time.perf_counter()
    try:
        rows = sweep(args.scenarios, args.m, seeds, samplers=args.samplers, workers=args.workers,
                     client=client, stop_after_full=args.stop_after_full, search_budget=args.search_budget,
                     progress=not args.no_progress, log=lambda line: print(line, file=sys.stderr))
    finally:
        if client is not None:
            client.close()
    config = {"scenarios": {s: asdict(SCENARIOS[s]) for s in args.scenarios}, "grid": sorted(set(args.m)),
              "seeds": len(seeds), "first_seed": args.first_seed, "samplers": args.samplers,
              "stop_after_full": args.stop_after_full, "search_budget": args.search_budget,
              "workers": args.workers or os.cpu_count(), "scheduler": args.scheduler,
              "wall_seconds": time.perf_counter() - start}
    document = write_outputs(rows, args.out, args.scenarios, sorted(set(args.m)), config,
                             args.samplers, plot=not args.no_plot)
    print(document["m90_markdown"], end="")
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
