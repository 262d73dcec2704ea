"""The loops of the ``_kernels`` modules give the same results run as Python and compiled (ltlplan._jit).

Each test runs a public function twice on the same input: once with every kernel forced to its Python
variant (``SMALL`` huge), once forced to its compiled variant (``SMALL`` 0), and compares the results bit
for bit. The last test checks what the Python variants are for: a small plan does not load numba.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from ltlplan import _jit
from ltlplan.automata import buchi_automaton
from ltlplan.mdp.grid import grid_mdp_from_labels
from ltlplan.mdp.policy import synthesize
from ltlplan.mdp.reachability import max_reachability
from ltlplan.motion.base import euclidean_pairs
from ltlplan.planning.product import build_product
from ltlplan.planning.search import cheapest_lasso
from ltlplan.ragged import sorted_rows
from ltlplan.roadmap.prm import build_roadmap
from ltlplan.world import builtins

MODES = {"python": 10**18, "compiled": 0}


def both_ways(monkeypatch: pytest.MonkeyPatch, run):
    """``run()`` with every kernel as Python, then compiled: the two results."""
    out = {}
    for mode, small in MODES.items():
        with monkeypatch.context() as m:
            m.setattr(_jit, "SMALL", small)
            m.setattr(_jit, "COMPILED_ONCE_LOADED", False)
            m.setattr(_jit, "PYTHON_BUDGET", float("inf"))
            out[mode] = run()
    return out["python"], out["compiled"]


def test_a_kernel_runs_as_python_on_small_arguments_and_compiled_on_large_ones(monkeypatch):
    monkeypatch.setattr(_jit, "COMPILED_ONCE_LOADED", False)
    monkeypatch.setattr(_jit, "_python_seconds", [0.0])
    k = _jit.Kernel(lambda x: x)
    assert k.small((np.zeros(_jit.SMALL),)) and not k.small((np.zeros(_jit.SMALL + 1),))
    calls = []
    monkeypatch.setattr(_jit.Kernel, "python", property(lambda self: lambda *a: calls.append("py")))
    monkeypatch.setattr(_jit.Kernel, "compiled", property(lambda self: lambda *a: calls.append("nb")))
    k(np.zeros(3))
    k(np.zeros(_jit.SMALL + 1))
    k.run(_jit.SMALL + 1, np.zeros(3))  # the caller's bound on the steps decides, not the sizes
    assert calls == ["py", "nb", "nb"]
    monkeypatch.setattr(_jit, "COMPILED_ONCE_LOADED", True)
    monkeypatch.setitem(sys.modules, "numba", sys.modules.get("numba", object()))
    k(np.zeros(3))  # numba loaded: compiled whatever the size
    assert calls[-1] == "nb"
    monkeypatch.setattr(_jit, "COMPILED_ONCE_LOADED", False)
    monkeypatch.setattr(_jit, "_python_seconds", [_jit.PYTHON_BUDGET])
    k(np.zeros(3))  # the process has spent its Python budget: compiled from now on
    assert calls[-1] == "nb"


@pytest.mark.parametrize("dim", [2, 3])
def test_neighbour_pairs_are_the_same_both_ways(monkeypatch, dim):
    points = np.random.default_rng(dim).random((700, dim))
    py, nb = both_ways(monkeypatch, lambda: euclidean_pairs(points, 100, 0.12))
    for a, b in zip(py, nb, strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)


def test_sorted_rows_are_the_same_both_ways(monkeypatch):
    rng = np.random.default_rng(1)
    tails, heads = rng.integers(0, 300, 5000), rng.integers(0, 300, 5000)
    values = rng.random(5000)
    py, nb = both_ways(monkeypatch, lambda: sorted_rows(300, tails, heads, values, both_directions=True))
    for a, b in zip(py, nb, strict=True):
        assert np.array_equal(a, b)


def test_roadmap_product_and_lasso_are_the_same_both_ways(monkeypatch):
    region_map = builtins.load("fig1")
    automaton = buchi_automaton("G(!obstacle & F goal1 & F goal2 & F goal3)")

    def run():
        ts = build_roadmap(region_map, 400, 0.15, seed=3)
        product = build_product(ts, automaton)
        return ts, product, cheapest_lasso(product)

    (ts_py, prod_py, lasso_py), (ts_nb, prod_nb, lasso_nb) = both_ways(monkeypatch, run)
    assert np.array_equal(ts_py.edges, ts_nb.edges) and np.array_equal(ts_py.points, ts_nb.points)
    for name in ("indptr", "indices", "data"):
        assert np.array_equal(getattr(prod_py.graph, name), getattr(prod_nb.graph, name))
    assert np.array_equal(prod_py.states, prod_nb.states)
    assert lasso_py.found and lasso_py.cost == lasso_nb.cost
    assert np.array_equal(lasso_py.prefix, lasso_nb.prefix) and np.array_equal(lasso_py.cycle, lasso_nb.cycle)


def test_reachability_and_ltl_values_are_the_same_both_ways(monkeypatch):
    rng = np.random.default_rng(7)
    labels = (rng.random((30, 30)) < 0.2).astype(np.int64)
    labels[25:28, 25:28] = 2
    labels[3:5, 20:24] = 3
    labels[0, 0] = 0
    sets = [frozenset({"free"}), frozenset({"obstacle"}), frozenset({"goal1"}), frozenset({"goal2"})]
    mdp = grid_mdp_from_labels(labels, sets, (0, 0), p_intended=0.8, p_side=0.1)
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")

    py, nb = both_ways(monkeypatch,
                       lambda: max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid))
    for name in ("lower", "upper", "choice", "prob0", "prob1"):
        assert np.array_equal(getattr(py, name), getattr(nb, name)), name
    py, nb = both_ways(monkeypatch, lambda: synthesize(mdp, "G F goal1 & G F goal2"))
    assert py.stats["accepting_components"] > 0
    assert np.array_equal(py.values, nb.values, equal_nan=True) and np.array_equal(py.actions, nb.actions)


def test_a_small_plan_and_a_small_mdp_do_not_load_numba():
    code = (
        "import sys\n"
        "import ltlplan as lp\n"
        "p = lp.plan('fig1', 'G(!obstacle & F goal1 & F goal2 & F goal3)', samples=300, seed=0)\n"
        "assert p.found and p.verify()\n"
        "lp.synthesize(lp.grid_mdp(lp.load_scenario('fig3'), 0.1), '!obstacle U goal1')\n"
        "print('numba' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_json_numbers_are_the_same_both_ways(monkeypatch):
    from ltlplan.mdp.jsonout import _number_rows

    rng = np.random.default_rng(0)
    values = np.concatenate([rng.random(2000), rng.random(300) ** 30,
                             [0.0, 1.0, 1e-11, 0.5, 0.1, 1 - 1e-15, np.nan]])
    values = values[: len(values) // 7 * 7].reshape(-1, 7)
    py, nb = both_ways(monkeypatch, lambda: "".join(_number_rows(values, "  ")))
    assert py == nb


def test_a_loop_over_a_grid_given_by_its_shape_runs_compiled_when_the_grid_is_large(monkeypatch):
    """fill_transitions reads the grid's shape as two numbers, not arrays: the caller's bound on its
    steps, not its arguments' sizes, must send a large grid to the compiled variant."""
    from ltlplan.mdp import _grid_kernels
    from ltlplan.mdp.grid import grid_transitions

    monkeypatch.setattr(_jit, "COMPILED_ONCE_LOADED", False)
    monkeypatch.setattr(_jit, "_python_seconds", [0.0])
    kernel = _grid_kernels.fill_transitions
    ran = []
    monkeypatch.setattr(kernel, "_python", lambda *args: ran.append("python") or kernel.compiled(*args))
    small = grid_transitions((20, 20))
    assert ran == ["python", "python"]
    big = grid_transitions((300, 300))
    assert ran == ["python", "python"] and big.shape == (4 * 90_000, 90_000) and small.nnz > 0
