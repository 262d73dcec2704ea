"""Benchmark: where the reachability solver's time goes, stage by stage ([spec §6]; docs/mdp.md §5).

Solves the reach-avoid benchmark map of ``mdp.py`` (``!obstacle U goal1``, noise 0.8 / 0.1) ``--rounds``
times and prints, per stage of ``ReachabilityResult.seconds``, the *minimum* over the rounds: on a shared,
loaded machine the minimum is the least noisy estimate of what a stage costs. It also prints a digest of
the result (bounds, choices, Q^no, Q^yes), so that a change meant to be a pure speed-up can be checked to
give bit-identical results. Run::

    python benchmarks/mdp_stages.py [--n 1000] [--rounds 5] [--seed 0]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from mdp import benchmark_grid  # noqa: E402

from ltlplan.mdp.reachability import ReachabilityResult, max_reachability  # noqa: E402


def digest(result: ReachabilityResult) -> str:
    """SHA-1 of everything the solver returns that a speed-up must not change."""
    parts = [result.lower, result.upper, result.choice.astype(float), result.prob0.astype(float),
             result.prob1.astype(float)]
    if result.policy_lower is not None:
        parts.append(result.policy_lower)
    return hashlib.sha1(np.concatenate(parts).tobytes()).hexdigest()


def stages(n: int, rounds: int, seed: int = 0) -> tuple[dict[str, float], str]:
    """Return (minimum seconds per stage over ``rounds`` solves, result digest)."""
    mdp = benchmark_grid(n, seed)
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")
    best: dict[str, float] = {}
    result = None
    for _ in range(rounds):
        result = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid, epsilon=1e-6)
        for stage, seconds in result.seconds.items():
            best[stage] = min(best.get(stage, float("inf")), seconds)
    assert result is not None
    return best, digest(result)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    best, sha = stages(args.n, args.rounds, args.seed)
    print(json.dumps({k: round(v, 3) for k, v in best.items()}))
    print(f"digest {sha}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
