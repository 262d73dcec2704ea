"""Tests of the modified PRM ([PPFM §4.1], Algorithm 1; [spec §3]) and its drawing."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure

from ltlplan.errors import InputError
from ltlplan.roadmap import prm
from ltlplan.roadmap.prm import RoadmapBuilder, build_roadmap
from ltlplan.roadmap.transys import TransitionSystem
from ltlplan.viz.roadmap import plot_roadmap
from ltlplan.world.regions import Region, RegionMap

LABELS = (("obstacle",), ("goal1",), ("goal2",), ("goal1", "goal2"))
SETTINGS = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def brute_force_edges(region_map: RegionMap, points: np.ndarray, radius: float) -> np.ndarray:
    """Algorithm 1 literally: every pair within r (one norm per pair) whose segment the scalar
    reference ``is_simple_edge`` calls simple, O(m²)."""
    pairs = []
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            if np.sqrt(np.sum((points[j] - points[i]) ** 2)) <= radius \
                    and region_map.is_simple_edge(points[i], points[j]):
                pairs.append((i, j))
    return np.array(pairs, dtype=np.intp).reshape(-1, 2)


def unit_map(regions=(), initial=(0.02, 0.02), bounds=((0.0, 1.0), (0.0, 1.0))) -> RegionMap:
    return RegionMap(bounds=np.array(bounds, dtype=float), initial=np.array(initial, dtype=float),
                     regions=tuple(regions))


def two_region_map() -> RegionMap:
    """An obstacle box, a triangular goal with a hole, and a goal box touching the obstacle."""
    return unit_map([
        Region.from_box("O", {"obstacle"}, [[0.3, 0.6], [0.3, 0.6]]),
        Region.from_polygon("G", {"goal1"}, [[0.65, 0.65], [0.95, 0.65], [0.8, 0.95]],
                            holes=[[[0.76, 0.7], [0.84, 0.7], [0.8, 0.78]]]),
        Region.from_box("H", {"goal2"}, [[0.6, 0.8], [0.3, 0.45]]),
    ])


@st.composite
def maps_2d(draw) -> RegionMap:
    """Random 2-D maps: a 3×3 grid of cells over D, each empty or holding a box (whole cell, so regions share
    boundaries, or inset), a triangle, or a square with a square hole; random labels; random D and x0."""
    # Cell sizes are binary fractions, so regions of neighbouring cells share their boundary exactly (a
    # one-ulp sliver of free space between them would make the edge across it a three-region case).
    lo = np.array([draw(st.sampled_from([0.0, -1.0])), draw(st.sampled_from([0.0, 2.0]))])
    size = np.array([draw(st.sampled_from([1.5, 3.0])), draw(st.sampled_from([0.75, 1.5]))])
    cell = size / 3
    regions = []
    for cx in range(3):
        for cy in range(3):
            kind = draw(st.sampled_from(["none", "none", "full", "inset", "triangle", "holed"]))
            if kind == "none":
                continue
            a = lo + cell * (cx, cy)
            labels = set(draw(st.sampled_from(LABELS)))
            name = f"R{len(regions)}"
            f = [draw(st.floats(0.05, 0.4)) for _ in range(4)]
            inner_lo, inner_hi = a + cell * (f[0], f[1]), a + cell * (1 - f[2], 1 - f[3])
            if kind == "full":
                regions.append(Region.from_box(name, labels, np.stack([a, a + cell], axis=1)))
            elif kind == "inset":
                regions.append(Region.from_box(name, labels, np.stack([inner_lo, inner_hi], axis=1)))
            elif kind == "triangle":
                apex = draw(st.floats(0.0, 1.0))
                top = (inner_lo[0] + apex * (inner_hi[0] - inner_lo[0]), inner_hi[1])
                tri = [inner_lo, (inner_hi[0], inner_lo[1]), top]
                regions.append(Region.from_polygon(name, labels, tri))
            else:
                shell = a + cell * np.array([[0.1, 0.1], [0.9, 0.1], [0.9, 0.9], [0.1, 0.9]])
                hole = a + cell * np.array([[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]])
                regions.append(Region.from_polygon(name, labels, shell, holes=[hole]))
    initial = lo + size * np.array([draw(st.floats(0.0, 1.0)), draw(st.floats(0.0, 1.0))])
    return RegionMap(bounds=np.stack([lo, lo + size], axis=1), initial=initial, regions=tuple(regions))


@st.composite
def maps_3d(draw) -> RegionMap:
    """Random 3-D box maps on a 2×2×2 grid of cells (whole-cell boxes share faces)."""
    regions = []
    for corner in np.ndindex(2, 2, 2):
        kind = draw(st.sampled_from(["none", "full", "inset"]))
        if kind == "none":
            continue
        a = 0.5 * np.array(corner, dtype=float)
        margin = draw(st.floats(0.05, 0.2)) if kind == "inset" else 0.0
        box = np.stack([a + margin, a + 0.5 - margin], axis=1)
        regions.append(Region.from_box(f"R{len(regions)}", set(draw(st.sampled_from(LABELS))), box))
    initial = np.array([draw(st.floats(0.0, 1.0)) for _ in range(3)])
    return unit_map(regions, initial=initial, bounds=[[0.0, 1.0]] * 3)


def assert_roadmap_invariants(ts: TransitionSystem, region_map: RegionMap) -> None:
    np.testing.assert_array_equal(ts.points[0], region_map.initial)
    e = ts.edges
    assert e.dtype.kind == "i" and e.shape[1] == 2
    assert (e[:, 0] < e[:, 1]).all()  # i < j, so no self-loops
    assert len(np.unique(e, axis=0)) == len(e)
    np.testing.assert_array_equal(e, e[np.lexsort((e[:, 1], e[:, 0]))])
    b = region_map.bounds
    assert ((ts.points >= b[:, 0]) & (ts.points <= b[:, 1])).all()
    assert ts.labels == region_map.label(ts.points)
    assert set(ts.label_sets) == set(ts.labels)  # only the label sets that occur
    assert ts.propositions == region_map.propositions


# -- the edge set is exactly Algorithm 1's ----------------------------------------------------------------


@SETTINGS
@given(region_map=maps_2d(), samples=st.integers(5, 45), radius=st.floats(0.1, 0.6),
       seed=st.integers(0, 2**32))
def test_edges_equal_brute_force_on_random_2d_maps(region_map, samples, radius, seed):
    radius *= float(np.min(region_map.bounds[:, 1] - region_map.bounds[:, 0]))
    ts = build_roadmap(region_map, samples, radius, seed=seed)
    assert ts.num_states == samples + 1
    assert_roadmap_invariants(ts, region_map)
    np.testing.assert_array_equal(ts.edges, brute_force_edges(region_map, ts.points, radius))


@SETTINGS
@given(region_map=maps_3d(), samples=st.integers(5, 40), radius=st.floats(0.15, 0.7),
       seed=st.integers(0, 2**32))
def test_edges_equal_brute_force_on_random_3d_box_maps(region_map, samples, radius, seed):
    ts = build_roadmap(region_map, samples, radius, seed=seed)
    assert ts.points.shape == (samples + 1, 3)
    assert_roadmap_invariants(ts, region_map)
    np.testing.assert_array_equal(ts.edges, brute_force_edges(region_map, ts.points, radius))


@SETTINGS
@given(region_map=maps_2d(), batches=st.lists(st.integers(0, 15), min_size=2, max_size=4),
       seed=st.integers(0, 1000))
def test_growing_in_batches_checks_new_pairs_only_and_stays_exact(region_map, batches, seed):
    radius = 0.3 * float(np.min(region_map.bounds[:, 1] - region_map.bounds[:, 0]))
    with RoadmapBuilder(region_map, radius, seed=seed) as builder:
        checked = 0
        for count in batches:
            before = builder.num_vertices
            new = builder.add_samples(count)
            np.testing.assert_array_equal(new, np.arange(before, before + count))
            checked = builder.stats["candidate_pairs"]
        extra = builder.points[1:4] * 0.5 + region_map.bounds[:, 0] * 0.5  # points of D, via add_points
        builder.add_points(extra)
        ts = builder.transition_system()
    assert_roadmap_invariants(ts, region_map)
    np.testing.assert_array_equal(ts.edges, brute_force_edges(region_map, ts.points, radius))
    # Each unordered pair was a candidate at most once over all batches.
    n = ts.num_states
    assert builder.stats["candidate_pairs"] <= n * (n - 1) // 2
    assert checked <= builder.stats["candidate_pairs"]
    # The same points in one batch give the same edges.
    with RoadmapBuilder(region_map, radius) as one_shot:
        one_shot.add_points(ts.points[1:])
        np.testing.assert_array_equal(one_shot.edges, ts.edges)


def _screened_and_full(region_map, samples, radius, seed, **kw):
    """The roadmap built with the screen of pairs far from every boundary on every batch, and without it."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(prm, "_CLEAR_MIN_PAIRS", 0)
        screened = build_roadmap(region_map, samples, radius, seed=seed, **kw)
        patch.setattr(prm, "_CLEAR_MIN_PAIRS", 2**62)
        full = build_roadmap(region_map, samples, radius, seed=seed, **kw)
    return screened, full


@SETTINGS
@given(region_map=maps_2d(), samples=st.integers(50, 300), radius=st.floats(0.02, 0.2),
       seed=st.integers(0, 2**32))
def test_pairs_far_from_every_boundary_skip_the_test_and_give_the_same_edges(region_map, samples, radius,
                                                                            seed):
    radius *= float(np.min(region_map.bounds[:, 1] - region_map.bounds[:, 0]))
    screened, full = _screened_and_full(region_map, samples, radius, seed)
    np.testing.assert_array_equal(screened.edges, full.edges)
    assert_roadmap_invariants(screened, region_map)


def test_the_screen_clears_most_pairs_of_a_dense_roadmap_and_keeps_its_edges(fig1):
    screened, full = _screened_and_full(fig1, 3000, 0.03, 5)
    flags = fig1.clear_of_boundaries(screened.points, 0.03 * (1 + 1e-9))
    e = screened.edges
    assert (flags[e[:, 0]] | flags[e[:, 1]]).mean() > 0.5  # the screen is in use, not vacuous
    np.testing.assert_array_equal(screened.edges, full.edges)


@pytest.mark.parametrize("robot", ["dubins", "reeds-shepp"])
def test_screened_car_roadmaps_equal_the_full_test_lengths_included(fig1, robot):
    screened, full = _screened_and_full(fig1, 1500, 0.06, 2, robot=robot, turning_radius=0.01)
    assert len(full.edges) > 1000
    np.testing.assert_array_equal(screened.edges, full.edges)
    np.testing.assert_array_equal(screened.edge_lengths, full.edge_lengths)
    flags = fig1.clear_of_boundaries(screened.points[:, :2], 0.06)
    assert flags.any() and not flags.all()


def test_fig1_with_the_seeds_parameters_equals_brute_force(fig1):
    # [PPFM §4.4]: 100 samples, r = 0.2, on the reconstruction of Fig. 1.
    ts = build_roadmap(fig1, 100, 0.2, seed=0)
    assert ts.num_states == 101
    assert_roadmap_invariants(ts, fig1)
    np.testing.assert_array_equal(ts.edges, brute_force_edges(fig1, ts.points, 0.2))
    assert {"obstacle"} in ts.labels and {"free"} in ts.labels


def test_pairs_at_exactly_distance_r_are_decided_like_the_edge_lengths():
    # A lattice of spacing 0.1 with r = 0.1: many pairs sit at distance r up to rounding; the k-d tree must
    # not drop any pair that the norm (the one edge_lengths uses) puts within r.
    region_map = unit_map(initial=(0.0, 0.0))
    grid = np.array([[0.1 * a, 0.1 * b] for a in range(11) for b in range(11)])[1:]
    with RoadmapBuilder(region_map, 0.1) as builder:
        builder.add_points(grid)
        ts = builder.transition_system()
    expected = brute_force_edges(region_map, ts.points, 0.1)
    assert len(expected) > 150
    np.testing.assert_array_equal(ts.edges, expected)
    assert (ts.edge_lengths <= 0.1).all()


def test_prm_alone_misses_pairs_and_the_exact_pass_restores_them():
    region_map = two_region_map()
    with RoadmapBuilder(region_map, 0.2, seed=4, prm_neighbors=10) as with_prm:
        with_prm.add_samples(150)
        prm_edges = with_prm.prm_edges()
        exact = with_prm.edges
    with RoadmapBuilder(region_map, 0.2, seed=4) as without:
        without.add_samples(150)
        # PRM's connections do not draw; and without them the sampler draws the batch itself, without
        # PRM (OmplPrm.grow), the same numbers.
        np.testing.assert_array_equal(without.points, with_prm.points)
        np.testing.assert_array_equal(without.edges, exact)
    prm_set, exact_set = set(map(tuple, prm_edges.tolist())), set(map(tuple, exact.tolist()))
    assert prm_set < exact_set  # a strict subset: k = 10 nearest misses pairs within r
    assert len(exact_set - prm_set) > 50
    np.testing.assert_array_equal(exact, brute_force_edges(region_map, with_prm.points, 0.2))


def test_ompl_motion_validator_agrees_with_the_edges():
    region_map = two_region_map()
    with RoadmapBuilder(region_map, 0.25, seed=2) as builder:
        builder.add_samples(60)
        edges = set(map(tuple, builder.edges.tolist()))
        rng = np.random.default_rng(0)
        pairs = rng.integers(0, builder.num_vertices, size=(300, 2))
        pairs = pairs[pairs[:, 0] < pairs[:, 1]]
        p = builder.points
        answers = [builder.check_motion(p[i], p[j]) for i, j in pairs]
    assert answers == [(int(i), int(j)) in edges for i, j in pairs]
    assert any(answers) and not all(answers)


def test_duplicate_points_are_distinct_vertices_joined_by_an_edge():
    region_map = two_region_map()
    with RoadmapBuilder(region_map, 0.1) as builder:
        builder.add_points([region_map.initial, [0.5, 0.5], [0.5, 0.5]])
        assert builder.edges.tolist() == [[0, 1], [2, 3]]


def test_seed_example_edge_through_an_obstacle_is_rejected():
    # [PPFM Fig. 1]: u inside the ball around v, but [v, u] crosses the obstacle's boundary twice.
    region_map = unit_map([Region.from_box("R5", {"obstacle"}, [[0.45, 0.55], [0.2, 0.8]])],
                          initial=(0.4, 0.5))
    with RoadmapBuilder(region_map, 0.2) as builder:
        builder.add_points([[0.6, 0.5], [0.5, 0.5], [0.3, 0.5]])
        # 0-1 (free, through R5, free: distance 0.2 up to rounding) is not simple; 2-3 leaves R5 once.
        assert builder.edges.tolist() == [[0, 2], [0, 3], [1, 2], [2, 3]]


# -- determinism, sampling, parameters --------------------------------------------------------------------


def test_same_seed_same_roadmap_different_seed_different():
    region_map = two_region_map()
    a = build_roadmap(region_map, 80, 0.2, seed=5)
    build_roadmap(region_map, 30, 0.2, seed=9)  # other OMPL use in between must not matter
    b = build_roadmap(region_map, 80, 0.2, seed=5)
    c = build_roadmap(region_map, 80, 0.2, seed=6)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.edges, b.edges)
    assert not np.array_equal(a.points, c.points)


@pytest.mark.parametrize("bounds", [
    [[-1.0, 3.0], [2.0, 2.5]],   # fl(fl(hi - lo) + lo) = hi on both axes: draws are not re-checked
    [[-0.1, 0.3], [-3.7, 1.1]],  # that sum rounds above hi: every draw goes through the validity check
])
def test_uniform_samples_cover_d_and_stay_inside_it(bounds):
    (x_lo, x_hi), (y_lo, y_hi) = bounds
    region_map = unit_map(initial=(x_lo, y_lo), bounds=bounds)
    ts = build_roadmap(region_map, 4000, 0.05, seed=1)
    pts = ts.points[1:]
    assert ((pts >= [x_lo, y_lo]) & (pts <= [x_hi, y_hi])).all()
    # Uniform over D: each quarter of each axis gets about a quarter of the samples.
    for axis, (lo, hi) in enumerate(bounds):
        counts = np.histogram(pts[:, axis], bins=4, range=(lo, hi))[0]
        assert np.all(np.abs(counts - 1000) < 150)


def test_batch_sampler_points_reach_prm_in_order_and_are_seeded():
    region_map = two_region_map()
    drawn = []

    def corner(rng, count):
        pts = rng.uniform(0.0, 0.3, size=(count, 2))
        drawn.append(pts)
        return pts

    runs = []
    for _ in range(2):
        with RoadmapBuilder(region_map, 0.15, seed=3, sampler=corner) as builder:
            builder.add_samples(40)
            builder.add_samples(10, sampler="uniform")
            runs.append(builder.transition_system())
    np.testing.assert_array_equal(runs[0].points[1:41], drawn[0])
    np.testing.assert_array_equal(runs[0].points, runs[1].points)
    assert (runs[0].points[41:] > 0.3).any()
    assert runs[0].stats["batches"] == [{"sampler": "corner", "points": 40},
                                        {"sampler": "uniform", "points": 10}]
    np.testing.assert_array_equal(runs[0].edges, brute_force_edges(region_map, runs[0].points, 0.15))


def test_stats_record_parameters_and_stage_seconds():
    ts = build_roadmap(two_region_map(), 50, 0.2, seed=7)
    s = ts.stats
    assert (s["samples"], s["radius"], s["seed"], s["sampler"], s["vertices"]) == (50, 0.2, 7, "uniform", 51)
    assert s["edges"] == ts.num_edges and s["candidate_pairs"] >= ts.num_edges
    assert set(s["seconds"]) == {"sampling", "neighbour_search", "edge_checks", "labels", "total"}
    assert all(v >= 0 for v in s["seconds"].values())
    assert json.loads(json.dumps(s)) == s  # goes into the plan JSON as is ([spec §7])


def test_zero_samples_gives_x0_alone():
    ts = build_roadmap(two_region_map(), 0, 0.2)
    assert ts.num_states == 1 and ts.num_edges == 0 and ts.labels == [frozenset({"free"})]


@pytest.mark.parametrize("kwargs, source", [
    (dict(samples=10, radius=0.0), "radius"),
    (dict(samples=10, radius=-1.0), "radius"),
    (dict(samples=10, radius=float("nan")), "radius"),
    (dict(samples=-1, radius=0.2), "samples"),
    (dict(samples=1.5, radius=0.2), "samples"),
    (dict(samples=10, radius=0.2, seed=-3), "seed"),
    (dict(samples=10, radius=0.2, sampler="bogus"), "sampler"),
])
def test_bad_parameters_are_refused(kwargs, source):
    with pytest.raises(InputError) as info:
        build_roadmap(two_region_map(), **kwargs)
    assert info.value.source == source


def test_bad_points_are_refused_and_a_closed_builder_stops():
    builder = RoadmapBuilder(two_region_map(), 0.2)
    with pytest.raises(InputError, match="not in the bounds of D"):
        builder.add_points([[0.5, 1.5]])
    with pytest.raises(InputError, match="shape"):
        builder.add_samples(3, sampler=lambda rng, count: np.zeros((count, 3)))
    with pytest.raises(InputError, match="returned 2 points"):
        builder.add_samples(3, sampler=lambda rng, count: np.zeros((2, 2)))
    builder.add_samples(5)
    builder.close()
    assert builder.transition_system().num_states == 6  # the data outlives OMPL
    with pytest.raises(RuntimeError, match="closed"):
        builder.add_samples(1)


def test_no_output_on_stderr_from_ompl_or_nanobind(tmp_path):
    # nanobind prints "leaked ..." at exit for OMPL objects still alive; OMPL prints Info/Warning lines.
    # A builder kept in a global until exit is the hard case.
    script = tmp_path / "build.py"
    script.write_text(textwrap.dedent("""
        import numpy as np
        from ltlplan.world.regions import Region, RegionMap
        from ltlplan.roadmap.prm import RoadmapBuilder, build_roadmap

        region_map = RegionMap(bounds=np.array([[0.0, 1.0], [0.0, 1.0]]), initial=np.array([0.1, 0.1]),
                               regions=(Region.from_box("O", {"obstacle"}, [[0.3, 0.6], [0.3, 0.6]]),))
        ts = build_roadmap(region_map, 200, 0.2, seed=1)
        builder = RoadmapBuilder(region_map, 0.2, seed=2, prm_neighbors=5)
        builder.add_samples(100)
        builder.check_motion([0.1, 0.1], [0.2, 0.2])
        print(ts.num_states, builder.num_vertices)
    """))
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120,
                         cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""
    assert run.stdout == "201 101\n"


# -- drawing ---------------------------------------------------------------------------------------------


def edge_segments(ax) -> np.ndarray:
    """The (E, 2, 2) segments of the one edge collection that plot_roadmap draws."""
    (edges,) = [c for c in ax.collections if c.get_label() == "edges"]
    return np.asarray(edges.get_segments())


def test_plot_roadmap_draws_every_edge_over_the_map():
    region_map = two_region_map()
    ts = build_roadmap(region_map, 60, 0.2, seed=1)
    ax = Figure().add_subplot()
    assert plot_roadmap(ts, ax=ax) is ax
    np.testing.assert_array_equal(edge_segments(ax), ts.points[ts.edges])
    assert len(ax.patches) >= len(region_map.regions)  # the map underneath
    vertices = [c for c in ax.collections if c.get_label() == "vertices"]
    np.testing.assert_array_equal(vertices[0].get_offsets(), ts.points)
    other = Figure().add_subplot()
    assert ts.plot(ax=other, edge_alpha=1.0) is other
    np.testing.assert_array_equal(edge_segments(other), ts.points[ts.edges])


def test_plot_roadmap_without_a_map_and_in_3d():
    ts = TransitionSystem.from_arrays([[0, 0, 0], [1, 0, 2], [1, 1, 0]], [[0, 1], [1, 2]],
                                      [["a"], ["a"], ["b"]])
    ax = plot_roadmap(ts, ax=Figure().add_subplot(), show_vertices=False)
    np.testing.assert_array_equal(edge_segments(ax), ts.points[ts.edges][:, :, :2])
    assert [c.get_label() for c in ax.collections] == ["edges"]  # no vertices


# ------------------------------------------------------------------------------------ PRM*'s radius


def test_free_measure_in_2d_is_the_area_outside_obstacle_regions():
    """Obstacles touching a goal and each other: exactly their areas are blocked (maps whose regions
    overlap are refused where they are made, [spec §1])."""
    from fractions import Fraction

    from ltlplan.errors import InputError
    from ltlplan.roadmap.prm import free_measure

    region_map = unit_map([
        Region.from_box("G", {"goal1"}, [[0.0, 0.25], [0.0, 1.0]]),
        Region.from_box("O", {"obstacle"}, [[0.25, 0.375], [0.25, 0.75]]),
        Region.from_polygon("T", {"obstacle"}, [[0.5, 0.5], [1.0, 0.5], [1.0, 1.0]]),
    ])
    blocked = Fraction(1, 8) * Fraction(1, 2) + Fraction(1, 8)  # O, and the triangle
    assert free_measure(region_map) == pytest.approx(float(1 - blocked), abs=1e-12)
    assert free_measure(unit_map()) == 1.0
    with pytest.raises(InputError, match=r"regions\[1\] \(O\) overlaps regions\[0\] \(G\)"):
        unit_map([Region.from_box("G", {"goal1"}, [[0.0, 0.25], [0.0, 1.0]]),
                  Region.from_box("O", {"obstacle"}, [[0.125, 0.375], [0.25, 0.75]])])


def test_free_measure_of_touching_3d_boxes():
    from ltlplan.roadmap.prm import free_measure

    region_map = unit_map([Region.from_box("A", {"obstacle"}, [[0, 0.5], [0, 0.5], [0, 0.5]]),
                           Region.from_box("B", {"obstacle"}, [[0.5, 0.75], [0.25, 0.75], [0.25, 0.75]]),
                           Region.from_box("C", {"goal1"}, [[0.75, 1.0], [0.25, 0.75], [0.25, 0.75]])],
                          initial=(0.9, 0.9, 0.9), bounds=((0, 1), (0, 1), (0, 1)))
    assert free_measure(region_map) == pytest.approx(1 - 0.125 - 0.0625, abs=1e-12)


def test_free_measure_agrees_with_dense_sampling_on_fig1(fig1):
    from ltlplan.roadmap.prm import free_measure

    g = (np.arange(400) + 0.5) / 400
    grid = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    labels = fig1.region_labels
    share = np.mean(["obstacle" not in labels[k] for k in fig1.region_index(grid).tolist()])
    assert free_measure(fig1) == pytest.approx(share, abs=5e-3)


@pytest.mark.parametrize("samples", [0, 1, 99, 12_345])
def test_auto_radius_is_prm_star_bound_times_1_1(samples):
    """r = 1.1 · 2 (1 + 1/d)^(1/d) (μ(X_free)/ζ_d)^(1/d) (log n / n)^(1/d), n = m + 1 (d = 2: ζ_2 = π)."""
    import math

    from ltlplan.roadmap.prm import prm_star_radius

    region_map = unit_map([Region.from_box("O", {"obstacle"}, [[0.2, 0.4], [0.0, 0.5]])])
    n = max(samples + 1, 2)
    want = 1.1 * 2 * math.sqrt(1.5) * math.sqrt(0.9 / math.pi) * math.sqrt(math.log(n) / n)
    assert prm_star_radius(region_map, samples) == pytest.approx(want, rel=1e-12)
    ts = build_roadmap(region_map, min(samples, 300), "auto", seed=1)
    assert ts.stats["radius"] == prm_star_radius(region_map, min(samples, 300))
    assert np.array_equal(ts.edges, build_roadmap(region_map, min(samples, 300), ts.stats["radius"],
                                                  seed=1).edges)


def test_auto_radius_is_refused_where_it_is_undefined():
    from ltlplan.planning.planner import plan

    with pytest.raises(InputError) as info:
        build_roadmap(two_region_map(), 10, "automatic")
    assert info.value.source == "radius"
    with pytest.raises(InputError) as info:
        plan(two_region_map(), "F goal1", radius="auto", until_found=True)
    assert info.value.source == "radius"


def test_3d_point_samples_are_uniform_beyond_pi():
    """Only a pose's heading wraps at π: a 3-D point's z ∈ [π, 5] is sampled like any other value."""
    region_map = unit_map(initial=(0.5, 0.5, 0.5), bounds=((0, 1), (0, 1), (0, 5.0)))
    z = build_roadmap(region_map, 4000, 0.05, seed=0).points[1:, 2]
    share = np.mean(z >= np.pi)
    expected = (5 - np.pi) / 5
    assert abs(share - expected) < 4 * np.sqrt(expected * (1 - expected) / len(z))


@SETTINGS
@given(n=st.integers(0, 400), dim=st.integers(1, 4), radius=st.floats(1e-6, 3.0), start_share=st.floats(0, 1),
       clustered=st.booleans(), seed=st.integers(0, 2**32 - 1))
def test_grid_neighbour_search_finds_exactly_the_k_d_trees_pairs(n, dim, radius, start_share, clustered,
                                                                 seed):
    from scipy.spatial import cKDTree

    from ltlplan.motion.base import euclidean_pairs

    rng = np.random.default_rng(seed)
    points = rng.random((n, dim)) * np.array([2.0, 0.5, 1.0, 3.0][:dim])
    if clustered and n:
        points = np.round(points, 1)  # many duplicates and pairs at exactly the radius's scale
    start = int(start_share * n)
    i, j = euclidean_pairs(points, start, radius)
    assert i.shape == j.shape and ((i < j) & (j >= start)).all()
    found = set(zip(i.tolist(), j.tolist(), strict=True))
    assert len(found) == len(i)  # each pair once
    expected = {(a, b) for a, b in cKDTree(points).query_pairs(radius) if b >= start} if n else set()
    # The k-d tree and the grid compute squared distances alike; borderline pairs agree up to rounding.
    d = {p: float(np.linalg.norm(points[p[0]] - points[p[1]])) for p in found ^ expected}
    assert all(abs(v - radius) <= 1e-12 * max(1.0, radius) for v in d.values())


def test_clearing_prms_list_on_a_non_metric_space_keeps_the_same_dubins_roadmap(fig1):
    from ltlplan.motion import ompl_adapter

    # OMPL's Dubins space is not a metric, so PRM keeps its milestones in a linear list that it scans for
    # every new one; the builder clears PRM's roadmap every few dozen milestones (linear sampling time).
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ompl_adapter, "_NON_METRIC_BATCH", 2**40)  # never cleared: the quadratic original
        kept = build_roadmap(fig1, 300, 0.3, seed=4, robot="dubins", turning_radius=0.05)
    assert ompl_adapter._NON_METRIC_BATCH < 300
    with RoadmapBuilder(fig1, 0.3, seed=4, robot="dubins", turning_radius=0.05) as builder:
        assert builder._ompl is not None and builder._ompl.clear_every == ompl_adapter._NON_METRIC_BATCH
        builder.add_samples(120)
        builder.add_samples(180)
        cleared = builder.transition_system()
    np.testing.assert_array_equal(cleared.points, kept.points)
    np.testing.assert_array_equal(cleared.edges, kept.edges)
    np.testing.assert_array_equal(cleared.edge_lengths, kept.edge_lengths)
