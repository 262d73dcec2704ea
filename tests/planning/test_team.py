"""Teams of robots, exact mode ([spec §11]): the joint product against brute force, separation, refusals."""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import yaml

from ltlplan.automata import accepts_lasso, buchi_automaton
from ltlplan.errors import InputError
from ltlplan.planning.team.planner import plan_on_roadmaps, plan_team
from ltlplan.planning.team.product import joint_letter
from ltlplan.planning.team.separation import segment_pair_min_sq
from ltlplan.roadmap.transys import TransitionSystem
from ltlplan.world.team import Team, load_team, team_from_dict

ROOT = Path(__file__).resolve().parents[2]

# A corridor 4 × 2: a dock on the left, a charger on the right, a meeting zone on top in the middle.
TINY = {
    "bounds": [[0, 4], [0, 2]],
    "regions": [
        {"name": "dock", "labels": ["dock"], "box": [[0, 1], [0, 1]]},
        {"name": "charger", "labels": ["charger"], "box": [[3, 4], [0, 1]]},
        {"name": "meet", "labels": ["meet"], "box": [[1.5, 2.5], [1, 2]]},
    ],
    "team": [{"name": "r1", "initial": [0.5, 0.5]}, {"name": "r2", "initial": [3.5, 0.5]}],
}
# Hand-made roadmaps (vertex 0 is each robot's x0): r1 from the dock along the bottom, r2 from the charger.
R1_POINTS = [[0.5, 0.5], [2.0, 0.5], [2.0, 1.5], [3.5, 0.7]]
R1_EDGES = [[0, 1], [1, 2], [1, 3]]
R2_POINTS = [[3.5, 0.5], [2.2, 0.5], [2.2, 1.5], [0.6, 0.4]]
R2_EDGES = [[0, 1], [1, 2], [1, 3]]


def _tiny(separation: float = 0.0) -> tuple[Team, list[TransitionSystem]]:
    team = team_from_dict({**TINY, "separation": separation}, source="tiny.yaml")
    roadmaps = [TransitionSystem.from_region_indices(np.array(p, dtype=float), np.array(e), r.region_map)
                for p, e, r in zip((R1_POINTS, R2_POINTS), (R1_EDGES, R2_EDGES), team.robots, strict=True)]
    return team, roadmaps


def _brute_force(team: Team, roadmaps: list[TransitionSystem], formula: str, length: int,
                 cost: str = "sum") -> float:
    """The least cost of an accepting lasso of the product with at most ``length`` states, by enumeration.

    Independent of the joint product and of the search: joint steps from itertools.product over (stay,
    each neighbour), the separation by dense sampling, the automaton's moves read one letter at a time,
    every accepting lasso's word re-checked with Spot, the cost summed from coordinates.
    """
    k = len(roadmaps)
    neighbours = []
    for ts in roadmaps:
        near: dict[int, set[int]] = {v: set() for v in range(ts.num_states)}
        for i, j in ts.edges.tolist():
            near[i].add(j)
            near[j].add(i)
        neighbours.append(near)
    s = np.linspace(0.0, 1.0, 2001)[:, None]

    def step_ok(a: tuple, b: tuple) -> bool:
        if a == b:
            return False
        if team.separation <= 0:
            return True
        tracks = [ts.points[u] + s * (ts.points[v] - ts.points[u]) for ts, u, v in zip(roadmaps, a, b,
                                                                                           strict=True)]
        return all(np.linalg.norm(tracks[i] - tracks[j], axis=1).min() >= team.separation
                   for j in range(k) for i in range(j))

    @cache
    def successors(a: tuple) -> tuple[tuple, ...]:
        options = [[v, *sorted(neighbours[i][v])] for i, v in enumerate(a)]
        return tuple(b for b in itertools.product(*options) if step_ok(a, b))

    @cache
    def letter(x: tuple) -> frozenset[str]:
        return joint_letter(team.names, [ts.labels[v] for ts, v in zip(roadmaps, x, strict=True)])

    automaton = buchi_automaton(formula)

    @cache
    def moves(x: tuple, q: int) -> tuple[int, ...]:
        return tuple(np.flatnonzero(automaton.transitions_for([letter(x)])[0, q]).tolist())

    def step_lengths(a: tuple, b: tuple) -> np.ndarray:
        return np.array([np.linalg.norm(ts.points[v] - ts.points[u]) for ts, u, v in zip(roadmaps, a, b,
                                                                                          strict=True)])

    def value(lengths: np.ndarray) -> float:
        return float(lengths.sum() if cost == "sum" else lengths.max())

    # Lassos of the product ([spec §4]): a walk of (joint vertex, automaton state) pairs whose last state
    # steps back to an earlier one, the loop passing an accepting state.
    best = np.inf
    start = tuple(0 for _ in roadmaps)
    stack = [([(start, q)], np.zeros(k)) for q in moves(start, automaton.initial)]
    while stack:
        walk, lengths = stack.pop()
        if value(lengths) >= best:
            continue                            # costs only grow: nothing below beats the best
        x, q = walk[-1]
        after = [(y, q2) for y in successors(x) for q2 in moves(y, q)]
        for j in range(len(walk)):              # the loop is walk[j:], closed back to walk[j]
            if walk[j] in after and automaton.accepting[[p for _, p in walk[j:]]].any():
                word = [letter(y) for y, _ in walk]
                assert accepts_lasso(formula, word[:j], word[j:])   # Spot agrees with the automaton
                best = min(best, value(lengths + step_lengths(x, walk[j][0])))
        if len(walk) < length:
            stack.extend(([*walk, (y, q2)], lengths + step_lengths(x, y)) for y, q2 in after)
    return best


def _brute_force_words(team: Team, roadmaps: list[TransitionSystem], formula: str, length: int) -> float:
    """The least cost of a joint lasso of at most ``length`` joint vertices whose word Spot accepts (no
    automaton states: every prefix/cycle split of every joint walk from x0, by enumeration)."""
    neighbours = []
    for ts in roadmaps:
        near: dict[int, set[int]] = {v: {v} for v in range(ts.num_states)}
        for i, j in ts.edges.tolist():
            near[i].add(j)
            near[j].add(i)
        neighbours.append(near)

    def letter(x: tuple) -> frozenset[str]:
        return joint_letter(team.names, [ts.labels[v] for ts, v in zip(roadmaps, x, strict=True)])

    def successors(a: tuple) -> list[tuple]:
        return [b for b in itertools.product(*[sorted(neighbours[i][v]) for i, v in enumerate(a)]) if b != a]

    def step(a: tuple, b: tuple) -> float:
        return float(sum(np.linalg.norm(ts.points[v] - ts.points[u]) for ts, u, v in zip(roadmaps, a, b,
                                                                                           strict=True)))

    @cache
    def accepted(prefix: tuple, cycle: tuple) -> bool:
        return accepts_lasso(formula, list(prefix), list(cycle))

    best = np.inf
    stack: list[tuple[list[tuple], float]] = [([tuple(0 for _ in roadmaps)], 0.0)]
    while stack:
        walk, cost = stack.pop()
        if cost >= best:
            continue
        after = successors(walk[-1])
        words = [letter(x) for x in walk]
        for j in range(len(walk)):
            if walk[j] in after and accepted(tuple(words[:j]), tuple(words[j:])):
                best = min(best, cost + step(walk[-1], walk[j]))
        if len(walk) < length:
            stack.extend(([*walk, y], cost + step(walk[-1], y)) for y in after)
    return best


@pytest.mark.parametrize("formula", [
    "G F r1.charger & G F r2.dock",                       # both cross the corridor, and keep doing so
    "G F dock & G !(r1.charger & r2.charger)",            # plain label: some robot; mutual exclusion
    "G F (r1.meet & r2.meet)",                            # rendezvous
    "F r1.meet & G !r2.meet",
])
def test_joint_product_is_optimal_against_brute_force(formula):
    team, roadmaps = _tiny()
    plan = plan_on_roadmaps(team, roadmaps, formula)
    assert plan.found and plan.optimal
    assert plan.verify().ok
    size = plan.prefix_states.shape[1] + plan.cycle_states.shape[1]
    assert size <= 5, "the brute force below must reach the optimum's length"
    assert plan.cost == pytest.approx(_brute_force(team, roadmaps, formula, 5), rel=1e-12)


def test_separation_is_respected_and_costs_what_brute_force_says():
    # r1 and r2 use the same bottom corridor: with separation 0.5 they cannot pass each other on it.
    team, roadmaps = _tiny(separation=0.5)
    formula = "F r1.charger & F r2.dock"
    free = plan_on_roadmaps(dataclasses.replace(team, separation=0.0), roadmaps, formula)
    apart = plan_on_roadmaps(team, roadmaps, formula)
    assert apart.found and apart.verify().ok
    assert apart.cost == pytest.approx(_brute_force(team, roadmaps, formula, 6), rel=1e-12)
    assert apart.cost > free.cost          # they must wait for each other (via the meeting zone)


def test_stays_cost_nothing_and_a_parked_robot_waits():
    team, roadmaps = _tiny()
    plan = plan_on_roadmaps(team, roadmaps, "G F r1.meet")
    walk = plan.walk()
    assert (walk[1] == 0).all()                 # r2 never moves: nothing asks it to
    assert plan.cost == pytest.approx(plan.robot_lengths()[0])


def test_max_cost_is_honest():
    team, roadmaps = _tiny()
    formula = "G F r1.charger & G F r2.dock"
    plan = plan_on_roadmaps(team, roadmaps, formula, team_cost="max")
    truth = _brute_force(team, roadmaps, formula, 5, cost="max")
    assert plan.verify().ok
    assert plan.cost >= truth - 1e-12 and plan.lower_bound <= truth + 1e-12
    assert plan.optimal == (plan.cost <= plan.lower_bound * (1 + 1e-12))


def test_segment_pair_minimum_matches_dense_sampling():
    rng = np.random.default_rng(3)
    a, b, c, d = (rng.uniform(-1, 1, (500, 2)) for _ in range(4))
    b[:50] = a[:50]                                       # stays
    exact = segment_pair_min_sq(a, b, c, d)
    s = np.linspace(0, 1, 20001)[None, :, None]
    sampled = np.linalg.norm((a[:, None] + s * (b - a)[:, None]) - (c[:, None] + s * (d - c)[:, None]),
                             axis=2).min(axis=1) ** 2
    assert (exact <= sampled + 1e-12).all()
    assert np.allclose(exact, sampled, atol=1e-7)


def test_team_of_one_is_the_single_robot_plan():
    import ltlplan as lp

    data = yaml.safe_load((ROOT / "ltlplan/world/data/fig1.yaml").read_text())
    data.pop("initial")
    data["team"] = [{"name": "solo", "initial": [0.02, 0.02]}]
    formula = "G !obstacle & G F goal1 & G F goal2"
    single = lp.plan("fig1", formula, samples=80, radius=0.25, seed=1)
    team = lp.plan(data, formula.replace("goal", "solo.goal"), samples=80, radius=0.25, seed=1)
    assert type(team).__name__ == "TeamPlan" and team.verify().ok
    assert team.cost == pytest.approx(single.cost, rel=1e-12)
    plain = lp.plan(data, formula, samples=80, radius=0.25, seed=1)    # plain labels: the one robot
    assert plain.cost == pytest.approx(single.cost, rel=1e-12)


def _cli(*args, env=None, cwd=None):
    full = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.run([sys.executable, "-m", "ltlplan", *args], capture_output=True, text=True, env=full,
                          cwd=cwd, timeout=600)


def test_json_rechecked_from_the_file_alone(tmp_path):
    out = tmp_path / "team.json"
    formula = "G !obstacle & G F r1.goal1 & G F r2.goal3 & G F goal1"
    result = _cli("plan", "fig1_team", "--formula", formula, "--samples", "40", "--radius", "0.3",
                  "--json", str(out), "--animate", str(tmp_path / "team.gif"))
    assert result.returncode == 0, result.stderr
    doc = json.loads(out.read_text())
    assert doc["found"] and doc["stats"]["optimal"] and doc["separation"] == 0.1
    robots = doc["team"]
    assert [r["name"] for r in robots] == ["r1", "r2"]
    assert len({len(r["prefix_states"]) for r in robots}) == 1
    assert len({len(r["cycle_states"]) for r in robots}) == 1
    walks, total = [], 0.0
    for r in robots:
        points = np.array(r["roadmap"]["points"])
        edges = {tuple(sorted(e)) for e in r["roadmap"]["edges"]}
        walk = r["prefix_states"] + r["cycle_states"] + r["cycle_states"][:1]
        for u, v in zip(walk[:-1], walk[1:], strict=True):
            assert u == v or (min(u, v), max(u, v)) in edges
        assert walk[0] == 0 and np.allclose(points[0], r["prefix"][0] if r["prefix"] else r["cycle"][0])
        total += sum(np.linalg.norm(points[v] - points[u]) for u, v in zip(walk[:-1], walk[1:], strict=True))
        walks.append((points, walk, r["roadmap"]["labels"]))
    assert doc["cost"] == pytest.approx(total, rel=1e-9)
    steps = len(walks[0][1])
    letters = [joint_letter(["r1", "r2"], [frozenset(labels[w[t]]) for _, w, labels in walks])
               for t in range(steps - 1)]
    prefix_len = len(robots[0]["prefix_states"])
    assert accepts_lasso(formula, letters[:prefix_len], letters[prefix_len:])
    s = np.linspace(0, 1, 201)[:, None]
    (p1, w1, _), (p2, w2, _) = walks
    for t in range(steps - 1):
        a = p1[w1[t]] + s * (p1[w1[t + 1]] - p1[w1[t]])
        b = p2[w2[t]] + s * (p2[w2[t + 1]] - p2[w2[t]])
        assert np.linalg.norm(a - b, axis=1).min() >= 0.1 - 1e-12
    assert (tmp_path / "team.gif").read_bytes()[:6] in (b"GIF87a", b"GIF89a")


BAD_TEAMS = [
    ({"team": []}, "team: is empty"),
    ({"team": [{"name": "r1", "initial": [0.5, 0.5]}, {"name": "r1", "initial": [3.5, 0.5]}]},
     "team[1] (r1): duplicate robot name"),
    ({"team": [{"name": "1r", "initial": [0.5, 0.5]}]},
     "team[0]: name: '1r' is not a valid proposition name"),
    ({"team": [{"name": "Fred", "initial": [0.5, 0.5]}]}, "team[0]: name: 'Fred' starts with F, G or X"),
    ({"team": [{"initial": [0.5, 0.5]}]}, "team[0]: name: missing key 'name'"),
    ({"initial": [0.5, 0.5]}, "initial: not allowed beside 'team'"),
    ({"separation": -1}, "separation: must be >= 0"),
    ({"separation": 3.5}, "team[1] (r2): starts 3 from team[0] (r1), closer than separation 3.5"),
    ({"team": [{"name": "r1", "initial": [9, 0.5]}]}, "team[0] (r1): "),
    ({"team": [{"name": "r1", "initial": [0.5, 0.5], "robot": "dubins"}]},
     "team[0] (r1): robot dubins needs a turning_radius"),
    ({"team": [{"name": "r1", "initial": [0.5, 0.5], "speed": 1}]}, "team[0] (r1): unknown key 'speed'"),
]


@pytest.mark.parametrize(("change", "message"), BAD_TEAMS)
def test_bad_teams_are_refused_naming_the_entry(change, message):
    with pytest.raises(InputError) as info:
        team_from_dict({**TINY, **change}, source="tiny.yaml")
    assert message in str(info.value)
    assert str(info.value).startswith("tiny.yaml: ")


def test_separation_without_a_team_is_refused():
    data = {k: v for k, v in TINY.items() if k != "team"}
    with pytest.raises(InputError, match="separation: only allowed together with 'team'"):
        load_team({**data, "initial": [0.5, 0.5], "separation": 0.2})


def test_cli_refusals_exit_2_and_write_nothing(tmp_path):
    out = tmp_path / "x.json"
    unknown = _cli("plan", "fig1_team", "--formula", "F r3.goal1", "--json", str(out))
    assert unknown.returncode == 2 and "no robot named r3" in unknown.stderr
    assert "Traceback" not in unknown.stderr and not out.exists()
    single = _cli("plan", "fig1", "--formula", "F goal1", "--team-cost", "max")
    assert single.returncode == 2 and "--team-cost: applies only to a scenario with a team" in single.stderr
    mdp = _cli("mdp", "fig1_team", "--formula", "F goal1")
    assert mdp.returncode == 2 and "declares a team" in mdp.stderr
    big = _cli("plan", "fig1_team", "--formula", "G F r1.goal1", "--samples", "200", "--json", str(out),
               "--team-mode", "exact", env={"LTLPLAN_MEMORY_LIMIT": "50M"})
    assert big.returncode == 2 and "--team-mode auto or scalable" in big.stderr and "--samples" in big.stderr
    assert not out.exists()
    # The same job without --team-mode: a joint product too large for the exact mode is the scalable one's.
    auto = _cli("plan", "fig1_team", "--formula", "G F r1.goal1", "--samples", "200", "--json", str(out),
                env={"LTLPLAN_MEMORY_LIMIT": "50M"})
    assert auto.returncode == 0, auto.stderr
    assert json.loads(out.read_text())["stats"]["method"].startswith("scalable")


def test_on_a_map_each_robot_is_grown_by_its_own_radius(tmp_path):
    from ltlplan.world.scenario import load_scenario

    maps = ROOT / "ltlplan/world/data/maps"
    thin = load_scenario({"map": str(maps / "depot.yaml"), "initial": [5.0, 7.5], "robot_radius": 0.1})
    thick = load_scenario({"map": str(maps / "depot.yaml"), "initial": [5.0, 7.5], "robot_radius": 0.6})
    # A start that the thin robot may take and the thick one may not: near a wall.
    xs = np.stack(np.meshgrid(np.linspace(1, 20, 60), np.linspace(1, 14, 40)), axis=-1).reshape(-1, 2)
    near = [x for x, a, b in zip(xs, thin.label(xs), thick.label(xs), strict=True)
            if "obstacle" not in a and "obstacle" in b]
    assert near
    start = [float(c) for c in near[0]]
    data = {"map": str(maps / "depot.yaml"), "team": [{"name": "thin", "initial": start, "robot_radius": 0.1},
                                                       {"name": "ok", "initial": [5.0, 7.5]}]}
    team = load_team(data)
    assert [r.region_map.raster.radius for r in team.robots] == [0.1, 0.0]
    data["team"][1] = {"name": "thick", "initial": start, "robot_radius": 0.6}
    with pytest.raises(InputError, match=r"team\[1\] \(thick\): "):
        load_team(data)


def test_a_car_in_the_team_is_checked_along_its_curves():
    data = yaml.safe_load((ROOT / "ltlplan/world/data/fig1_team.yaml").read_text())
    data["team"][1].update(robot="dubins", turning_radius=0.05, initial=[0.98, 0.02, 3.0])
    plan = plan_team(data, "G !obstacle & G F r1.goal1 & G F r2.goal1", samples=60, radius=0.4)
    check = plan.verify()
    assert check.ok and "r2.ompl_path" in check.passed and check.passed["separation"]
    doc = plan.to_json_dict()["team"][1]
    assert len(doc["prefix_paths"]) == len(doc["prefix_states"])
    assert len(doc["cycle_paths"]) == len(doc["cycle_states"])
    assert plan.to_json_dict()["stats"]["separation_check"].startswith("sampled")


def test_a_3d_team_plans_and_draws(tmp_path):
    # Three coordinates are a position in 3-D (a heading only on a 2-D map); separation in all three axes.
    scenario = tmp_path / "cube.yaml"
    scenario.write_text(yaml.safe_dump({
        "bounds": [[0, 1], [0, 1], [0, 1]],
        "regions": [{"name": "B", "labels": ["b"], "box": [[0.7, 1], [0.7, 1], [0.7, 1]]}],
        "team": [{"name": "p", "initial": [0.1, 0.1, 0.1]}, {"name": "q", "initial": [0.9, 0.9, 0.9]}],
        "separation": 0.2}))
    result = _cli("plan", str(scenario), "--formula", "G F p.b & G F q.free", "--samples", "60", "--radius",
                  "0.8", "--json", str(tmp_path / "p.json"), "--plot", str(tmp_path / "p.png"))
    assert result.returncode == 0, result.stderr
    doc = json.loads((tmp_path / "p.json").read_text())
    assert len(doc["team"][0]["prefix"][0]) == 3
    assert (tmp_path / "p.png").stat().st_size > 0


def test_car_steps_are_sampled_at_constant_speed():
    # The planner's instants along a car's curve: equal arc length in (x, y), the heading not counted.
    from ltlplan.planning.team.product import RobotGraph
    from ltlplan.roadmap.prm import build_roadmap
    from ltlplan.world.builtins import fig1

    ts = build_roadmap(fig1(), 30, 0.4, seed=0, robot="dubins", turning_radius=0.05)
    samples = RobotGraph.from_transition_system("car", ts).curve_samples(41)
    gaps = np.linalg.norm(np.diff(samples, axis=1), axis=2)             # (edges, 40)
    lengths = ts.adjacency.tocsr()
    lengths.sort_indices()
    assert np.allclose(gaps.sum(axis=1), lengths.data, rtol=2e-3)
    assert np.allclose(gaps, gaps.mean(axis=1, keepdims=True), rtol=0.05, atol=1e-6)


def _keepout_team(tmp_path):
    """A 4 × 2 m room on an occupancy grid (0.1 m pixels) with a keepout block x in [1.8, 2.2], y in
    [0.7, 1.3]; two point robots of radius 0.3. The map's regions are then dropped, so that every label
    says ``free`` and only the pixel re-check can see the keepout."""
    from PIL import Image

    pixels = np.full((20, 40), 254, dtype=np.uint8)
    pixels[0, :] = pixels[-1, :] = 205
    keep = np.full((20, 40), 254, dtype=np.uint8)
    keep[7:13, 18:22] = 0
    for stem, image in (("room", pixels), ("keep", keep)):
        Image.fromarray(image).save(tmp_path / f"{stem}.pgm")
        (tmp_path / f"{stem}.yaml").write_text(yaml.safe_dump({
            "image": f"{stem}.pgm", "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.25, "mode": "trinary"}))
    doc = {"map": "room.yaml", "masks": [{"map": "keep.yaml", "label": "keepout"}],
           "team": [{"name": "r1", "initial": [0.2, 1.0], "robot_radius": 0.3},
                    {"name": "r2", "initial": [3.6, 1.0], "robot_radius": 0.3}]}
    (tmp_path / "team.yaml").write_text(yaml.safe_dump(doc))
    team = load_team(tmp_path / "team.yaml")
    return dataclasses.replace(team, robots=tuple(dataclasses.replace(
        r, region_map=dataclasses.replace(r.region_map, regions=())) for r in team.robots))


def _hand_team_plan(team, r1_points, r2_points):
    """r1 walks its points and back to its second one; r2 shuttles between its two points meanwhile."""
    from ltlplan.planning.team.plan import TeamPlan

    roadmaps = []
    for points, robot in zip((r1_points, r2_points), team.robots, strict=True):
        points = np.asarray(points, dtype=float)
        n = len(points)
        edges = np.unique(np.sort([[i, i + 1] for i in range(n - 1)] + [[1, n - 1]], axis=1), axis=0)
        roadmaps.append(TransitionSystem.from_region_indices(points, edges, robot.region_map))
    n = len(r1_points)
    r1 = np.arange(n)                                    # prefix [0], cycle 1 .. n-1 (back to 1)
    r2 = np.array([0] + [t % 2 for t in range(1, n)])    # stays, then shuttles
    plan = TeamPlan(found=True, formula="G F r2.free", team=team, roadmaps=tuple(roadmaps),
                    prefix_states=np.stack([r1[:1], r2[:1]]), cycle_states=np.stack([r1[1:], r2[1:]]),
                    cost=0.0, radius=10.0)
    return dataclasses.replace(plan, cost=float(plan.robot_lengths().sum()))


def test_team_verify_rechecks_each_robots_keepout_pixels(tmp_path):
    """The team's verify runs the single-robot keepout re-check on every robot's moving steps: a doctored
    r1 that passes 0.25 below the keepout pixels (within its radius 0.3), with labels that say free, fails
    it, naming r1 and the step; the same walk 0.35 below passes."""
    team = _keepout_team(tmp_path)
    r2 = [[3.6, 1.0], [3.6, 0.6]]
    doctored = _hand_team_plan(team, [[0.2, 1.0], [0.5, 0.45], [3.5, 0.45], [3.5, 1.0]], r2)
    check = doctored.verify(strict=False)
    assert check.passed["r1.simple"] and check.passed["labels"] and check.passed["r1.raster"]
    assert check.passed["r2.keepout"] and not check.passed["r1.keepout"]
    assert any(f.startswith("r1.keepout: step 1 (1 -> 2)") for f in check.failures), check.failures
    with pytest.raises(Exception, match="r1.keepout"):
        doctored.verify()
    clear = _hand_team_plan(team, [[0.2, 1.0], [0.5, 0.3501], [3.5, 0.3501], [3.5, 0.36]], r2)
    assert clear.verify(strict=False).ok


# ------------------------------------------------------------------------------ scalable mode


@pytest.mark.parametrize("formula", [
    "G F r1.charger & G F r2.dock",
    "G F dock & G !(r1.charger & r2.charger)",     # plain label allocated; an exclusion scheduled
    "G F (r1.meet & r2.meet)",                      # a rendezvous: the coupled pair planned exactly
    "F r1.meet & G !r2.meet",
    "F G r1.dock & G F r2.meet",                    # r1 may park at its dock for ever
])
def test_scalable_is_verified_and_never_beats_the_optimum(formula):
    team, roadmaps = _tiny()
    exact = plan_on_roadmaps(team, roadmaps, formula, team_mode="exact")
    scalable = plan_on_roadmaps(team, roadmaps, formula, team_mode="scalable")
    truth = _brute_force(team, roadmaps, formula, 5)
    assert exact.cost == pytest.approx(truth, rel=1e-12)
    assert scalable.found and scalable.verify().ok and scalable.method.startswith("scalable")
    # A plan of the same roadmaps is never cheaper than the cheapest joint lasso whose word Spot accepts.
    # That can undercut the product's optimum: a lasso's cost is that of its prefix and one pass of its
    # cycle, and the product may need a longer prefix for the same walk ([spec §4]; here for F G r1.dock,
    # whose automaton leaves its first state only at a meet).
    assert scalable.cost >= _brute_force_words(team, roadmaps, formula, 4) - 1e-12
    assert scalable.lower_bound <= truth + 1e-12                # the bound it claims is a bound
    assert scalable.optimal == (scalable.cost <= scalable.lower_bound * (1 + 1e-12))


def test_scalable_on_fig1_matches_the_exact_bound_where_it_proves_it():
    formula = "G !obstacle & G F r1.goal1 & G F r2.goal3 & G F goal2 & G !(r1.goal2 & r2.goal2)"
    exact = plan_team("fig1_team", formula, samples=60, radius=0.25, seed=1, team_mode="exact")
    scalable = plan_team("fig1_team", formula, samples=60, radius=0.25, seed=1, team_mode="scalable")
    assert exact.optimal and scalable.verify().ok
    assert scalable.cost >= exact.cost - 1e-12 and scalable.lower_bound <= exact.cost + 1e-12
    independent = "G !obstacle & G F r1.goal1 & G F r2.goal3"        # nothing allocated, nothing coupled
    exact = plan_team("fig1_team", independent, samples=60, radius=0.25, seed=1, team_mode="exact")
    scalable = plan_team("fig1_team", independent, samples=60, radius=0.25, seed=1, team_mode="scalable")
    assert scalable.lower_bound <= exact.cost + 1e-12 <= scalable.cost + 2e-12


def _fig1_crowd(robots: int) -> dict:
    data = yaml.safe_load((ROOT / "ltlplan/world/data/fig1_team.yaml").read_text())
    xs = np.linspace(0.04, 0.96, robots)
    data["team"] = [{"name": f"r{i + 1}", "initial": [float(x), 0.02 if i % 2 else 0.06]}
                    for i, x in enumerate(xs)]
    data["separation"] = 0.0
    return data


def _crowd_formula(robots: int) -> str:
    goals = ("goal1", "goal2", "goal3")
    tasks = [f"G F r{i + 1}.{goals[i % 3]}" if i % 2 == 0 else f"F r{i + 1}.{goals[i % 3]}"
             for i in range(robots)]
    return " & ".join(["G !obstacle", *tasks, "G F goal2", "G F r1.goal1", "G F r2.goal1",
                       "G !(r1.goal1 & r2.goal1)"])


def test_twenty_robots_switch_to_the_scalable_mode_and_verify():
    """r1 and r2 both visit goal1 infinitely often and never together: the schedule makes them take turns
    (each resting outside goal1 while the other is in it); 200 samples, since with fewer some robot's own
    roadmap has no sample in its goal (next test)."""
    data = _fig1_crowd(20)
    formula = _crowd_formula(20)
    plan = plan_team(data, formula, samples=200, radius=0.2, seed=3)      # auto: the product cannot fit
    assert plan.found and plan.method.startswith("scalable") and "does not fit" in plan.method
    check = plan.verify()
    assert check.ok and check.passed["accepted"] and check.passed["r20.edges"]
    assert plan.prefix_states.shape[0] == 20
    assert plan.optimal == (plan.cost <= plan.lower_bound * (1 + 1e-12))
    assert 0 < plan.lower_bound <= plan.cost
    # The exclusion, read on the maps at every joint vertex (independent of the schedule's own check),
    # and both robots do reach goal1 in the cycle.
    walk = np.concatenate([plan.prefix_states, plan.cycle_states], axis=1)
    inside = [np.array(["goal1" in s for s in r.region_map.label(ts.positions[w])])
              for r, ts, w in zip(plan.team.robots[:2], plan.roadmaps[:2], walk[:2], strict=True)]
    assert not (inside[0] & inside[1]).any()
    cycle = plan.prefix_states.shape[1]
    assert inside[0][cycle:].any() and inside[1][cycle:].any()
    doc = plan.to_json_dict()
    assert doc["stats"]["method"].startswith("scalable") and len(doc["team"]) == 20
    with pytest.raises(InputError, match="exact mode"):
        plan_on_roadmaps(plan.team, plan.roadmaps, formula, team_mode="exact")


def test_a_robot_without_a_plan_on_its_own_roadmap_is_named_and_proves_the_team_has_none():
    """With 40 samples some robots' roadmaps have no sample in their goal (or none reachable off the
    obstacles): the robots named are exactly those for which the single-robot planner finds no plan of
    their own conjuncts, and since those conjuncts are exact the team has no plan on these roadmaps."""
    from ltlplan.planning.planner import plan_on_transition_system

    data = _fig1_crowd(20)
    plan = plan_team(data, _crowd_formula(20), samples=40, radius=0.35, seed=3, team_mode="scalable")
    assert not plan.found and plan.lower_bound == np.inf and plan.optimal
    named = plan.method.split("no plan for ")[1].split(" on its own roadmap")[0].split(", ")
    goals = ("goal1", "goal2", "goal3")
    alone = []
    for i, ts in enumerate(plan.roadmaps):
        own = ["G !obstacle", ("G F " if i % 2 == 0 else "F ") + goals[i % 3]]
        own += ["G F goal1"] if i < 2 else []
        if not plan_on_transition_system(ts, " & ".join(own)).found:
            alone.append(f"r{i + 1}")
    assert named == alone and len(alone) >= 1


def test_robots_that_shuttle_inside_a_shared_zone_take_turns():
    """Each robot's cheapest cycle for G F meet shuttles between two meet vertices and never leaves; with
    G !(r1.meet & r2.meet) the scalable mode replans each with a visit outside meet and schedules turns.
    The plan is verified (Spot on the joint word) and never beats the exact mode's optimum."""
    from ltlplan.planning.planner import plan_on_transition_system

    team = team_from_dict({**TINY, "separation": 0.0}, source="tiny.yaml")
    points = ([[0.5, 0.5], [2.0, 0.5], [1.8, 1.5], [2.2, 1.6]],
              [[3.5, 0.5], [2.2, 0.5], [2.1, 1.3], [1.8, 1.45]])
    edges = np.array([[0, 1], [1, 2], [2, 3]])
    roadmaps = [TransitionSystem.from_region_indices(np.array(p, dtype=float), edges, r.region_map)
                for p, r in zip(points, team.robots, strict=True)]
    formula = "G F r1.meet & G F r2.meet & G !(r1.meet & r2.meet)"
    for ts in roadmaps:                                 # alone, each robot stays inside meet
        alone = plan_on_transition_system(ts, "G F meet")
        assert all("meet" in ts.labels[v] for v in alone.cycle_states)
    exact = plan_on_roadmaps(team, roadmaps, formula, team_mode="exact")
    scalable = plan_on_roadmaps(team, roadmaps, formula, team_mode="scalable")
    assert exact.found and scalable.found and scalable.verify().ok
    assert scalable.cost >= exact.cost - 1e-12 and scalable.lower_bound <= exact.cost + 1e-12
    both = [[("meet" in ts.labels[v]) for v in row] for ts, row in zip(roadmaps, scalable.cycle_states,
                                                                        strict=True)]
    assert any(both[0]) and any(both[1]) and not any(a and b for a, b in zip(*both, strict=True))


def test_a_coupled_invariant_over_a_plain_label_is_scheduled_not_refused():
    """G (r1.goal1 -> !goal2) reads "whenever r1 is in goal1, no robot is in goal2": a coupled safety
    invariant over all twelve robots, which the schedule keeps (it is not a conjunct that needs the
    robots planned together); the plan is verified, and the invariant re-read on the maps."""
    data = _fig1_crowd(12)
    formula = "G F r1.goal1 & G (r1.goal1 -> !goal2)"
    plan = plan_team(data, formula, samples=30, radius=0.35, seed=0, team_mode="scalable")
    assert plan.found and plan.verify().ok
    walk = np.concatenate([plan.prefix_states, plan.cycle_states], axis=1)
    labels = [r.region_map.label(ts.positions[w]) for r, ts, w in zip(plan.team.robots, plan.roadmaps, walk,
                                                                     strict=True)]
    for t in range(walk.shape[1]):
        if "goal1" in labels[0][t]:
            assert not any("goal2" in robot[t] for robot in labels)


@pytest.mark.parametrize(("formula", "message"), [
    ("G F r1.goal1 & G (r1.goal1 -> X r2.goal2)", "stutter-invariant"),
    # A joint persistence is no rendezvous event (ltlplan.planning.team.events): still refused.
    ("F G (" + " & ".join(f"r{i + 1}.goal1" for i in range(12)) + ")", "cannot be decomposed further"),
])
def test_a_formula_the_scalable_mode_cannot_decompose_is_refused_naming_it(formula, message):
    data = _fig1_crowd(12)
    with pytest.raises(InputError, match=message) as info:
        plan_team(data, formula, samples=30, radius=0.35, seed=0, team_mode="scalable")
    assert str(info.value).startswith("formula: ")


def test_cli_team_mode(tmp_path):
    out = tmp_path / "s.json"
    scalable = _cli("plan", "fig1_team", "--formula", "G !obstacle & G F r1.goal1 & G F r2.goal3",
                    "--samples", "40", "--radius", "0.3", "--team-mode", "scalable", "--json", str(out))
    assert scalable.returncode == 0, scalable.stderr
    doc = json.loads(out.read_text())
    assert doc["stats"]["method"].startswith("scalable") and doc["found"]
    single = _cli("plan", "fig1", "--formula", "F goal1", "--team-mode", "exact")
    assert single.returncode == 2 and "--team-mode: applies only to a scenario with a team" in single.stderr


def test_robots_whose_rests_are_too_close_for_the_separation_are_planned_together():
    """Each robot's cheapest cycle for G F meet shuttles from a rest vertex 0.2 apart from the other's,
    closer than the separation 0.3, so no rotation, delay or turn keeps them apart; the scalable mode then
    plans the two robots together, exactly (r1 takes its longer way round through b), and the plan is
    verified and costs what the exact mode's optimum costs."""
    team = team_from_dict({**TINY, "separation": 0.3}, source="tiny.yaml")
    points = ([[0.5, 0.5], [1.9, 0.8], [1.9, 1.2], [1.2, 1.3]],        # x0, a (rest), m1 (meet), b
              [[3.5, 0.5], [2.1, 0.8], [2.1, 1.2]])                    # x0, c (rest), m2 (meet)
    edges = (np.array([[0, 1], [0, 3], [1, 2], [2, 3]]), np.array([[0, 1], [1, 2]]))
    roadmaps = [TransitionSystem.from_region_indices(np.array(p, dtype=float), e, r.region_map)
                for p, e, r in zip(points, edges, team.robots, strict=True)]
    formula = "G F r1.meet & G F r2.meet & G !(r1.meet & r2.meet)"
    exact = plan_on_roadmaps(team, roadmaps, formula, team_mode="exact")
    scalable = plan_on_roadmaps(team, roadmaps, formula, team_mode="scalable")
    assert exact.found and scalable.found and scalable.verify().ok
    assert "1 coupled group(s) planned exactly" in scalable.method
    assert abs(scalable.cost - exact.cost) <= 1e-9 and scalable.lower_bound <= exact.cost + 1e-12
    assert 3 in scalable.cycle_states[0]                  # r1 rests at b, away from r2's rest c


def test_the_anytime_mode_grows_every_robots_roadmap_until_the_team_has_a_plan():
    """Rounds of 10, 20, 40, … samples per robot with the same seeds: the first round that plans is the
    plan (the same as plan_team at that size), and the JSON says how it stopped; a budget that is spent
    ends in a plan not found, the last round cut to the budget exactly."""
    from ltlplan.planning.planner import plan
    from ltlplan.planning.team.planner import plan_team_until_found

    formula = "G !obstacle & G F r1.goal1 & G F r2.goal3"
    p = plan("fig1_team", formula, radius=0.3, until_found=True, max_samples=400)
    rounds = p.until_found["rounds"]
    assert p.found and p.verify().ok and p.until_found["stopped"] == "found"
    assert rounds == sorted(rounds) and rounds[-1] == p.samples and rounds[0] == 50
    same = plan_team("fig1_team", formula, samples=p.samples, radius=0.3)
    assert same.cost == p.cost and np.array_equal(same.cycle_states, p.cycle_states)
    if len(rounds) > 1:
        assert not plan_team("fig1_team", formula, samples=rounds[-2], radius=0.3).found
    assert p.to_json_dict()["stats"]["until_found"]["stopped"] == "found"
    spent = plan_team_until_found("fig1_team", "G !obstacle & F r1.goal1 & G !r1.goal1", radius=0.3,
                                  batch=10, max_samples=25)
    assert not spent.found and spent.until_found["stopped"] == "max_samples"
    assert spent.until_found["rounds"] == [10, 20, 25]
    with pytest.raises(InputError, match="radius"):
        plan("fig1_team", formula, radius="auto", until_found=True)


def test_cli_until_found_for_a_team(tmp_path):
    from ltlplan.cli import main

    out = tmp_path / "team.json"
    assert main(["plan", "fig1_team", "--formula", "G !obstacle & G F r1.goal1 & G F r2.goal3",
                 "--radius", "0.3", "--until-found", "--max-samples", "400", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["found"] and data["stats"]["until_found"]["stopped"] == "found"
    assert main(["plan", "fig1_team", "--formula", "G F r1.goal1", "--until-found", "--samples", "50"]) == 2


@pytest.mark.parametrize(("robots", "separation", "with_max", "mode"),
                         [(2, 0.0, False, "compiled"), (2, 0.12, True, "compiled"),
                          (3, 0.08, False, "compiled"),
                          (2, 0.12, True, "python")])   # Python: the smallest (its loops take minutes on 3)
def test_the_compiled_passes_build_the_array_codes_product(robots, separation, with_max, mode, monkeypatch):
    """The joint product of point robots built by the two passes of the kernels (run as Python and
    compiled) and by the layered array code: the same states, and the same CSR matrices entry for entry
    (fig1_team with a third robot, 40 samples each, a patrol)."""
    from ltlplan import _jit
    from ltlplan.planning.team import product as joint

    data = yaml.safe_load((Path(__file__).resolve().parents[2] / "ltlplan" / "world" / "data"
                           / "fig1_team.yaml").read_text())
    data["team"] = [{"name": f"r{i + 1}", "initial": p}
                    for i, p in enumerate(([0.02, 0.02], [0.98, 0.02], [0.3, 0.7])[:robots])]
    data["separation"] = separation
    formula = "G !obstacle & " + " & ".join(f"G F r{i + 1}.goal{i + 1}" for i in range(robots))
    plan = plan_team(data, formula, samples=40, radius=0.3, seed=2, team_mode="exact")
    graphs = [joint.RobotGraph.from_transition_system(r.name, ts)
              for r, ts in zip(plan.team.robots, plan.roadmaps, strict=True)]
    automaton = buchi_automaton(formula)
    strides, moves, succ, _ = joint._label_table(graphs, automaton)
    Q = automaton.num_states
    sizes = np.array([g.num_vertices for g in graphs])
    radix = np.concatenate([[1], np.cumprod(sizes)[:-1]]).astype(np.int64)
    pairs = [(i, j) for j in range(robots) for i in range(j)] if separation > 0 else []
    initial = np.sort(moves[0, automaton.initial, :succ[0, automaton.initial]].astype(np.int64))
    monkeypatch.setattr(_jit, "SMALL", 10**18 if mode == "python" else 0)
    monkeypatch.setattr(_jit, "COMPILED_ONCE_LOADED", False)
    monkeypatch.setattr(_jit, "PYTHON_BUDGET", float("inf"))
    ours = joint._points_product(graphs, Q, radix, strides, moves, succ, pairs, separation**2, initial,
                                 with_max, 1.0)
    assert ours is not None
    reference = joint._layered_product(graphs, Q, radix, strides, moves, succ, pairs, separation**2,
                                       separation**2, [None] * robots, 2, initial, with_max)
    assert np.array_equal(ours[0], reference[0]) and ours[1].nnz > 100
    for a, b in zip(ours[1:], reference[1:], strict=True):
        assert (a is None) == (b is None)
        if a is not None:
            for name in ("indptr", "indices", "data"):
                assert np.array_equal(getattr(a, name), getattr(b, name)), name
