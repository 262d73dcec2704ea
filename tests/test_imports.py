"""Honest imports: what ``import ltlplan`` and the light commands load, and the names the package promises.

OMPL and Spot are large native libraries; ``import ltlplan``, ``ltlplan --help`` and ``ltlplan scenarios``
must not load them (each is imported only inside the module that owns it, and that module only when a
roadmap or an automaton is built). The checks run in fresh interpreters, because this test process has long
since imported both. Two independent witnesses are used: the interpreter's own ``sys.modules`` at exit, and
``python -X importtime``, which logs every module the interpreter imports, whoever asks for it.
"""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import ltlplan
from ltlplan._lazy import MOVED_MODULES, MOVED_NAMES

ROOT = Path(__file__).resolve().parents[1]
# The native engines (buddy is Spot's BDD library) and the packages that wrap them.
HEAVY = ("ompl", "spot", "buddy")


def _python(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, env=env,
                          timeout=120)


def _imported_top_level(importtime_log: str) -> set[str]:
    """Top-level package names in a ``-X importtime`` log (``import time: self | cumulative | name``)."""
    names = set()
    for line in importtime_log.splitlines():
        if line.startswith("import time:") and line.count("|") == 2:
            name = line.rsplit("|", 1)[1].strip()
            if name != "imported package":
                names.add(name.split(".")[0])
    return names


def test_import_ltlplan_loads_neither_ompl_nor_spot():
    result = _python("-c", "import ltlplan, sys; print('ompl' in sys.modules, 'spot' in sys.modules)")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False False"


# Runs the command line in-process and, at exit, prints which heavy packages are in sys.modules.
_RUN_CLI = """
import atexit, sys
atexit.register(lambda: print(sorted({m.split('.')[0] for m in sys.modules} & set(%r))))
from ltlplan.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("argv", [["--help"], ["scenarios"], ["plan", "--help"], ["mdp", "--help"]])
def test_light_commands_load_neither_ompl_nor_spot(argv):
    result = _python("-X", "importtime", "-c", _RUN_CLI % (HEAVY,), *argv)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1] == "[]", result.stdout[-2000:]
    imported = _imported_top_level(result.stderr)
    assert "ltlplan" in imported, "the importtime log is not being read (no ltlplan in it)"
    assert not imported & set(HEAVY), sorted(imported & set(HEAVY))


def test_the_installed_entry_point_loads_neither_ompl_nor_spot():
    script = shutil.which("ltlplan")
    if script is None:
        pytest.skip("the ltlplan console script is not on PATH")
    for argv in (["--help"], ["scenarios"]):
        result = _python("-X", "importtime", script, *argv)
        assert result.returncode == 0, result.stderr[-2000:]
        imported = _imported_top_level(result.stderr)
        assert "ltlplan" in imported
        assert not imported & set(HEAVY), (argv, sorted(imported & set(HEAVY)))


def test_the_importtime_witness_does_see_spot_when_it_is_loaded():
    """The check above can fail: building an automaton shows up in the same log."""
    result = _python("-X", "importtime", "-c", "from ltlplan.automata import buchi_automaton")
    assert result.returncode == 0, result.stderr[-2000:]
    assert {"spot", "ltlplan"} <= _imported_top_level(result.stderr)


# The public names of ltlplan 0.1's flat modules (read off their sources at the last 0.1 commit): code written
# against 0.1 must still find each of them, under the same module name, as the same object as its new home.
API_0_1 = {
    "automaton": ["BuchiAutomaton", "ParityAutomaton", "accepts_lasso", "buchi_automaton", "evaluate",
                  "formula_propositions", "parity_automaton", "parse_formula", "reach_avoid_parts",
                  "to_smv_formula"],
    "regions": ["Region", "RegionMap"],
    "scenario": ["PROPOSITION_PATTERN", "REGION_KEYS", "REQUIRED_TOP_KEYS", "TOP_KEYS", "load_scenario",
                 "parse_scenario_text", "proposition_problem", "region_map_from_dict", "region_map_to_dict"],
    "scenarios": ["available", "fig1", "fig3", "load"],
    "transys": ["TransitionSystem"],
    "sampling": ["AutomatonGuide", "COMPONENTS", "GuidanceShares", "GuidedSampler", "LatticeLead",
                 "ProductReach", "RegionGeometry", "SAMPLERS", "batch_schedule", "guided_roadmap",
                 "plan_until_found", "product_reachability"],
    "product": ["Lasso", "ProductGraph", "build_product", "cheapest_lasso", "product_arrays"],
    "results": ["Plan", "PlanCheck", "PlanVerificationError"],
    "planner": ["check_search_budget", "plan", "plan_from_lasso", "plan_on_transition_system"],
    "solvers": ["EndComponents", "ReachabilityResult", "max_reach_prob0", "max_reach_prob1",
                "max_reachability", "maximal_end_components"],
    "product_mdp": ["AcceptingEndComponents", "LTLSolution", "ProductMDP", "accepting_end_components",
                    "build_product", "finite_memory_document", "product_mdp", "solve_product",
                    "synthesize_ltl", "universal_memory"],
    "policy": ["Policy", "SimulationResult", "synthesize", "wilson_interval"],
    # 0.1 modules whose names are packages now: the package itself serves the old names, without a warning.
    "roadmap": ["BatchSampler", "RoadmapBuilder", "SAMPLERS", "Sampler", "build_roadmap"],
    "mdp": ["ACTIONS", "ACTION_DIRECTIONS", "GridMDP", "cell_labels", "grid_mdp", "grid_mdp_from_labels",
            "grid_transitions"],
    "cli": ["build_parser", "main"],
    "errors": ["InputError"],
}


def test_every_moved_module_is_a_0_1_module():
    assert {old.removeprefix("ltlplan.") for old in MOVED_MODULES} <= set(API_0_1)
    assert set(MOVED_NAMES) <= set(MOVED_MODULES)


@pytest.mark.parametrize(("old", "new"), sorted(MOVED_MODULES.items()))
def test_old_module_names_import_with_a_warning_and_give_the_same_objects(old, new):
    module = importlib.import_module(new)
    sys.modules.pop(old, None)  # another test may have imported the alias already: import it afresh
    with pytest.warns(DeprecationWarning, match=f"{old} moved to {new}"):
        alias = importlib.import_module(old)
    assert sys.modules[old] is alias
    assert module.__spec__ is not None and module.__spec__.name == new  # the module keeps its own spec
    if old in MOVED_NAMES:  # split: a module of its own whose names are looked up in their new homes
        for name, target in MOVED_NAMES[old].items():
            home, _, new_name = target.partition(":")
            assert getattr(alias, name) is getattr(importlib.import_module(home), new_name or name)
        with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
            alias.no_such_name  # noqa: B018
    else:
        assert alias is module
    public = [name for name in dir(module) if not name.startswith("_")]
    assert public
    for name in public:
        assert getattr(alias, name) is getattr(module, name)


@pytest.mark.parametrize("old", sorted(API_0_1))
def test_every_public_name_of_0_1_still_resolves(old):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        module = importlib.import_module(f"ltlplan.{old}")
    missing = [name for name in API_0_1[old] if not hasattr(module, name)]
    assert not missing, f"ltlplan.{old} lost its 0.1 names {missing}"


def test_old_module_names_work_with_from_imports_in_a_fresh_interpreter():
    lines = [f"import {old} as a, {new} as b; assert a is b, {old!r}" for old, new in MOVED_MODULES.items()
             if old not in MOVED_NAMES]
    lines += [f"from {old} import {name}" for old in MOVED_NAMES for name in MOVED_NAMES[old]]
    code = "import warnings; warnings.simplefilter('error', DeprecationWarning)\n" \
           "try:\n    import ltlplan.regions\nexcept DeprecationWarning as w:\n    print('warned:', w)\n" \
           "warnings.simplefilter('ignore')\n" + "\n".join(lines) + "\nprint('ok')"
    result = _python("-c", code)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "warned: ltlplan.regions moved to ltlplan.world.regions" in result.stdout
    assert result.stdout.strip().endswith("ok")


def test_every_name_in_all_resolves():
    assert len(set(ltlplan.__all__)) == len(ltlplan.__all__)
    for name in ltlplan.__all__:
        assert getattr(ltlplan, name) is not None, name
    assert set(ltlplan.__all__) <= set(dir(ltlplan))
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        ltlplan.no_such_name  # noqa: B018


SUBPACKAGES = sorted(p.name for p in (ROOT / "ltlplan").iterdir()
                     if (p / "__init__.py").is_file() and p.name != "__pycache__")


@pytest.mark.parametrize("name", SUBPACKAGES)
def test_every_lazy_export_of_a_subpackage_resolves(name):
    package = importlib.import_module(f"ltlplan.{name}")
    assert (package.__doc__ or "").strip(), f"ltlplan.{name} has no docstring"
    # Recorded, not raised: an error raised from inside a native module's import (SWIG's own deprecation
    # warnings while Spot loads) crashes the interpreter.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for export in dir(package):
            if not export.startswith("_"):
                assert getattr(package, export) is not None, f"ltlplan.{name}.{export}"
    moved = [str(w.message) for w in caught if "will be removed in ltlplan" in str(w.message)]
    assert not moved, f"ltlplan.{name} exports through an old module name: {moved}"
