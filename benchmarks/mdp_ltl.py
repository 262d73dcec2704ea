"""Benchmark: full LTL on the grid MDP (product, accepting end components, solve) against Storm ([PPFM §5.2]).

The map is n × n cells (default 300) given directly as labels: about 15 % obstacle cells drawn at random,
a 3-cell wide obstacle-free band along the border (so that the goals can be shuttled between without risk
and the values are not all 0), goal1 and goal2 as 3 × 3 blocks in opposite corners, the start in the
middle. The formula is the surveillance task ``G !obstacle & G F goal1 & G F goal2`` with the report's noise
(0.8 intended, 0.1 to each side).

Reported: our seconds per stage (automaton + product, accepting end components, sound reachability solve)
and in total; Storm's LTL model-checking seconds on the same explicit MDP in the same run, with its default
environment and with its sound one (Storm translates the formula, builds its own product and solves it;
building Storm's model is timed apart); the largest difference of the values over all cells; the ratios
ours / Storm. ``benchmarks/mdp.py`` runs these rows after its reach-avoid table; for them alone::

    python benchmarks/mdp.py --sizes --ltl-sizes 300 [--seed 0] [--no-storm] [--json OUT.json]
"""

from __future__ import annotations

import time

import numpy as np
from mdp import storm_model  # the sibling benchmark: benchmarks/ is on sys.path when run from there

from ltlplan.automata import parity_automaton
from ltlplan.mdp.grid import GridMDP, grid_mdp_from_labels
from ltlplan.mdp.product import product_mdp, solve_product, universal_memory

FORMULA = "G !obstacle & G F goal1 & G F goal2"
STORM_PROPERTY = 'Pmax=? [ (G !"obstacle") & (G F "goal1") & (G F "goal2") ]'
LABEL_SETS = [frozenset({"free"}), frozenset({"obstacle"}), frozenset({"goal1"}), frozenset({"goal2"})]


def benchmark_grid(n: int = 300, seed: int = 0, density: float = 0.15, band: int = 3) -> GridMDP:
    """Return the n × n benchmark map as a grid MDP built from labels (module docstring)."""
    rng = np.random.default_rng(seed)
    labels = np.zeros((n, n), dtype=np.int64)
    interior = (n - 2 * band) ** 2 / n**2
    labels[rng.random((n, n)) < density / max(interior, 1e-12)] = 1
    labels[:band, :] = labels[-band:, :] = labels[:, :band] = labels[:, -band:] = 0
    labels[:3, :3] = 2
    labels[-3:, -3:] = 3
    labels[n // 2, n // 2] = 0
    return grid_mdp_from_labels(labels, LABEL_SETS, (n // 2, n // 2), cell_size=(1.0 / n, 1.0 / n))


def storm_check(model, sound: bool) -> tuple[np.ndarray, float]:
    """Storm's LTL model checking from every state; no scheduler (Storm's LTL schedulers can crash)."""
    import stormpy

    prop = stormpy.parse_properties(STORM_PROPERTY)[0]
    env = stormpy.environments.sound() if sound else stormpy.Environment()
    if sound:
        env.solver().min_max().precision = stormpy.Rational(1e-6)
    t0 = time.perf_counter()
    result = stormpy.model_checking(model, prop, only_initial_states=False, environment=env)
    return np.asarray(result.get_value_vector(), dtype=float), time.perf_counter() - t0


def run(n: int, seed: int, with_storm: bool = True, epsilon: float = 1e-6) -> dict:
    mdp = benchmark_grid(n, seed)
    t0 = time.perf_counter()
    automaton = parity_automaton(FORMULA, mdp.propositions)
    successors = automaton.successors_for(mdp.label_sets)
    product = product_mdp(mdp, automaton)
    product_s = time.perf_counter() - t0
    universal = universal_memory(successors, automaton.priority)
    solution = solve_product(product, universal=universal, epsilon=epsilon, seconds={"product": product_s})
    total = time.perf_counter() - t0
    values = solution.values[product.start]
    row = {
        "n": n, "states": mdp.num_states, "automaton_states": automaton.num_states,
        "product_states": product.num_states, "product_transitions": int(product.transitions.nnz),
        "accepting_states": int(solution.accepting.target.sum()),
        "obstacle_fraction": float(mdp.has_label("obstacle").mean()),
        "product_s": product_s, "mec_s": solution.seconds["mec"], "solve_s": solution.seconds["solve"],
        "ours_total_s": total, "epsilon": solution.epsilon,
        "value_q0": float(values[mdp.initial]),
        "cells_with_value_in_(0,1)": int(((values > 0) & (values < 1)).sum()),
    }
    if with_storm:
        t0 = time.perf_counter()
        model = storm_model(mdp, {name: mdp.has_label(name) for name in ("obstacle", "goal1", "goal2")})
        row["storm_build_s"] = time.perf_counter() - t0
        storm_values, row["storm_check_s"] = storm_check(model, sound=False)
        sound_values, row["storm_sound_check_s"] = storm_check(model, sound=True)
        row["max_diff_storm"] = float(np.max(np.abs(storm_values - values)))
        row["max_diff_storm_sound"] = float(np.max(np.abs(sound_values - values)))
        row["ratio"] = total / row["storm_check_s"]
        row["ratio_sound"] = total / row["storm_sound_check_s"]
    return row


def markdown(rows: list[dict]) -> str:
    nan = float("nan")
    head = ("| n | product states | product transitions | product s | MEC s | solve s | ours total s "
            "| Storm s | Storm sound s | ours / Storm | ours / Storm sound | max diff | ε | value at q0 |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['product_states']} | {r['product_transitions']} | {r['product_s']:.2f} "
            f"| {r['mec_s']:.2f} | {r['solve_s']:.2f} | {r['ours_total_s']:.2f} "
            f"| {r.get('storm_check_s', nan):.2f} | {r.get('storm_sound_check_s', nan):.2f} "
            f"| {r.get('ratio', nan):.2f} | {r.get('ratio_sound', nan):.2f} "
            f"| {r.get('max_diff_storm', nan):.1e} | {r['epsilon']:.1e} | {r['value_q0']:.6f} |")
    return "\n".join(lines)
