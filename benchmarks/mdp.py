"""Benchmark: grid MDP construction and sound maximum reachability against Storm ([PPFM §5]; [spec §6]).

For each grid size n (default 100, 300, 1000) a random map is generated directly as cell labels: about 15 %
obstacle cells at random plus four obstacle boxes, the goal in the corner opposite to the start cell (0, 0).
The objective is the report's ``!obstacle U goal1`` with the report's noise (0.8 intended, 0.1 to each side).

Reported per size: seconds to build the MDP from labels, to build it from geometry with ``grid_mdp`` (the
built-in fig3 map at cell side 1/n, through shapely), the solver's stages, Storm's model-checking seconds
on the same matrix (its default, unsound value iteration, and its sound mode), the largest difference of
the values, and the ratio of our solving time to Storm's. Then the full-LTL rows of ``mdp_ltl.py`` (the
surveillance task ``G !obstacle & G F goal1 & G F goal2`` on a 300 × 300 grid, against Storm's LTL model
checking), and Nav2's depot map at 0.25 m cells (padded to whole cells), stage by stage. Run::

    python benchmarks/mdp.py [--sizes 100 300 1000] [--ltl-sizes 300] [--depot-cells 0.25] [--seed 0]
                             [--json OUT.json]
"""

from __future__ import annotations

import argparse
import gc
import json
import resource
import sys
import time
from pathlib import Path

import numpy as np

from ltlplan import scenarios
from ltlplan.mdp.grid import GridMDP, grid_mdp, grid_mdp_from_labels
from ltlplan.mdp.reachability import max_reachability

LABEL_SETS = [frozenset({"free"}), frozenset({"obstacle"}), frozenset({"goal1"})]


def benchmark_grid(n: int, seed: int = 0, density: float = 0.15, p_intended: float = 0.8,
                   p_side: float = 0.1) -> GridMDP:
    """Return the benchmark map of size n × n as a grid MDP built from labels (no geometry)."""
    rng = np.random.default_rng(seed)
    labels = np.zeros((n, n), dtype=np.int64)
    labels[rng.random((n, n)) < density] = 1
    for _ in range(4):
        w, h = rng.integers(max(1, n // 10), max(2, n // 4), size=2)
        x, y = rng.integers(0, n - w), rng.integers(0, n - h)
        labels[x:x + w, y:y + h] = 1
    g = max(1, n // 20)
    labels[n - g:, n - g:] = 2
    labels[:2, :2] = 0
    return grid_mdp_from_labels(labels, LABEL_SETS, (0, 0), cell_size=(1.0 / n, 1.0 / n),
                                p_intended=p_intended, p_side=p_side)


def storm_model(mdp: GridMDP, labels: dict[str, np.ndarray], chunk: int = 1 << 20):
    """Build Storm's sparse MDP from our CSR matrix (row groups of 4), one state label per mask.

    The entries go to Storm's builder ``chunk`` rows at a time, so the Python lists that carry them stay
    small (whole-matrix lists would take about 100 bytes per transition, more than either model).
    """
    from stormpy.datastructures import BitVector, SparseMatrixBuilder
    from stormpy.models import SparseMdp, SparseModelComponents, StateLabeling

    P = mdp.transitions
    R, S = P.shape
    builder = SparseMatrixBuilder[float](rows=R, columns=S, entries=P.nnz, force_dimensions=True,
                                         has_custom_row_grouping=True, row_groups=S)
    k = mdp.num_actions
    for lo in range(0, R, chunk):
        hi = min(R, lo + chunk)
        a, b = int(P.indptr[lo]), int(P.indptr[hi])
        rows = np.repeat(np.arange(lo, hi), np.diff(P.indptr[lo:hi + 1]))
        groups = np.arange(-(-lo // k) * k, hi, k)
        builder.add_next_values(rows.tolist(), P.indices[a:b].tolist(), P.data[a:b].tolist(), groups.tolist())
    labeling = StateLabeling(S)
    for name, mask in {**labels, "init": np.arange(S) == mdp.initial}.items():
        labeling.add_label(name)
        labeling.set_states(name, BitVector(S, np.flatnonzero(mask).tolist()))
    return SparseMdp(SparseModelComponents(transition_matrix=builder.build(), state_labeling=labeling))


def storm_check(model, sound: bool):
    import stormpy

    prop = stormpy.parse_properties('Pmax=? [ !"obstacle" U "goal" ]')[0]
    t0 = time.perf_counter()
    if sound:
        env = stormpy.environments.sound()
        env.solver().min_max().precision = stormpy.Rational(1e-6)
        result = stormpy.model_checking(model, prop, only_initial_states=False, environment=env)
    else:
        result = stormpy.model_checking(model, prop, only_initial_states=False)
    return np.array(result.get_value_vector()), time.perf_counter() - t0


def run(n: int, seed: int, with_storm: bool = True) -> dict:
    t0 = time.perf_counter()
    mdp = benchmark_grid(n, seed)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    geometric = grid_mdp(scenarios.fig3(), cell=1.0 / n)
    build_geometry = time.perf_counter() - t0
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")
    t0 = time.perf_counter()
    result = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, epsilon=1e-6)
    solve = time.perf_counter() - t0
    row = {
        "n": n, "states": mdp.num_states, "transitions": int(mdp.transitions.nnz),
        "maybe_states": int((~result.prob0 & ~result.prob1).sum()),
        "build_labels_s": build, "build_geometry_s": build_geometry,
        "geometry_cells": geometric.num_states,
        "precomputation_s": result.seconds.get("structure", 0) + result.seconds["prob0"]
        + result.seconds["prob1"],
        "solve_s": sum(result.seconds.get(k, 0.0) for k in ("mec", "solve", "certify")),
        "prob1_policy_s": result.seconds.get("prob1_policy", 0.0),
        "ours_total_s": solve, "epsilon": result.epsilon, "iterations": result.iterations,
        "value_q0": float(result.values[mdp.initial]),
    }
    if with_storm:
        t0 = time.perf_counter()
        model = storm_model(mdp, {"goal": target, "obstacle": avoid})
        row["storm_build_s"] = time.perf_counter() - t0
        values, row["storm_check_s"] = storm_check(model, sound=False)
        sound_values, row["storm_sound_check_s"] = storm_check(model, sound=True)
        row["max_diff_storm"] = float(np.max(np.abs(values - result.values)))
        row["max_diff_storm_sound"] = float(np.max(np.abs(sound_values - result.values)))
        row["ratio"] = solve / row["storm_check_s"]
        row["ratio_sound"] = solve / row["storm_sound_check_s"]
        # Storm's model checking computes no scheduler; without our Q^yes policy extraction:
        row["ratio_values_only"] = (solve - row["prob1_policy_s"]) / row["storm_check_s"]
    return row


def run_depot(cell: float, with_storm: bool = True) -> dict:
    """Nav2's depot map on a grid of ``cell`` metres (padded to whole cells, docs/mdp.md §1): each stage.

    The objective is ``!(obstacle | keepout) U dock_a`` from the scenario's start.
    """
    import warnings

    from ltlplan.errors import AbstractionWarning
    from ltlplan.world.scenario import load_scenario

    t0 = time.perf_counter()
    region_map = load_scenario("depot")
    load = time.perf_counter() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AbstractionWarning)    # keepout slivers thinner than a cell
        mdp = grid_mdp(region_map, cell=cell)
    target = mdp.has_label("dock_a")
    avoid = mdp.has_label("obstacle") | mdp.has_label("keepout")
    t0 = time.perf_counter()
    result = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, epsilon=1e-6)
    solve = time.perf_counter() - t0
    row = {"cell": cell, "shape": list(mdp.shape), "states": mdp.num_states,
           "transitions": int(mdp.transitions.nnz), "load_scenario_s": load,
           "labels_s": mdp.stats["seconds"]["labels"], "transitions_s": mdp.stats["seconds"]["transitions"],
           **{f"{k}_s": v for k, v in result.seconds.items()}, "solve_total_s": solve,
           "value_q0": float(result.values[mdp.initial]), "epsilon": result.epsilon}
    if with_storm:
        model = storm_model(mdp, {"goal": target, "obstacle": avoid})
        values, row["storm_check_s"] = storm_check(model, sound=False)
        sound_values, row["storm_sound_check_s"] = storm_check(model, sound=True)
        row["max_diff_storm_sound"] = float(np.max(np.abs(sound_values - result.values)))
    return row


def markdown(rows: list[dict]) -> str:
    head = ("| n | states | transitions | maybe | build (labels) s | build (geometry) s | precomp. s "
            "| solve s | Q^yes policy s | ours total s | Storm s | Storm sound s | ours / Storm "
            "| ours / Storm sound | values only / Storm | max diff | ε |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['states']} | {r['transitions']} | {r['maybe_states']} "
            f"| {r['build_labels_s']:.2f} "
            f"| {r['build_geometry_s']:.2f} | {r['precomputation_s']:.2f} | {r['solve_s']:.2f} "
            f"| {r['prob1_policy_s']:.2f} | {r['ours_total_s']:.2f} "
            f"| {r.get('storm_check_s', float('nan')):.2f} "
            f"| {r.get('storm_sound_check_s', float('nan')):.2f} | {r.get('ratio', float('nan')):.2f} "
            f"| {r.get('ratio_sound', float('nan')):.2f} | {r.get('ratio_values_only', float('nan')):.2f} "
            f"| {r.get('max_diff_storm', float('nan')):.1e} "
            f"| {r['epsilon']:.1e} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------------
# Fresh processes: timing and peak memory of each configuration alone


def _memory() -> dict[str, float]:
    """Resident and peak resident memory of this process now, in MB (Linux ``/proc/self/status``)."""
    out = {}
    with open("/proc/self/status") as fh:
        for line in fh:
            key, _, value = line.partition(":")
            if key in ("VmRSS", "VmHWM"):
                out[key] = int(value.split()[0]) / 1024
    return out


def _reset_peak() -> bool:
    """Reset the kernel's peak-RSS mark (``VmHWM``) to the current RSS; False where not allowed."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _ours_reach(n: int, seed: int) -> dict:
    mdp = benchmark_grid(n, seed)
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")
    gc.collect()
    model = _memory()["VmRSS"]
    reset = _reset_peak()
    t0 = time.perf_counter()
    result = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, epsilon=1e-6)
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "stages": result.seconds, "model_mb": model, "peak_reset": reset,
            "check_peak_mb": _memory()["VmHWM"], "epsilon": result.certified_epsilon,
            "values": result.values}


def _ours_ltl(n: int, seed: int) -> dict:
    import mdp_ltl

    from ltlplan.automata import parity_automaton
    from ltlplan.mdp.product import product_mdp, solve_product, universal_memory

    mdp = mdp_ltl.benchmark_grid(n, seed)
    gc.collect()
    model = _memory()["VmRSS"]
    reset = _reset_peak()
    t0 = time.perf_counter()
    automaton = parity_automaton(mdp_ltl.FORMULA, mdp.propositions)
    product = product_mdp(mdp, automaton)
    t1 = time.perf_counter()
    universal = universal_memory(automaton.successors_for(mdp.label_sets), automaton.priority)
    solution = solve_product(product, universal=universal, epsilon=1e-6)
    seconds = time.perf_counter() - t0
    stages = {"product": t1 - t0, **solution.seconds}
    return {"seconds": seconds, "stages": stages, "model_mb": model, "peak_reset": reset,
            "check_peak_mb": _memory()["VmHWM"], "epsilon": solution.epsilon,
            "values": solution.values[product.start]}


def _storm(task: str, n: int, seed: int, sound: bool) -> dict:
    import mdp_ltl

    if task == "reach":
        mdp = benchmark_grid(n, seed)
        labels = {"goal": mdp.has_label("goal1"), "obstacle": mdp.has_label("obstacle")}
        check = storm_check
    else:
        mdp = mdp_ltl.benchmark_grid(n, seed)
        labels = {name: mdp.has_label(name) for name in ("obstacle", "goal1", "goal2")}
        check = mdp_ltl.storm_check
    t0 = time.perf_counter()
    model = storm_model(mdp, labels)
    build = time.perf_counter() - t0
    del mdp, labels
    gc.collect()                      # our arrays are gone: what remains is Storm's model
    model_mb = _memory()["VmRSS"]
    reset = _reset_peak()
    values, seconds = check(model, sound=sound)
    return {"seconds": seconds, "build_s": build, "model_mb": model_mb, "peak_reset": reset,
            "check_peak_mb": _memory()["VmHWM"], "values": values}


def worker(config: str, task: str, n: int, seed: int, out: str) -> None:
    """One configuration in this (fresh) process; warms up on a tiny model first, so that one-time costs
    (loading Storm's library, importing numba and its compiled kernels) are timed apart, as ``warmup_s``."""
    t0 = time.perf_counter()
    if config == "ours":
        row = (_ours_reach if task == "reach" else _ours_ltl)(8, seed)
    else:
        row = _storm(task, 8, seed, sound=config == "storm-sound")
    warmup = time.perf_counter() - t0
    gc.collect()
    baseline = _memory()["VmRSS"]       # the interpreter and the libraries, before the model
    row = (_ours_reach if task == "reach" else _ours_ltl)(n, seed) if config == "ours" else \
        _storm(task, n, seed, sound=config == "storm-sound")
    row["warmup_s"] = warmup
    row["baseline_mb"] = baseline
    row["process_peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    np.save(out + ".npy", row.pop("values"))
    with open(out, "w") as fh:
        json.dump(row, fh)


CONFIGS = ("ours", "storm", "storm-sound")


def isolated(task: str, sizes: list[int], rounds: int, seed: int) -> list[dict]:
    """Each configuration in a fresh process, ``rounds`` times, interleaved; minima of the times and of
    the memory, and the largest value difference to ours."""
    import subprocess
    import tempfile

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            runs: dict[str, list[dict]] = {c: [] for c in CONFIGS}
            for r in range(rounds):
                for config in CONFIGS:
                    out = f"{tmp}/{task}-{n}-{config}-{r}.json"
                    subprocess.run([sys.executable, __file__, "--worker", config, task, str(n), str(seed),
                                    out], check=True)
                    with open(out) as fh:
                        runs[config].append(json.load(fh))
            ours = np.load(f"{tmp}/{task}-{n}-ours-0.json.npy")
            row: dict = {"task": task, "n": n, "rounds": rounds}
            for config, results in runs.items():
                for key in ("seconds", "baseline_mb", "model_mb", "check_peak_mb", "process_peak_mb",
                            "warmup_s"):
                    row[f"{config}_{key}"] = min(x[key] for x in results)
                if config != "ours":
                    values = np.load(f"{tmp}/{task}-{n}-{config}-0.json.npy")
                    row[f"{config}_max_diff"] = float(np.max(np.abs(values - ours)))
            stage_names = runs["ours"][0]["stages"]
            row["ours_stages"] = {k: min(x["stages"][k] for x in runs["ours"]) for k in stage_names}
            row["ours_epsilon"] = max(x["epsilon"] for x in runs["ours"])
            row["peak_reset"] = all(x["peak_reset"] for rs in runs.values() for x in rs)
            row["ratio"] = row["ours_seconds"] / row["storm_seconds"]
            row["ratio_sound"] = row["ours_seconds"] / row["storm-sound_seconds"]
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)
    return rows


def isolated_markdown(rows: list[dict]) -> str:
    head = ("| task | n | ours s (stages) | Storm s | Storm sound s | ours / Storm | ours / Storm sound "
            "| peak MB in the check: ours / Storm / sound | same above the libraries "
            "| model MB: ours / Storm | max diff (default, sound) | ours ε |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        def above(config: str, r: dict = r) -> str:
            return f"{r[config + '_check_peak_mb'] - r[config + '_baseline_mb']:.0f}"

        stages = ", ".join(f"{k} {v:.3f}" for k, v in r["ours_stages"].items() if k != "total")
        lines.append(
            f"| {r['task']} | {r['n']} | {r['ours_seconds']:.3f} ({stages}) | {r['storm_seconds']:.3f} "
            f"| {r['storm-sound_seconds']:.3f} | {r['ratio']:.2f} | {r['ratio_sound']:.2f} "
            f"| {r['ours_check_peak_mb']:.0f} / {r['storm_check_peak_mb']:.0f} "
            f"/ {r['storm-sound_check_peak_mb']:.0f} "
            f"| {above('ours')} / {above('storm')} / {above('storm-sound')} "
            f"| {r['ours_model_mb'] - r['ours_baseline_mb']:.0f} "
            f"/ {r['storm_model_mb'] - r['storm_baseline_mb']:.0f} "
            f"| {r['storm_max_diff']:.1e}, {r['storm-sound_max_diff']:.1e} | {r['ours_epsilon']:.1e} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 300, 1000],
                        help="grid sizes of the reach-avoid rows (none to skip)")
    parser.add_argument("--ltl-sizes", type=int, nargs="*", default=[300],
                        help="grid sizes of the full-LTL rows (none to skip)")
    parser.add_argument("--depot-cells", type=float, nargs="*", default=[0.25],
                        help="cell sizes (metres) of the depot rows (none to skip)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-storm", action="store_true")
    parser.add_argument("--json", metavar="OUT.json")
    parser.add_argument("--isolated", type=int, metavar="ROUNDS", default=0,
                        help="run ours, Storm and Storm sound each in fresh processes ROUNDS times, "
                             "interleaved (times, peak memory); --sizes and --ltl-sizes pick the rows")
    parser.add_argument("--worker", nargs=5, metavar=("CONFIG", "TASK", "N", "SEED", "OUT"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        config, task, n, seed, out = args.worker
        worker(config, task, int(n), int(seed), out)
        return 0
    if args.isolated:
        rows = isolated("reach", args.sizes, args.isolated, args.seed)
        rows += isolated("ltl", args.ltl_sizes, args.isolated, args.seed)
        print(isolated_markdown(rows))
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(rows, fh, indent=2)
        return 0
    with_storm = not args.no_storm
    if with_storm:
        try:
            import stormpy  # noqa: F401
        except ImportError:
            print("stormpy is not installed: timing ltlplan alone", file=sys.stderr)
            with_storm = False
    rows = []
    for n in args.sizes:
        rows.append(run(n, args.seed, with_storm))
        print(f"n={n}: {json.dumps(rows[-1])}", file=sys.stderr)
    if rows:
        print(markdown(rows))
    ltl_rows = []
    if args.ltl_sizes:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import mdp_ltl

        for n in args.ltl_sizes:
            ltl_rows.append(mdp_ltl.run(n, args.seed, with_storm))
            print(f"ltl n={n}: {json.dumps(ltl_rows[-1])}", file=sys.stderr)
        print(f"\nFull LTL: `{mdp_ltl.FORMULA}`\n")
        print(mdp_ltl.markdown(ltl_rows))
    depot_rows = [run_depot(cell, with_storm) for cell in args.depot_cells]
    for r in depot_rows:
        print(f"\ndepot at cell {r['cell']:g}: {json.dumps(r)}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"reach_avoid": rows, "ltl": ltl_rows, "depot": depot_rows}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
