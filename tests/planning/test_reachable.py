"""``sampler="reachable"`` in the planner ([spec §3, §8]): plans verify, the restriction loses no plan of a
uniform roadmap, and formulas that may touch the obstacle are refused.

Oracles: the plan's own re-check (``Plan.verify``, with the pixel re-check on a map); a uniform roadmap
replanned on the subgraph of its vertices in the reachable free set (the argument of
ltlplan/roadmap/reachable.py, checked on its consequence: the same cheapest cost).
"""

from __future__ import annotations

import numpy as np
import pytest

from ltlplan.errors import InputError
from ltlplan.planning.planner import plan, plan_on_transition_system, reachable_sampler_for
from ltlplan.roadmap.prm import build_roadmap
from ltlplan.roadmap.reachable import reachable_cells
from ltlplan.roadmap.transys import TransitionSystem
from tests.roadmap.test_reachable import load_pocket

ZONES = {"regions": [{"name": "A", "labels": ["goal1"], "box": [[0.5, 1.0], [2.5, 3.0]]},
                     {"name": "B", "labels": ["goal2"], "box": [[2.0, 2.5], [0.5, 1.0]]},
                     {"name": "T", "labels": ["treasure"], "box": [[4.25, 4.75], [2.0, 2.5]]}]}
FORMULA = "G(!obstacle & F goal1 & F goal2)"


@pytest.fixture
def pocket(tmp_path):
    return load_pocket(tmp_path, radius=0.2, extra=ZONES)


def test_plans_with_the_reachable_sampler_verify(pocket):
    result = plan(pocket, FORMULA, samples=150, radius=1.0, seed=2, sampler="reachable")
    assert result.found and result.verify().ok
    stats = result.transition_system.stats
    assert stats["sampler"] == "reachable" and result.sampler == "reachable"
    assert 0.0 < stats["reachable_fraction"] < 0.5
    cells = reachable_cells(pocket)
    assert cells.contains(result.transition_system.points[1:]).all()
    finite = plan(pocket, "G !obstacle & F(goal1 & F goal2)", samples=150, radius=1.0, seed=2,
                  sampler="reachable", finite=True)
    assert finite.found and finite.verify().ok


def test_anytime_mode_with_the_reachable_sampler(pocket):
    result = plan(pocket, FORMULA, radius=1.0, seed=4, sampler="reachable", until_found=True,
                  max_samples=2000)
    info = result.transition_system.stats["until_found"]
    assert result.found and result.verify().ok and info["stopped"] == "found"
    assert result.transition_system.stats["sampler"] == "reachable"


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_samples_outside_the_reachable_set_never_change_the_plan(pocket, seed):
    ts = build_roadmap(pocket, 500, 1.0, seed=seed)
    full = plan_on_transition_system(ts, FORMULA)
    keep = np.concatenate([[True], reachable_cells(pocket).contains(ts.points[1:])])
    assert 0 < keep.sum() < len(keep)               # the test means something: some samples are wasted
    index = np.full(len(keep), -1)
    index[keep] = np.arange(keep.sum())
    edges = ts.edges[keep[ts.edges].all(axis=1)]
    labels = [ts.labels[k] for k in np.flatnonzero(keep)]
    sub = TransitionSystem.from_arrays(ts.points[keep], index[edges], labels, ts.propositions)
    restricted = plan_on_transition_system(sub, FORMULA)
    assert full.found and restricted.found
    assert restricted.cost == pytest.approx(full.cost, rel=1e-12)
    assert keep[np.concatenate([full.prefix_states, full.cycle_states])].all()


def test_an_unreachable_goal_stays_unreachable(pocket):
    result = plan(pocket, "G !obstacle & F treasure", samples=200, radius=1.0, seed=0, sampler="reachable")
    assert not result.found


@pytest.mark.parametrize("formula", ["F goal1", "!obstacle U goal1", "G F goal1 & F G !obstacle",
                                     "G(goal1 -> !obstacle)"])
def test_formulas_that_may_touch_the_obstacle_are_refused(pocket, formula):
    with pytest.raises(InputError, match=r"^sampler: 'reachable' .* implies G !obstacle; .* lets a plan"):
        plan(pocket, formula, samples=10, radius=1.0, sampler="reachable")
    with pytest.raises(InputError, match=r"^sampler: 'reachable'"):
        plan(pocket, formula, radius=1.0, sampler="reachable", until_found=True, max_samples=100)


def test_the_implication_is_read_on_finite_traces_with_finite(pocket):
    # !X(goal1 | !goal1) never holds on an infinite word, so the formula implies G !obstacle there; on a
    # finite trace it holds at the last position (X is the strong next), where obstacle is then allowed.
    formula = "G(!obstacle | !X(goal1 | !goal1)) & F goal1"
    assert reachable_sampler_for(pocket, formula).__name__ == "reachable"
    with pytest.raises(InputError, match="^sampler: 'reachable'"):
        reachable_sampler_for(pocket, formula, finite=True)
    assert reachable_sampler_for(pocket, "F goal1 & G !obstacle", finite=True).__name__ == "reachable"


def test_a_renamed_obstacle_label_is_the_one_checked(tmp_path):
    m = load_pocket(tmp_path, extra={"obstacle_label": "wall", **ZONES})
    assert plan(m, "G(!wall & F goal1)", samples=100, radius=1.0, sampler="reachable").found
    with pytest.raises(InputError, match=r"implies G !wall"):
        plan(m, "G F goal1", samples=100, radius=1.0, sampler="reachable")


def test_teams_refuse_the_reachable_sampler():
    with pytest.raises(InputError, match=r"^sampler: the reachable sampler is for one robot"):
        plan("fig1_team", "G !obstacle & F r1.goal1", samples=20, sampler="reachable")
