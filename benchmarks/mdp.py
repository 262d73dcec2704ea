"""Benchmark: grid MDP construction and sound maximum reachability against Storm ([PPFM §5]; [spec §6]).

For each grid size n (default 100, 300, 1000) a random map is generated directly as cell labels: about 15 %
obstacle cells at random plus four obstacle boxes, the goal in the corner opposite to the start cell (0, 0).
The objective is the report's ``!obstacle U goal1`` with the report's noise (0.8 intended, 0.1 to each side).

Reported per size: seconds to build the MDP from labels, to build it from geometry with ``grid_mdp`` (the
built-in fig3 map at cell side 1/n, through shapely), the solver's stages, Storm's model-checking seconds
on the same matrix (its default, unsound value iteration, and its sound mode), the largest difference of
the values, and the ratio of our solving time to Storm's. Then the full-LTL rows of ``mdp_ltl.py`` (the
surveillance task ``G !obstacle & G F goal1 & G F goal2`` on a 300 × 300 grid, against Storm's LTL model
checking). Run::

    python benchmarks/mdp.py [--sizes 100 300 1000] [--ltl-sizes 300] [--seed 0] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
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


def storm_model(mdp: GridMDP, labels: dict[str, np.ndarray]):
    """Build Storm's sparse MDP from our CSR matrix (row groups of 4), one state label per mask."""
    from stormpy.datastructures import BitVector, SparseMatrixBuilder
    from stormpy.models import SparseMdp, SparseModelComponents, StateLabeling

    P = mdp.transitions
    R, S = P.shape
    builder = SparseMatrixBuilder[float](rows=R, columns=S, entries=P.nnz, force_dimensions=True,
                                         has_custom_row_grouping=True, row_groups=S)
    rows = np.repeat(np.arange(R), np.diff(P.indptr))
    builder.add_next_values(rows.tolist(), P.indices.tolist(), P.data.tolist(), mdp.row_start[:-1].tolist())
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 300, 1000],
                        help="grid sizes of the reach-avoid rows (none to skip)")
    parser.add_argument("--ltl-sizes", type=int, nargs="*", default=[300],
                        help="grid sizes of the full-LTL rows (none to skip)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-storm", action="store_true")
    parser.add_argument("--json", metavar="OUT.json")
    args = parser.parse_args(argv)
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
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"reach_avoid": rows, "ltl": ltl_rows}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
