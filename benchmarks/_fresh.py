"""Shared plumbing of the benchmark scripts: a measurement in a fresh process, and writing the rows.

A configuration runs in its own interpreter so that its peak resident memory (``ru_maxrss``) is its own;
the child prints one JSON object as its last line of output.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

#: One roadmap plan (scenario, m, seed, formula from argv; r for about 17 neighbours per vertex) timed stage
#: by stage in the child process, as one JSON line: the pipeline of ``scale.py`` and ``map_family.py``.
PLAN_CHILD = r"""
import json, math, resource, sys, time
from ltlplan.world.scenario import load_scenario
from ltlplan.automata import buchi_automaton
from ltlplan.planning.product import build_product
from ltlplan.planning.search import cheapest_lasso
from ltlplan.roadmap.prm import build_roadmap
scenario, m, seed, formula = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
t_load = time.perf_counter()
region_map = load_scenario(scenario)
area = math.prod(float(hi - lo) for lo, hi in region_map.bounds)
radius = math.sqrt(17.0 * area / (math.pi * m))
t0 = time.perf_counter()
ts = build_roadmap(region_map, m, radius, seed=seed)
t1 = time.perf_counter()
automaton = buchi_automaton(formula, ts.propositions)
t2 = time.perf_counter()
product = build_product(ts, automaton)
t3 = time.perf_counter()
lasso = cheapest_lasso(product)
t4 = time.perf_counter()
print(json.dumps({"edges": int(len(ts.edges)), "product_states": product.num_states,
                  "product_edges": product.num_edges, "load": t0 - t_load, "roadmap": t1 - t0,
                  "automaton": t2 - t1, "product": t3 - t2, "search": t4 - t3, "total": t4 - t_load,
                  "cost": float(lasso.cost), "optimal": bool(lasso.optimal), "found": bool(lasso.found),
                  "evaluated": lasso.stats["evaluated"], "group_bounds": lasso.stats["group_bounds"],
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def run_child(child: str, args: list[str], code: str | None = None) -> dict:
    """Run the Python source ``child`` with ``args`` in a fresh interpreter and return its last JSON line.

    With ``code`` (a checkout of another version of ltlplan) that version is imported instead.
    """
    env = dict(os.environ)
    if code:
        env["PYTHONPATH"] = code + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", child, *args], capture_output=True, text=True, env=env,
                         cwd=code or None, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def emit(title: str, table: str, rows: list[dict] | dict, json_path: str | None) -> None:
    """Print the title and the markdown table; also write ``rows`` (a list of rows, or a mapping of such
    lists) as JSON when a path is given."""
    print(f"{title}\n")
    print(table)
    if json_path:
        with open(json_path, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
