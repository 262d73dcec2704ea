"""The guided sampler for teams (ltlplan.planning.team.guidance): what each robot's roadmap is guided by,
and plans on guided roadmaps certified and verified as on uniform ones."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ltlplan.errors import InputError
from ltlplan.planning.team.guidance import guidance_formula
from ltlplan.planning.team.planner import plan_team
from ltlplan.world.team import load_team

ROOT = Path(__file__).resolve().parents[2]
TEAM = load_team("fig1_team")


@pytest.mark.parametrize(("formula", "r1", "r2"), [
    # own propositions renamed; another robot's positive one true (the conjunct weakens)
    ("G F r1.goal1 & G F (r1.goal2 & r2.goal2)", "(GFgoal1) & (GFgoal2)", "(GFgoal2)"),
    # mutual exclusion asks neither robot anything
    ("G !(r1.goal3 & r2.goal3)", None, None),
    # no robot in an obstacle: each robot is not; some robot visits goal3: each roadmap is guided there
    ("G !obstacle & F goal3", "(G!obstacle) & (Fgoal3)", "(G!obstacle) & (Fgoal3)"),
    # a proposition of both signs: the conjunct is left out
    ("G (r1.goal1 <-> r2.goal1) & F r2.goal2", None, "(Fgoal2)"),
    # a task of every robot that r1 cannot do besides its own: nothing left to guide it with
    ("G !r1.goal1 & F goal1", None, "(Fgoal1)"),
])
def test_each_robot_is_guided_by_what_the_formula_asks_of_it(formula, r1, r2):
    assert guidance_formula(formula, TEAM, 0) == r1
    assert guidance_formula(formula, TEAM, 1) == r2


def test_guided_roadmaps_give_certified_verified_plans_deterministically():
    formula = "G !obstacle & G F r1.goal1 & G F r2.goal3 & G F goal2"
    plans = [plan_team("fig1_team", formula, samples=80, radius=0.3, seed=4, sampler="guided")
             for _ in range(2)]
    p = plans[0]
    assert p.found and p.optimal and p.verify()
    assert [ts.stats["sampler"] for ts in p.roadmaps] == ["guided", "guided"]
    assert p.roadmaps[0].stats["guidance"] == "(G!obstacle) & (GFgoal1) & (GFgoal2)"
    assert p.cost == plans[1].cost
    for a, b in zip(p.roadmaps, plans[1].roadmaps, strict=True):
        assert np.array_equal(a.points, b.points)


def test_a_robot_with_nothing_to_be_guided_by_is_sampled_uniformly():
    p = plan_team("fig1_team", "G !r1.obstacle & G F r1.goal1", samples=60, radius=0.3, seed=1,
                  sampler="guided")
    assert [ts.stats["sampler"] for ts in p.roadmaps] == ["guided", "uniform"]
    uniform = plan_team("fig1_team", "G !r1.obstacle & G F r1.goal1", samples=60, radius=0.3, seed=1)
    assert np.array_equal(p.roadmaps[1].points, uniform.roadmaps[1].points)


def test_single_robot_samplers_are_refused_for_teams():
    with pytest.raises(InputError, match=r"^sampler: the reachable sampler is for one robot"):
        plan_team("fig1_team", "G F r1.goal1", samples=20, sampler="reachable")
    with pytest.raises(InputError, match=r"^sampler: "):
        plan_team("fig1_team", "G F r1.goal1", samples=20, sampler="nope")


def test_cli_plans_a_team_with_the_guided_sampler(tmp_path):
    out = tmp_path / "team.json"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run([sys.executable, "-m", "ltlplan", "plan", "fig1_team", "--formula",
                          "G !obstacle & G F r1.goal1 & G F r2.goal3", "--samples", "60", "--radius", "0.3",
                          "--sampler", "guided", "--json", str(out)], capture_output=True, text=True, env=env,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    doc = json.loads(out.read_text())
    assert doc["found"] and doc["stats"]["optimal"]
    bad = subprocess.run([sys.executable, "-m", "ltlplan", "plan", "fig1_team", "--formula", "G F r1.goal1",
                          "--sampler", "reachable", "--json", str(tmp_path / "x.json")], capture_output=True,
                         text=True, env=env, timeout=600)
    assert bad.returncode == 2 and "--sampler: the reachable sampler is for one robot" in bad.stderr
    assert "Traceback" not in bad.stderr and not (tmp_path / "x.json").exists()
