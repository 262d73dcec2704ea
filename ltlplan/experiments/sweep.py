"""Samples versus success: how many PRM samples uniform and LTL-guided sampling need ([PPFM §4.1.1, §4.3]).

For every case (a scenario with its formula and radius) × sampler × m × seed, :func:`run_task` builds the
roadmap of [PPFM §4.1] with m samples, searches the cheapest accepting lasso of T × B ([PPFM §4.3]), checks
the plan with :meth:`~ltlplan.planning.plan.Plan.verify`, and returns one row. :func:`summarize` turns the
rows into success rates with Wilson 95 % intervals (:func:`ltlplan.stats.wilson_interval`), median cost and
median seconds; :func:`m90_table` gives the smallest grid m at which each sampler reaches 90 % success,
with the median seconds of a run there beside it (a guided sample costs more than a uniform one, so the
ratio of samples alone would flatter it); :func:`write_outputs` writes CSV, JSON, markdown and a figure,
which :class:`SuccessCurves` draws through :mod:`ltlplan.viz.sweep` (matplotlib is loaded only then, and
no backend is selected: the figure is made without pyplot).

Why the rows can be trusted to be the same wherever they run: a run depends on its task alone (the
roadmap on its seed, [spec §3]; the search is exact), so :func:`sweep` gives the same rows in one process,
in a local process pool, or on a Dask cluster; it returns them sorted by (scenario, sampler, m, seed).
Tasks are :class:`SweepTask` values and :func:`run_task` is a function of this installed module, so both
pickle by reference and any worker that has ltlplan installed can run them (a separate ``dask worker``
process included). Seconds are the only column that differs between runs of the same task. A worker keeps
each scenario's loaded map and the guided sampler's one-off analysis of it (region geometry and lattice
lead, functions of the map, formula and radius alone; ``guided_roadmap(..., cache=)``) across its runs, so
a guided run's seconds are those of planning on a map already analysed; the first guided run of a
scenario in each worker pays the analysis (a few milliseconds on the benchmark maps).

Once a sampler succeeds on every seed at ``stop_after_full`` consecutive grid points of a case, its larger
m are not run (its curve ends there; probabilistic completeness, [PPFM §4.3], says it stays near 1).

The module is about 650 lines because it keeps the runs, their statistics and the files
they fill together: the columns of a row, of the summary and of the 90 % table are defined once, here, and
callers (the command line, the benchmark script, the notebook) read all of them from one namespace. The
drawing is in :mod:`ltlplan.viz.sweep`.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
import math
import os
import socket
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ltlplan.errors import InputError
from ltlplan.experiments import DEFAULT_GRID  # defined in the package, which the command's parser reads
from ltlplan.experiments.suite import DATA, SCENARIOS, benchmark_scenario
from ltlplan.roadmap.sampling import COMPARED, check_sampler
from ltlplan.sizing import check_memory
from ltlplan.stats import wilson_interval

RUN_COLUMNS = ("scenario", "sampler", "m", "seed", "found", "cost", "optimal", "verified", "seconds",
               "roadmap_seconds", "vertices", "edges", "product_states")
"""The columns of a run row (``runs.csv``)."""


@dataclass(frozen=True)
class SweepCase:
    """One scenario of a sweep: its name in the outputs, the scenario, the formula, the radius and the robot.

    ``robot`` and ``turning_radius`` are those of :func:`~ltlplan.planning.planner.plan` ([spec §9]): with
    ``"dubins"`` or ``"reeds-shepp"`` every run builds a directed roadmap of poses and r is a path length.

    ``scenario`` is anything :func:`~ltlplan.world.scenario.load_scenario` takes as text: a file path or a
    built-in name. :meth:`benchmark` gives the cases of the benchmark table
    (:data:`ltlplan.experiments.suite.SCENARIOS`).

    Examples
    --------
    >>> SweepCase.benchmark("maze").formula
    'G !obstacle & F goal1'
    """

    name: str
    scenario: str
    formula: str
    radius: float
    robot: str = "point"
    turning_radius: float | None = None

    @classmethod
    def benchmark(cls, name: str) -> SweepCase:
        """The case of the benchmark called ``name``."""
        entry = benchmark_scenario(name)
        return cls(entry.name, entry.path(), entry.formula, entry.radius)


@dataclass(frozen=True)
class SweepTask:
    """One run: a case, a sampler, m and a seed (plain data, so it pickles to any worker).

    Examples
    --------
    >>> import pickle
    >>> task = SweepTask(SweepCase.benchmark("fig1"), "guided", 100, 7)
    >>> pickle.loads(pickle.dumps(task)) == task
    True
    """

    case: SweepCase
    sampler: str
    m: int
    seed: int
    search_budget: float | None = None


@functools.lru_cache(maxsize=32)
def _region_map(scenario: str) -> Any:
    from ltlplan.world.scenario import load_scenario

    return load_scenario(scenario)


@functools.lru_cache(maxsize=32)
def _guidance_cache(scenario: str) -> dict:
    """The guided sampler's cache for one scenario in this process (its map is :func:`_region_map`'s)."""
    return {}


@functools.lru_cache(maxsize=32)
def _reachable_sampler(scenario: str, formula: str) -> Any:
    """The reachable sampler of one scenario and formula in this process: its flood fill of the map is
    done once for all the seeds a worker runs (the sampler keeps no state; each run passes its rng)."""
    from ltlplan.planning.planner import reachable_sampler_for

    return reachable_sampler_for(_region_map(scenario), formula)


def run_task(task: SweepTask) -> dict:
    """Run one task: build the roadmap, search the lasso, check the plan; return its row.

    Returns
    -------
    dict
        The columns :data:`RUN_COLUMNS`: ``found``, ``cost`` (None when not found), ``optimal``,
        ``verified`` (did :meth:`Plan.verify` pass; None when not found), ``seconds`` (the whole run),
        ``roadmap_seconds``, ``vertices`` and ``edges`` of the roadmap, and ``product_states``: the
        number of states of the reachable part of T × B (:attr:`Plan.product_states`).

    Examples
    --------
    >>> row = run_task(SweepTask(SweepCase.benchmark("fig1"), "uniform", 150, 0))
    >>> row["found"], row["verified"], row["vertices"]
    (True, True, 151)
    """
    from ltlplan.planning.guided.guided import automaton_for, guided_roadmap
    from ltlplan.planning.planner import plan_on_transition_system
    from ltlplan.roadmap.prm import build_roadmap

    case = task.case
    region_map = _region_map(case.scenario)
    start = time.perf_counter()
    automaton = None
    if task.sampler == "guided":
        # The guided sampler needs the automaton; the search reuses it (as plan() does), so a guided run
        # translates the formula once, like a uniform one.
        automaton = automaton_for(region_map, case.formula)
        # The one-off analysis of the map (region geometry, lattice lead) is reused across the seeds a
        # worker runs, like the loaded map itself: it depends on the map, formula and radius alone.
        ts = guided_roadmap(region_map, automaton, task.m, case.radius, seed=task.seed,
                            cache=_guidance_cache(case.scenario), robot=case.robot,
                            turning_radius=case.turning_radius)
    else:
        sampler: Any = task.sampler
        if sampler == "reachable":   # refused here, as by plan(), for a formula that may touch the obstacle
            sampler = _reachable_sampler(case.scenario, case.formula)
        ts = build_roadmap(region_map, task.m, case.radius, seed=task.seed, sampler=sampler,
                           robot=case.robot, turning_radius=case.turning_radius)
    roadmap_seconds = time.perf_counter() - start
    plan = plan_on_transition_system(ts, case.formula, search_budget=task.search_budget,
                                     roadmap_seconds=roadmap_seconds, automaton=automaton)
    verified = bool(plan.verify(strict=False)) if plan.found else None
    seconds = time.perf_counter() - start
    return {
        "scenario": case.name, "sampler": task.sampler, "m": task.m, "seed": task.seed,
        "found": bool(plan.found), "cost": float(plan.cost) if plan.found and plan.cost is not None else None,
        "optimal": bool(plan.optimal), "verified": verified, "seconds": seconds,
        "roadmap_seconds": roadmap_seconds, "vertices": ts.num_states, "edges": int(len(ts.edges)),
        "product_states": int(plan.product_states),
    }


# ------------------------------------------------------------------------------------------------------
# Statistics
# ------------------------------------------------------------------------------------------------------


def summarize(rows: Iterable[dict]) -> list[dict]:
    """One row per scenario × sampler × m: runs, successes, rate, Wilson 95 %, median cost and seconds.

    Examples
    --------
    >>> rows = [{"scenario": "a", "sampler": "uniform", "m": 10, "found": k < 3, "seconds": 0.5,
    ...          "cost": 1.0 if k < 3 else None, "verified": k < 3 or None} for k in range(4)]
    >>> s = summarize(rows)[0]
    >>> s["successes"], s["rate"], round(s["wilson_low"], 3), s["median_cost"]
    (3, 0.75, 0.301, 1.0)
    """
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
    """The smallest grid m whose success rate reaches ``level``, a log-linear interpolation of it, and the
    median seconds of a run at that grid m.

    Returns ``{"m": grid value or None, "m_interpolated": float or None, "seconds": float or None}``; None
    when no grid point reaches the level.

    Examples
    --------
    >>> rows = [{"scenario": "a", "sampler": "uniform", "m": m, "rate": rate, "median_seconds": m / 1000}
    ...         for m, rate in ((100, 0.5), (200, 1.0))]
    >>> entry = m_at_rate(rows, "a", "uniform")
    >>> entry["m"], round(entry["m_interpolated"]), entry["seconds"]
    (200, 174, 0.2)
    """
    rows = sorted((r for r in summary if r["scenario"] == scenario and r["sampler"] == sampler),
                  key=lambda r: r["m"])
    previous = None
    for row in rows:
        if row["rate"] >= level:
            seconds = row.get("median_seconds")
            if previous is None or previous["rate"] >= level:
                return {"m": row["m"], "m_interpolated": float(row["m"]), "seconds": seconds}
            # Interpolate in log m between the last grid point below the level and this one.
            lo, hi = math.log(previous["m"]), math.log(row["m"])
            t = (level - previous["rate"]) / (row["rate"] - previous["rate"])
            return {"m": row["m"], "m_interpolated": math.exp(lo + t * (hi - lo)), "seconds": seconds}
        previous = row
    return {"m": None, "m_interpolated": None, "seconds": None}


def _ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a and b else None


def m90_table(summary: Sequence[dict], scenarios: Sequence[str], samplers: Sequence[str] = COMPARED,
              level: float = 0.9) -> list[dict]:
    """Per scenario: where each sampler first reaches ``level`` success (m and seconds), and uniform / guided.

    ``ratio`` compares interpolated m, ``ratio_grid`` grid m, ``ratio_seconds`` the median seconds of a run
    at each sampler's grid m (the time each needs for ``level`` success, not just the samples).

    Examples
    --------
    >>> rows = [{"scenario": "a", "sampler": s, "m": m, "rate": 1.0, "median_seconds": t}
    ...         for s, m, t in (("uniform", 400, 0.2), ("guided", 100, 0.1))]
    >>> row = m90_table(rows, ["a"])[0]
    >>> row["ratio_grid"], row["ratio_seconds"]
    (4.0, 2.0)
    """
    table = []
    for scenario in scenarios:
        row: dict = {"scenario": scenario}
        for sampler in samplers:
            row[sampler] = m_at_rate(summary, scenario, sampler, level)
        u, g = row.get("uniform", {}), row.get("guided", {})
        row["ratio"] = _ratio(u.get("m_interpolated"), g.get("m_interpolated"))
        row["ratio_grid"] = _ratio(u.get("m"), g.get("m"))
        row["ratio_seconds"] = _ratio(u.get("seconds"), g.get("seconds"))
        table.append(row)
    return table


def markdown_table(table: Sequence[dict], grid: Sequence[int], level: float = 0.9) -> str:
    """The 90 % table as markdown: grid m (interpolated m) and seconds per run per sampler, and the ratios.

    Examples
    --------
    >>> entry = {"m": 400, "m_interpolated": 370.4, "seconds": 0.25}
    >>> row = {"scenario": "a", "uniform": entry, "ratio": 3.704, "ratio_grid": 4.0, "ratio_seconds": 2.5,
    ...        "guided": {"m": 100, "m_interpolated": 100.0, "seconds": 0.1}}
    >>> print(markdown_table([row], [100, 400]).splitlines()[-1])
    | a | 400 (370) | 0.25 | 100 (100) | 0.1 | 3.70 (grid 4.00) | 2.50 |
    """
    top = max(grid)
    pct = f"{level:.0%}"

    def cell(entry: dict) -> str:
        return f"> {top}" if entry.get("m") is None else f"{entry['m']} ({entry['m_interpolated']:.0f})"

    def seconds(entry: dict) -> str:
        return "-" if entry.get("seconds") is None else f"{entry['seconds']:.2g}"

    lines = [f"| scenario | uniform m at {pct} | uniform s/run | guided m at {pct} | guided s/run "
             f"| uniform / guided (m) | uniform / guided (s) |", "|---|---|---|---|---|---|---|"]
    for row in table:
        uniform, guided = row.get("uniform", {}), row.get("guided", {})
        if row["ratio"] is not None:
            ratio = f"{row['ratio']:.2f} (grid {row['ratio_grid']:.2f})"
        elif uniform.get("m") is None and guided.get("m") is not None:
            ratio = f"> {top / guided['m_interpolated']:.1f}"
        else:
            ratio = "n/a"
        ratio_s = "n/a" if row.get("ratio_seconds") is None else f"{row['ratio_seconds']:.2f}"
        lines.append(f"| {row['scenario']} | {cell(uniform)} | {seconds(uniform)} | {cell(guided)} "
                     f"| {seconds(guided)} | {ratio} | {ratio_s} |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------------------
# Running the sweep
# ------------------------------------------------------------------------------------------------------


class _Progress:
    """A progress line on stderr: tqdm's bar when tqdm is installed, else a plain counter, else nothing."""

    def __init__(self, total: int, enabled: bool, description: str) -> None:
        self._bar: Any = None
        self._plain = False
        self._total, self._done, self._description = total, 0, description
        if not enabled:
            return
        try:
            from tqdm import tqdm
        except ImportError:  # tqdm is optional: a counter on one line does the job
            self._plain = True
            return
        self._bar = tqdm(total=total, unit="run", dynamic_ncols=True, file=sys.stderr, desc=description)

    def update(self) -> None:
        self._done += 1
        if self._bar is not None:
            self._bar.update()
        elif self._plain:
            end = "\n" if self._done == self._total else ""
            print(f"\r{self._description}: {self._done}/{self._total} runs", end=end, file=sys.stderr,
                  flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _as_case(case: SweepCase | str) -> SweepCase:
    return case if isinstance(case, SweepCase) else SweepCase.benchmark(case)


def _load_engines() -> None:
    """Start of a worker process: import OMPL, Spot and numba with SIGINT ignored, then handle it as usual.
    (numba: a worker runs many plans, so its compiled loops pay for their loading; :mod:`ltlplan._jit`.)

    A Ctrl-C at a terminal reaches every worker too. One that lands while OMPL's compiled module
    initializes becomes a C++ exception and aborts the worker with a core dump; ignored during the import,
    it costs nothing, since the sweep's own process receives the same interrupt and stops the pool.
    """
    import signal

    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ltlplan.automata
        import ltlplan.roadmap.prm  # noqa: F401
        from ltlplan import _jit

        _jit.load_compiler()
    finally:
        signal.signal(signal.SIGINT, previous)


def check_cases(cases: Sequence[SweepCase | str]) -> list[SweepCase]:
    """Resolve benchmark names, load every scenario and parse every formula before any run.

    Raises
    ------
    InputError
        An unknown benchmark name, a bad scenario, a formula over unknown propositions, a bad radius, a bad
        robot or turning radius (a car on a map that is not 2-D) or two cases with one name.

    Examples
    --------
    >>> [c.radius for c in check_cases(["fig1", SweepCase("mine", "fig1", "F goal2", 0.3)])]
    [0.2, 0.3]
    >>> check_cases([SweepCase("mine", "fig1", "F goal9", 0.3)])
    Traceback (most recent call last):
    ...
    ltlplan.errors.InputError: formula: unknown proposition 'goal9' in 'F goal9'; ...
    """
    from ltlplan.automata import parse_formula
    from ltlplan.motion.base import motion_model
    from ltlplan.world.inputs import real_parameter

    resolved = [_as_case(c) for c in cases]
    if not resolved:
        raise InputError("give at least one scenario", source="cases")
    names = [c.name for c in resolved]
    if len(set(names)) != len(names):
        raise InputError(f"two cases share a name: {names}", source="cases")
    for case in resolved:
        real_parameter(case.radius, "radius", above=0.0, entry=case.name)
        region_map = _region_map(case.scenario)
        motion_model(case.robot, case.turning_radius).space(region_map)
        parse_formula(case.formula, region_map.propositions)
    return resolved


def _check_size(cases: Sequence[SweepCase], largest: int, workers: int) -> None:
    """Refuse, before any run, a sweep whose largest roadmap does not fit, once per busy worker ([spec §10]).

    Each local worker holds one roadmap at a time, so ``workers`` of the largest m are the peak; a Dask
    cluster's workers have memories of their own (``workers=1`` checks one roadmap against this machine).
    Without the check the first run of that size refuses it inside a worker, after the smaller grid points.
    """
    from ltlplan.motion.base import motion_model
    from ltlplan.roadmap.prm import count_text, estimate_roadmap_bytes

    for case in cases:
        model = motion_model(case.robot, case.turning_radius)
        region_map = _region_map(case.scenario)
        edges, needed = estimate_roadmap_bytes(region_map, largest + 1, case.radius, directed=model.directed,
                                               state_dim=model.state_dim(region_map))
        roadmaps = "a roadmap" if workers == 1 else f"{workers} roadmaps (one per worker), each"
        check_memory(f"{case.name}: {roadmaps} of {count_text(largest + 1)} vertices and about {edges:.2g} "
                     "edges,", needed * workers, parameter="grid", advice="lower the largest grid or workers")


def _portable(case: SweepCase) -> SweepCase:
    """``case`` with a scenario file named by its absolute path: a worker (a Dask worker above all) runs
    in a directory of its own, where a relative path names another file or none. A built-in name stays."""
    path = Path(case.scenario)
    return dataclasses.replace(case, scenario=str(path.resolve())) if path.exists() else case


def sweep(cases: Sequence[SweepCase | str], grid: Sequence[int], seeds: Iterable[int], *,
          samplers: Sequence[str] = COMPARED, workers: int = 1, scheduler: str | None = None,
          client: Any = None, stop_after_full: int = 1, search_budget: float | None = None,
          progress: bool = False, log: Callable[[str], None] | None = None) -> list[dict]:
    """Run every case × sampler × m × seed and return the per-run rows, sorted.

    Parameters
    ----------
    cases
        :class:`SweepCase` values, or names of the benchmark table.
    grid
        Sample counts m (positive integers), walked in increasing order.
    seeds
        Seeds (non-negative integers) per grid point.
    samplers
        Names from :data:`~ltlplan.roadmap.sampling.SAMPLERS` (default: the
        :data:`~ltlplan.roadmap.sampling.COMPARED` ones).
    workers
        Local processes (1: this process). Ignored with ``scheduler`` or ``client``.
    scheduler
        Address of a Dask scheduler (``"tcp://host:8786"``): the runs go to its workers.
    client
        An existing ``distributed.Client`` instead of ``scheduler``.
    stop_after_full
        Skip the larger m of a (case, sampler) once it succeeded on every seed at this many consecutive grid
        points (0: never).
    search_budget
        Seconds for each cheapest-lasso search (None: no limit).
    progress
        Show a progress line on stderr.
    log
        Called with one line per grid point (seconds and successes).

    Returns
    -------
    list of dict
        One row per run (columns :data:`RUN_COLUMNS`), sorted by (scenario, sampler, m, seed).

    Examples
    --------
    >>> rows = sweep(["fig1"], [40, 150], [0, 1], samplers=["uniform"])
    >>> [(r["m"], r["seed"], r["found"]) for r in rows]
    [(40, 0, False), (40, 1, False), (150, 0, True), (150, 1, True)]
    """
    from ltlplan.planning.planner import check_search_budget
    from ltlplan.world.inputs import integer_parameter

    resolved = check_cases(cases)
    grid = sorted({integer_parameter(m, "grid", minimum=1) for m in grid})
    seeds = [integer_parameter(s, "seeds") for s in seeds]
    if not grid or not seeds:
        raise InputError("the grid and the seeds must not be empty", source="grid" if not grid else "seeds")
    samplers = [str(check_sampler(s)) for s in samplers]
    workers = integer_parameter(workers, "workers", minimum=1)
    stop_after_full = integer_parameter(stop_after_full, "stop_after_full")
    search_budget = check_search_budget(search_budget)
    busy = min(workers, len(resolved) * len(samplers) * len(seeds))  # the runs of one grid point at once
    _check_size(resolved, grid[-1], 1 if client is not None else busy)

    own_client = None
    if client is None and scheduler is not None:
        own_client = client = _connect(scheduler)
    pool: Executor | None = None
    if client is None and workers > 1:
        # Spawned, not forked, workers: OMPL and Spot are not fork-safe in every build. One pool for the
        # whole sweep, so each worker imports them once.
        import multiprocessing

        pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_load_engines)
    rows: list[dict] = []
    full = {(c.name, s): 0 for c in resolved for s in samplers}  # consecutive all-success grid points
    try:
        for m in grid:
            groups = [(c, s) for c in resolved for s in samplers
                      if stop_after_full <= 0 or full[(c.name, s)] < stop_after_full]
            if not groups:
                break
            tasks = [SweepTask(_portable(c), s, m, seed, search_budget) for c, s in groups for seed in seeds]
            start = time.perf_counter()
            level = _run(tasks, pool, client, _Progress(len(tasks), progress, f"m={m}"))
            rows.extend(level)
            for c, s in groups:
                found = [r["found"] for r in level if (r["scenario"], r["sampler"]) == (c.name, s)]
                full[(c.name, s)] = full[(c.name, s)] + 1 if all(found) else 0
            if log:
                wins = {g: 0 for g in full}
                for r in level:
                    wins[(r["scenario"], r["sampler"])] += bool(r["found"])
                rates = ", ".join(f"{c.name}/{s}: {wins[(c.name, s)]}/{len(seeds)}" for c, s in groups)
                log(f"m={m}: {time.perf_counter() - start:.1f} s; {rates}")
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
        if own_client is not None:
            own_client.close()
    return sorted(rows, key=lambda r: (r["scenario"], r["sampler"], r["m"], r["seed"]))


def _connect(scheduler: str) -> Any:
    try:
        from distributed import Client
    except ImportError:
        raise InputError("running on a Dask cluster needs dask.distributed: pip install 'dask[distributed]'",
                         source="scheduler") from None
    host, sep, port = scheduler.removeprefix("tcp://").rpartition(":")
    try:
        if scheduler.startswith("tcp://") and sep and port.isdigit():
            # Dask retries a refused connection until its timeout; a plain TCP connect says so at once.
            socket.create_connection((host.strip("[]"), int(port)), timeout=10).close()
        return Client(scheduler, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}",
                         source="scheduler") from None


def _run(tasks: list[SweepTask], pool: Executor | None, client: Any, bar: _Progress) -> list[dict]:
    out = []
    try:
        if client is not None:
            from distributed import as_completed as dask_completed

            for future in dask_completed(client.map(run_task, tasks, pure=False)):
                out.append(future.result())
                bar.update()
        elif pool is not None:
            for future in as_completed([pool.submit(run_task, task) for task in tasks]):
                out.append(future.result())
                bar.update()
        else:
            for task in tasks:
                out.append(run_task(task))
                bar.update()
    finally:
        bar.close()
    return out


# ------------------------------------------------------------------------------------------------------
# Outputs
# ------------------------------------------------------------------------------------------------------


def _write_csv(path: Path, rows: Sequence[dict]) -> None:
    fields = list(rows[0]) if rows else []
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


@dataclass(frozen=True)
class SuccessCurves:
    """The success rates of a sweep against m, per scenario and sampler: what ``samples_vs_success.png``
    shows. A result that draws itself (:meth:`plot`), as plans and policies do.

    Attributes
    ----------
    summary
        Rows of :func:`summarize`.
    scenarios
        The scenarios to draw, one panel each, in this order.
    samplers
        The samplers to draw, one line each.
    """

    summary: tuple[dict, ...]
    scenarios: tuple[str, ...]
    samplers: tuple[str, ...] = tuple(COMPARED)

    def plot(self, path: str | os.PathLike | None = None) -> Any:
        """Draw the curves (:func:`ltlplan.viz.sweep.plot_success`); save them to ``path`` when given.

        Returns
        -------
        matplotlib.figure.Figure
            A figure made without pyplot, so drawing it neither selects nor changes a matplotlib backend.
        """
        from ltlplan.viz.sweep import plot_success

        return plot_success(self.summary, self.scenarios, path, self.samplers)


def write_outputs(rows: Sequence[dict], out: str | os.PathLike, scenarios: Sequence[str], grid: Sequence[int],
                  config: dict, samplers: Sequence[str] = COMPARED, plot: bool = True) -> dict:
    """Write ``runs.csv``, ``summary.csv``, ``summary.json``, ``m90.md`` and ``samples_vs_success.png``.

    Returns
    -------
    dict
        The JSON document: ``config``, ``summary`` (the rows of summary.csv), ``m90`` (the 90 % table as
        data) and ``m90_markdown``.

    Examples
    --------
    >>> import tempfile
    >>> rows = sweep(["fig1"], [150], [0])
    >>> with tempfile.TemporaryDirectory() as out:
    ...     document = write_outputs(rows, out, ["fig1"], [150], {"seeds": 1}, plot=False)
    ...     names = sorted(p.name for p in Path(out).iterdir())
    >>> names, document["summary"][0]["rate"]
    (['m90.md', 'runs.csv', 'summary.csv', 'summary.json'], 1.0)
    """
    out = Path(out)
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
        SuccessCurves(tuple(summary), tuple(scenarios), tuple(samplers)).plot(out / "samples_vs_success.png")
    return document


def sweep_config(cases: Sequence[SweepCase | str], grid: Sequence[int], seeds: Sequence[int],
                 samplers: Sequence[str], **extra: Any) -> dict:
    """The ``config`` entry of ``summary.json``: the cases (scenario, formula, radius), grid, seeds and
    samplers, and whatever ``extra`` adds.

    Examples
    --------
    >>> config = sweep_config(["maze"], [200, 100], range(5), ["guided"], workers=2)
    >>> config["scenarios"]["maze"]["scenario"], config["grid"], config["seeds"], config["workers"]
    ('ltlplan/experiments/data/maze.yaml', [100, 200], 5, 2)
    """
    resolved = [_as_case(c) for c in cases]
    described = {}
    for c in resolved:
        entry = asdict(c)
        if Path(c.scenario).parent == DATA:  # a file shipped with ltlplan: no machine path in the outputs
            entry["scenario"] = f"ltlplan/experiments/data/{Path(c.scenario).name}"
        described[c.name] = entry
    return {"scenarios": described, "grid": sorted(set(grid)),
            "seeds": len(seeds), "first_seed": min(seeds) if seeds else None, "samplers": list(samplers),
            **extra}


__all__ = ["DEFAULT_GRID", "RUN_COLUMNS", "SCENARIOS", "SuccessCurves", "SweepCase", "SweepTask",
           "check_cases", "m90_table", "m_at_rate", "markdown_table", "run_task", "summarize", "sweep",
           "sweep_config", "write_outputs"]
