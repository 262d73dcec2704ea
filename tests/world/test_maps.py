"""Occupancy-grid maps ([spec §8]): map_server semantics, the pixel frame, growth, precedence, the raster
re-check, bad maps, waypoints, and plans on generated maps.

Oracles: the map_server formulas written out per pixel in plain Python; GEOS distances to the cell
squares (independent of our run-length polygons); the exact simple-edge reference; dense points on the
true Minkowski sum's boundary.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import shapely
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from PIL import Image

from ltlplan import scenarios
from ltlplan.errors import InputError
from ltlplan.planning.plan import Plan
from ltlplan.planning.waypoints import waypoint_poses, waypoints_dict, waypoints_yaml
from ltlplan.roadmap.transys import TransitionSystem
from ltlplan.world.maps import QUAD_SEGS, RasterMap, cells_polygon, grow
from ltlplan.world.occupancy import FREE, OCCUPIED, UNKNOWN, classify, read_grid, read_movingai
from ltlplan.world.scenario import load_scenario


def write_map(folder, stem, pixels, *, resolution=0.5, origin=(0.0, 0.0, 0.0), negate=0,
              occupied_thresh=0.65, free_thresh=0.25, mode="trinary", suffix=".pgm", extra=None):
    """Write an image and its map_server YAML into ``folder``; return the YAML path."""
    pixels = np.asarray(pixels, dtype=np.uint8)
    Image.fromarray(pixels).save(folder / f"{stem}{suffix}")
    doc = {"image": f"{stem}{suffix}", "resolution": resolution, "origin": list(origin), "negate": negate,
           "occupied_thresh": occupied_thresh, "free_thresh": free_thresh, "mode": mode, **(extra or {})}
    path = folder / f"{stem}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def pixel_squares(grid, blocked):
    """The union of the blocked pixels' squares, one GEOS box per pixel from ``pixel_box`` (an oracle)."""
    return shapely.union_all([shapely.box(*grid.pixel_box(r, c).T.ravel()) for r, c in np.argwhere(blocked)])


def write_scenario(folder, doc, name="scenario.yaml"):
    path = folder / name
    path.write_text(yaml.safe_dump(doc))
    return path


def map_server_cell(values, mode, negate, occ_th, free_th, alpha=None):
    """map_server's rule for one pixel, written out (Nav2 map_io) with our reading of costs as unknown."""
    if mode == "raw":
        v = round(sum(values) / len(values))
        return FREE if v == 0 else OCCUPIED if v == 100 else UNKNOWN
    channels = list(values) + ([alpha] if (mode == "trinary" and alpha is not None) else [])
    v = sum(channels) / len(channels)
    occ = v / 255 if negate else (255 - v) / 255
    if mode == "scale" and alpha is not None and alpha != 255:
        return UNKNOWN
    if occ > occ_th:
        return OCCUPIED
    if occ < free_th:
        return FREE
    return UNKNOWN


# ------------------------------------------------------------------------------ map_server semantics


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
@pytest.mark.parametrize("negate", [0, 1])
def test_grey_pixels_follow_map_server(mode, negate):
    values = np.arange(256, dtype=np.uint8).reshape(16, 16)
    got = classify(values, mode, bool(negate), 0.65, 0.25)
    want = [[map_server_cell([int(v)], mode, negate, 0.65, 0.25) for v in row] for row in values]
    assert got.tolist() == want


def test_thresholds_are_strict():
    # p = (255 - v)/255: v = 51 gives p = 0.8 exactly representable comparisons against 0.8 and 0.2.
    v = np.array([[51, 204]], dtype=np.uint8)
    p = (255 - v.astype(float)) / 255
    got = classify(v, "trinary", False, float(p[0, 0]), float(p[0, 1]))
    assert got.tolist() == [[UNKNOWN, UNKNOWN]]   # p == occupied_thresh is not occupied, == free not free


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
def test_rgb_and_alpha_images(tmp_path, mode):
    rng = np.random.default_rng(1)
    rgba = rng.integers(0, 256, size=(6, 7, 4), dtype=np.uint8)
    rgba[0, :, 3] = 255
    grey_alpha = rgba[:, :, [0, 3]]
    for name, pixels in (("rgb", rgba[:, :, :3]), ("rgba", rgba), ("la", grey_alpha)):
        path = write_map(tmp_path, name, pixels, mode=mode, suffix=".png")
        grid = read_grid(path)
        for r in range(6):
            for c in range(7):
                color = [int(x) for x in rgba[r, c, :3]] if name != "la" else [int(rgba[r, c, 0])] * 3
                alpha = None if name == "rgb" else int(rgba[r, c, 3])
                assert grid.cells[r, c] == map_server_cell(color, mode, 0, 0.65, 0.25, alpha), (name, r, c)


def test_sixteen_bit_images_keep_their_precision(tmp_path):
    # p = 1 - 22938/65535 = 0.649989 and 1 - 22936/65535 = 0.650019 lie on either side of occupied_thresh
    # 0.65, closer together than one 8-bit grey step (rounded to 8 bits both would be occupied).
    values = np.array([[0, 65535, 22938, 22936, 49151]], dtype=np.uint16)
    Image.fromarray(values).save(tmp_path / "w.pgm")
    doc = {"image": "w.pgm", "resolution": 1.0, "origin": [0, 0, 0], "occupied_thresh": 0.65,
           "free_thresh": 0.25}
    (tmp_path / "w.yaml").write_text(yaml.safe_dump(doc))
    want = [map_server_cell([int(v) * 255 / 65535], "trinary", 0, 0.65, 0.25) for v in values[0]]
    assert read_grid(tmp_path / "w.yaml").cells[0].tolist() == want == [OCCUPIED, FREE, UNKNOWN, OCCUPIED,
                                                                         UNKNOWN]


def test_movingai_symbols(tmp_path):
    path = tmp_path / "m.map"
    path.write_text("type octile\nheight 3\nwidth 4\nmap\n.@OT\nWGS.\n....\n")
    grid = read_movingai(path, 2.0)
    assert grid.cells.tolist() == [[0, 1, 1, 1], [1, 0, 0, 0], [0, 0, 0, 0]]
    assert grid.bounds.tolist() == [[0.0, 8.0], [0.0, 6.0]]
    # Row 0 is the top: the '@' at row 0, column 1 covers x in [2, 4], y in [4, 6].
    assert grid.pixel_box(0, 1).tolist() == [[2.0, 4.0], [4.0, 6.0]]
    scenario = write_scenario(tmp_path, {"map": "m.map", "map_resolution": 2.0, "initial": [1.0, 1.0]})
    m = load_scenario(scenario)
    assert m.label([[3.0, 5.0]]) == [frozenset({"obstacle"})]
    assert m.label([[3.0, 3.0]]) == [frozenset({"free"})]


# ------------------------------------------------------------------------------ frame and geometry


@pytest.mark.parametrize("row, col", [(0, 0), (2, 5), (4, 1)])
def test_pixel_to_world_frame(tmp_path, row, col):
    pixels = np.full((5, 6), 254, dtype=np.uint8)
    pixels[row, col] = 0
    path = write_map(tmp_path, "one", pixels, resolution=0.25, origin=(-1.5, 2.0, 0.0))
    m = load_scenario(write_scenario(tmp_path, {"map": "one.yaml", "initial": [-1.5, 2.0]
                                                if (row, col) != (4, 0) else [0.0, 3.0]}))
    x0, y0, res, h = -1.5, 2.0, 0.25, 5
    box = [x0 + col * res, y0 + (h - 1 - row) * res, x0 + (col + 1) * res, y0 + (h - row) * res]
    assert len(m.regions) == 1 and m.regions[0].labels == {"obstacle"}
    assert list(m.regions[0].geometry.bounds) == box     # exact: vertices on the cell corners
    assert m.bounds.tolist() == [[-1.5, -1.5 + 6 * 0.25], [2.0, 2.0 + 5 * 0.25]]
    del path


def _stacked_mask() -> np.ndarray:
    """Walls and rooms: runs with the same columns in many consecutive rows (stacked into rectangles)."""
    mask = np.zeros((31, 29), dtype=bool)
    mask[:, 0:2] = mask[:, -2:] = mask[0:2, :] = mask[-2:, :] = True
    mask[2:20, 9:11] = mask[10:29, 19:21] = mask[14:16, 2:15] = True
    mask[22, 3] = mask[23, 4] = mask[5:9, 24:26] = True        # a diagonal touch, a small block
    return mask


@pytest.mark.parametrize("kind", ["random", "stacked"])
def test_cells_polygon_is_the_exact_union_of_cells(kind):
    rng = np.random.default_rng(3)
    mask = rng.random((13, 17)) < 0.4 if kind == "random" else _stacked_mask()
    poly = cells_polygon(mask)
    h = mask.shape[0]
    squares = shapely.union_all([shapely.box(c, h - 1 - r, c + 1, h - r) for r, c in np.argwhere(mask)])
    assert poly.symmetric_difference(squares).area == 0.0
    coords = shapely.get_coordinates(poly)
    assert np.all(coords == np.round(coords))
    # Collinear vertices are merged: no vertex lies on the straight line through its neighbours.
    for part in shapely.get_parts(poly):
        for ring in [part.exterior, *part.interiors]:
            pts = np.asarray(ring.coords)[:-1]
            a, b, c = np.roll(pts, 1, axis=0), pts, np.roll(pts, -1, axis=0)
            cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
            assert np.all(cross != 0)


@pytest.mark.parametrize("radius", [0.3, 1.0, 2.7])
def test_growth_contains_the_true_disk_sum_and_is_tight(radius):
    rng = np.random.default_rng(int(radius * 10))
    mask = rng.random((9, 11)) < 0.25
    cells = cells_polygon(mask)
    grown = grow(cells, radius)
    h = mask.shape[0]
    # Points on the boundary of the true sum's pieces: circles about every cell corner, offsets of edges.
    theta = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    pts = []
    for r, c in np.argwhere(mask):
        for cx, cy in ((c, h - 1 - r), (c + 1, h - 1 - r), (c, h - r), (c + 1, h - r)):
            pts.append(np.column_stack([cx + radius * np.cos(theta), cy + radius * np.sin(theta)]))
        s = np.linspace(0, 1, 9)
        pts.append(np.column_stack([c + s, np.full(9, h - r + radius)]))
        pts.append(np.column_stack([c + s, np.full(9, h - 1 - r - radius)]))
        pts.append(np.column_stack([np.full(9, c - radius), h - 1 - r + s]))
        pts.append(np.column_stack([np.full(9, c + 1 + radius), h - 1 - r + s]))
    pts = np.concatenate(pts)
    assert np.all(shapely.covers(grown, shapely.points(pts)))
    # Tight: every vertex of the grown polygon is at most the chord factor beyond the radius.
    vertices = shapely.points(shapely.get_coordinates(grown))
    bound = radius / math.cos(math.pi / (4 * QUAD_SEGS)) * (1 + 1e-6) + 1e-6
    assert np.max(shapely.distance(cells, vertices)) <= bound
    assert np.min(shapely.distance(cells, vertices)) >= radius


# ------------------------------------------------------------------------------ precedence


@pytest.fixture
def layered(tmp_path):
    """A 12 × 8 map: a wall block, a mask overlapping it, two zones overlapping the mask and the wall."""
    pixels = np.full((8, 12), 254, dtype=np.uint8)
    pixels[2:4, 5:7] = 0                       # obstacle: x in [2.5, 3.5], y in [2, 3]
    mask = np.full((8, 12), 254, dtype=np.uint8)
    mask[1:5, 3:8] = 0                         # keepout: x in [1.5, 4], y in [1.5, 3.5]
    write_map(tmp_path, "base", pixels)
    write_map(tmp_path, "keep", mask)
    doc = {"map": "base.yaml", "robot_radius": 0.2, "initial": [0.2, 0.2],
           "masks": [{"map": "keep.yaml", "label": "keepout"}],
           "regions": [{"name": "Z", "labels": ["zone"], "box": [[3.0, 5.0], [0.5, 3.0]]},
                       {"name": "W", "labels": ["work"], "polygon": [[0.5, 3.5], [2.0, 3.5], [2.0, 3.9]]}]}
    return load_scenario(write_scenario(tmp_path, doc))


def test_precedence_obstacle_then_masks_then_zones(layered):
    rng = np.random.default_rng(0)
    pts = rng.uniform([0, 0], [6, 4], size=(4000, 2))
    obstacle = grow(shapely.box(2.5, 2.0, 3.5, 3.0), 0.2)
    keep = grow(shapely.box(1.5, 1.5, 4.0, 3.5), 0.2)       # a keepout mask grows like the walls
    zone = shapely.box(3.0, 0.5, 5.0, 3.0)
    work = shapely.Polygon([[0.5, 3.5], [2.0, 3.5], [2.0, 3.9]])
    want = []
    for x, y in pts:
        if obstacle.covers(shapely.Point(x, y)):
            want.append({"obstacle"})
        elif keep.covers(shapely.Point(x, y)):
            want.append({"keepout"})
        elif zone.covers(shapely.Point(x, y)):
            want.append({"zone"})
        elif work.covers(shapely.Point(x, y)):
            want.append({"work"})
        else:
            want.append({"free"})
    # Points within 1e-9 of a boundary may go either way by the file-order rule; skip them.
    edges = shapely.union_all([shapely.boundary(g) for g in (obstacle, keep, zone, work)])
    clear = shapely.distance(edges, shapely.points(pts)) > 1e-9
    got = layered.label(pts)
    assert [set(g) for g, c in zip(got, clear, strict=True) if c] == [w for w, c in zip(want, clear,
                                                                                          strict=True) if c]


def test_derived_regions_are_interior_disjoint(layered):
    geoms = [r.geometry for r in layered.regions]
    for i in range(len(geoms)):
        for j in range(i):
            assert shapely.intersection(geoms[i], geoms[j]).area <= 1e-12
    assert layered.raster is not None


def test_batch_agrees_with_the_exact_reference_on_a_map(layered):
    rng = np.random.default_rng(5)
    P = rng.uniform([0, 0], [6, 4], size=(400, 2))
    Q = np.clip(P + rng.normal(0, 0.8, size=P.shape), [0, 0], [6, 4])
    batch = layered._edge_rule.simple_edges(P, Q, exact_fallback=False)
    exact = [layered.is_simple_edge(p, q) for p, q in zip(P, Q, strict=True)]
    assert batch.tolist() == exact


def test_built_in_depot_loads():
    assert "depot" in scenarios.available()
    m = scenarios.depot()
    assert {"obstacle", "keepout", "dock_a", "dock_b", "charger"} <= set(m.propositions)
    assert m.raster is not None and m.raster.blocked.shape == (307, 604)
    assert m.label([m.initial]) == [frozenset({"free"})]


# ------------------------------------------------------------------------------ raster re-check


def test_raster_matches_geos_distances():
    rng = np.random.default_rng(2)
    blocked = rng.random((10, 10)) < 0.15
    from ltlplan.world.occupancy import OccupancyGrid

    grid = OccupancyGrid(blocked.astype(np.uint8), 0.5, (1.0, -2.0), np.zeros((10, 10), np.uint8), "g")
    radius = 0.3
    raster = RasterMap(grid, blocked, radius)
    squares = pixel_squares(grid, blocked)
    P = rng.uniform([1, -2], [6, 3], size=(500, 2))
    Q = np.clip(P + rng.normal(0, 0.7, size=P.shape), [1, -2], [6, 3])
    lines = shapely.linestrings(np.stack([P, Q], axis=1))
    dist = shapely.distance(lines, squares)
    decided = np.abs(dist - radius) > 1e-9
    assert np.array_equal(raster.collisions(P, Q)[decided], (dist < radius)[decided])


def _hand_plan(region_map, points):
    points = np.asarray(points, dtype=float)
    n = len(points)
    edges = np.array([[i, i + 1] for i in range(n - 1)] + [[1, n - 1]])
    ts = TransitionSystem.from_region_indices(points, np.unique(np.sort(edges, axis=1), axis=0), region_map)
    walk = np.concatenate([np.arange(n), [1]])
    cost = float(np.linalg.norm(np.diff(points[walk], axis=0), axis=1).sum())
    return Plan(found=True, formula="G !obstacle", prefix_states=np.array([0]),
                cycle_states=np.arange(1, n), cost=cost, optimal=True, lower_bound=cost,
                transition_system=ts, radius=10.0)


def test_raster_recheck_catches_a_grazing_plan(tmp_path):
    pixels = np.full((4, 4), 254, dtype=np.uint8)
    pixels[1, 2] = 0                              # the cell [2, 3] × [2, 3]
    write_map(tmp_path, "g", pixels, resolution=1.0)
    m = load_scenario(write_scenario(tmp_path, {"map": "g.yaml", "robot_radius": 0.5, "initial": [3.8, 0.2]}))
    # Step 1 passes the cell's corner (3, 3) at distance 0.4 < 0.5, outside the cell itself.
    d = 6 + 0.4 * math.sqrt(2)
    grazing = [[3.8, 0.2], [3.8, d - 3.8], [d - 3.8, 3.8], [3.8, 3.8]]
    assert not _hand_plan(m, grazing).verify(strict=False).passed["simple"]
    # Fool the polygon check (a map without its regions): the pixels still catch the step.
    fooled = dataclasses.replace(m, regions=())
    check = _hand_plan(fooled, grazing).verify(strict=False)
    assert check.passed["simple"] and not check.passed["raster"]
    assert any("raster: step 1" in f for f in check.failures)
    safe = [[3.8, 0.2], [3.8, 3.8], [0.2, 3.8]]
    assert _hand_plan(m, safe).verify(strict=False).ok


def test_raster_recheck_accepts_a_plan_that_visits_the_obstacle_when_the_formula_allows_it():
    """[spec §8]: a plan is collision-free exactly when it never visits the obstacle label; a formula
    without ``G !obstacle`` may visit it, and the pixel re-check must not reject the steps that say so
    in their word (it rejected every such plan: "raster: step 3 (56 -> 71)")."""
    from ltlplan.planning.planner import plan

    p = plan("depot", "G F dock_b", samples=300, radius="auto", seed=0)
    ts = p.transition_system
    walk = np.concatenate([p.prefix_states, p.cycle_states])
    assert any("obstacle" in ts.label_sets[k] for k in ts.label_index[walk])   # the case in question
    check = p.verify(strict=False)
    assert check.ok, check.failures
    assert check.passed["raster"]


# ------------------------------------------------------------------------------ bad maps


def _bad(tmp_path, doc_edit=None, yaml_edit=None, image=None):
    pixels = np.full((4, 6), 254, dtype=np.uint8)
    pixels[0, 0] = 0
    write_map(tmp_path, "base", pixels)
    if yaml_edit:
        doc = yaml.safe_load((tmp_path / "base.yaml").read_text())
        doc.update(yaml_edit)
        for key in [k for k, v in doc.items() if v is None]:
            del doc[key]
        (tmp_path / "base.yaml").write_text(yaml.safe_dump(doc))
    if image is not None:
        (tmp_path / "base.pgm").write_bytes(image)
    doc = {"map": "base.yaml", "initial": [2.0, 1.0]}
    doc.update(doc_edit or {})
    return write_scenario(tmp_path, doc, "bad.yaml")


@pytest.mark.parametrize("kind, kwargs, entry", [
    ("missing image", {"yaml_edit": {"image": "nowhere.pgm"}}, "image"),
    ("unreadable pixels", {"image": b"P5 garbage"}, "image"),
    ("occupied_thresh > 1", {"yaml_edit": {"occupied_thresh": 1.5}}, "occupied_thresh"),
    ("free_thresh < 0", {"yaml_edit": {"free_thresh": -0.1}}, "free_thresh"),
    ("free >= occupied", {"yaml_edit": {"free_thresh": 0.7}}, "free_thresh"),
    ("origin yaw", {"yaml_edit": {"origin": [0.0, 0.0, 0.3]}}, r"origin\[2\]"),
    ("unknown mode", {"yaml_edit": {"mode": "fancy"}}, "mode"),
    ("missing resolution", {"yaml_edit": {"resolution": None}}, "resolution"),
    ("missing map file", {"doc_edit": {"map": "absent.yaml"}}, "map"),
    ("x0 in the obstacle", {"doc_edit": {"initial": [0.2, 1.8]}}, "initial"),
    ("x0 in the grown obstacle", {"doc_edit": {"initial": [0.7, 1.8], "robot_radius": 0.3}}, "initial"),
    ("x0 outside", {"doc_edit": {"initial": [9.0, 1.0]}}, "initial"),
    ("bounds with map", {"doc_edit": {"bounds": [[0, 1], [0, 1]]}}, "bounds"),
    ("negative radius", {"doc_edit": {"robot_radius": -1}}, "robot_radius"),
    ("bad unknown", {"doc_edit": {"unknown": "maybe"}}, "unknown"),
    ("zone outside", {"doc_edit": {"regions": [{"name": "Z", "labels": ["z"], "box": [[2, 9], [0, 1]]}]}},
     r"regions\[0\] \(Z\)"),
])
def test_bad_maps_are_refused(tmp_path, kind, kwargs, entry):
    path = _bad(tmp_path, **kwargs)
    with pytest.raises(InputError, match=rf"bad\.yaml: (map: )?.*{entry}") as info:
        load_scenario(path)
    assert "\n" not in str(info.value), kind


@pytest.mark.parametrize("shape, resolution, origin", [((4, 7), 0.5, (0, 0, 0)), ((4, 6), 0.25, (0, 0, 0)),
                                                       ((4, 6), 0.5, (1.0, 0, 0))])
def test_masks_of_another_frame_are_refused(tmp_path, shape, resolution, origin):
    write_map(tmp_path, "other", np.zeros(shape, np.uint8), resolution=resolution, origin=origin)
    path = _bad(tmp_path, {"masks": [{"map": "other.yaml", "label": "keepout"}]})
    with pytest.raises(InputError, match=r"bad\.yaml: masks\[0\]: mask .*other\.yaml.* grid frame"):
        load_scenario(path)


def test_bad_mask_label_and_movingai_symbol(tmp_path):
    write_map(tmp_path, "m", np.zeros((4, 6), np.uint8))
    with pytest.raises(InputError, match=r"masks\[0\]: label"):
        load_scenario(_bad(tmp_path, {"masks": [{"map": "m.yaml", "label": "Gate"}]}))
    (tmp_path / "x.map").write_text("type octile\nheight 1\nwidth 2\nmap\n.?\n")
    with pytest.raises(InputError, match=r"map: .*x\.map: line 5, column 2: unknown symbol"):
        load_scenario(write_scenario(tmp_path, {"map": "x.map", "initial": [0.5, 0.5]}))


# ------------------------------------------------------------------------------ plans and waypoints


@pytest.fixture
def corridor(tmp_path):
    """A 40 × 20 px room at 0.1 m with a wall in the middle that has a gap; goals left and right."""
    pixels = np.full((20, 40), 254, dtype=np.uint8)
    pixels[:, 19:21] = 0
    pixels[8:12, 19:21] = 254                     # the gap: y in [0.8, 1.2]
    pixels[0, :] = pixels[-1, :] = 205            # unknown border rows: obstacles by default
    write_map(tmp_path, "room", pixels, resolution=0.1)
    doc = {"map": "room.yaml", "robot_radius": 0.1, "initial": [0.5, 1.0],
           "regions": [{"name": "A", "labels": ["a"], "box": [[0.2, 0.6], [0.3, 0.7]]},
                       {"name": "B", "labels": ["b"], "box": [[3.4, 3.8], [1.3, 1.7]]}]}
    return load_scenario(write_scenario(tmp_path, doc))


def test_end_to_end_plan_on_a_generated_map_verifies(corridor):
    from ltlplan.planning.planner import plan

    p = plan(corridor, "G !obstacle & G F a & G F b", samples=1500, radius=0.25, seed=1)
    assert p.found
    check = p.verify()
    assert check.passed["raster"] and check.passed["simple"]
    # Every walked segment keeps the disk clear of the wall pixels (GEOS distance, independent).
    steps = p.walked_steps()
    pts = p.transition_system.points
    walls = pixel_squares(corridor.raster.grid, corridor.raster.blocked)
    lines = shapely.linestrings(np.stack([pts[steps[:, 0]], pts[steps[:, 1]]], axis=1))
    assert np.all(shapely.distance(lines, walls) >= 0.1)


def test_waypoints_follow_the_plan(corridor):
    from ltlplan.planning.planner import plan

    p = plan(corridor, "G !obstacle & G F a & G F b", samples=800, radius=0.3, seed=0)
    poses = waypoint_poses(p)
    walk = np.concatenate([p.prefix_states, p.cycle_states, p.cycle_states[:1]])
    assert poses.shape == (len(walk), 3)
    xy = p.transition_system.points[walk]
    assert np.array_equal(poses[:, :2], xy)
    step = np.diff(xy, axis=0)
    moving = np.any(step != 0, axis=1)
    assert np.allclose(poses[:-1][moving, 2], np.arctan2(step[moving, 1], step[moving, 0]))
    doc = yaml.safe_load(waypoints_yaml(p))
    assert doc == waypoints_dict(p)
    assert doc["frame_id"] == "map"
    for pose, (_, _, yaw) in zip(doc["poses"], poses, strict=True):
        q = pose["pose"]["orientation"]
        assert pose["header"]["frame_id"] == "map" and pose["pose"]["position"]["z"] == 0.0
        assert math.isclose(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2, 1.0)
        assert math.isclose(math.atan2(2 * q["w"] * q["z"], 1 - 2 * q["z"] ** 2), yaw, abs_tol=1e-12)


def test_plot_draws_the_map_image(corridor):
    import matplotlib

    matplotlib.use("Agg")
    from ltlplan.viz.regions import plot_region_map

    ax = plot_region_map(corridor)
    assert len(ax.images) == 1 and ax.images[0].get_array().shape == (20, 40)


def test_grid_mdp_on_a_map(corridor):
    import ltlplan as lp

    mdp = lp.grid_mdp(corridor, cell=0.1)
    assert mdp.shape == (40, 20)
    # Cells are the map's cells. A cell is an obstacle when it overlaps the grown obstacle: within the
    # radius of a blocked pixel, or at exactly the radius (the growth's ~2 % margin reaches into it);
    # cells farther than the margin never are. GEOS distances to the blocked pixels decide it.
    raster = corridor.raster
    walls = pixel_squares(raster.grid, raster.blocked)
    centers = mdp.cell_centers
    lo, hi = centers - 0.05, centers + 0.05
    cells = shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])
    touching = shapely.distance(cells, walls) <= 0.1 / math.cos(math.pi / (4 * QUAD_SEGS)) * (1 + 1e-6)
    assert np.array_equal(mdp.has_label("obstacle"), touching)


def test_region_index_table_agrees_with_the_direct_test():
    m = scenarios.depot()
    rng = np.random.default_rng(4)
    pts = [rng.uniform(m.bounds[:, 0], m.bounds[:, 1], size=(20000, 2))]
    # Vertices and edge midpoints of the regions: on boundaries, where the file order decides.
    verts = shapely.get_coordinates([r.geometry for r in m.regions])
    pts += [verts, (verts[:-1] + verts[1:]) / 2]
    pts = np.concatenate(pts)
    assert len(m.regions) >= 16 and m.region_index(pts).tolist() == m._region_index_direct(pts).tolist()


def test_a_map_too_far_out_is_refused(tmp_path):
    path = _bad(tmp_path, yaml_edit={"origin": [1e12, 0.0, 0.0]})
    with pytest.raises(InputError, match=r"bad\.yaml: map: the map's extent .* exceeds the limit"):
        load_scenario(path)


def test_movingai_map_with_a_map_server_mask(tmp_path):
    (tmp_path / "m.map").write_text("type octile\nheight 2\nwidth 4\nmap\n@...\n....\n")
    mask = np.full((2, 4), 254, dtype=np.uint8)
    mask[1, 3] = 0
    write_map(tmp_path, "k", mask, resolution=0.5)
    doc = {"map": "m.map", "map_resolution": 0.5, "initial": [1.0, 0.2],
           "masks": [{"map": "k.yaml", "label": "keepout"}]}
    m = load_scenario(write_scenario(tmp_path, doc))
    assert m.label([[1.75, 0.25], [0.25, 0.75], [1.0, 0.75]]) == [
        frozenset({"keepout"}), frozenset({"obstacle"}), frozenset({"free"})]


# ------------------------------------------------------------------------------ properties


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 10_000), radius=st.sampled_from([0.0, 0.15, 0.35]))
# A grown keepout mask leaves a sliver wedged against an edge it shares exactly with the grown walls; a
# segment through the shared edge's crossing touched three regions, which the batch rule once missed.
@example(seed=4632, radius=0.35)
def test_random_maps_batch_exact_and_raster_agree(tmp_path_factory, seed, radius):
    """On random small maps with a mask: the batch rule equals the exact reference (segments between
    random points and pixel corners), and every simple segment between points outside the obstacle keeps
    the disk off the obstacle pixels (the raster check)."""
    folder = tmp_path_factory.mktemp("m")
    rng = np.random.default_rng(seed)
    pixels = np.where(rng.random((6, 8)) < 0.2, 0, 254).astype(np.uint8)
    mask = np.where(rng.random((6, 8)) < 0.3, 0, 254).astype(np.uint8)
    pixels[5, 0] = 254                                   # x0's cell stays free
    write_map(folder, "b", pixels)
    write_map(folder, "k", mask)
    doc = {"map": "b.yaml", "robot_radius": radius, "initial": [0.0, 0.0],
           "masks": [{"map": "k.yaml", "label": "keepout"}]}
    try:
        m = load_scenario(write_scenario(folder, doc))
    except InputError as exc:
        assert "inside the obstacle region" in str(exc)  # x0 grown over by a neighbour: a fair refusal
        return
    corners = np.stack(np.meshgrid(np.arange(9) * 0.5, np.arange(7) * 0.5), axis=-1).reshape(-1, 2)
    pts = np.concatenate([rng.uniform([0, 0], [4, 3], size=(60, 2)), corners[rng.integers(0, 63, 30)]])
    i, j = rng.integers(0, len(pts), size=(2, 150))
    P, Q = pts[i], pts[j]
    batch = m.simple_edges(P, Q)
    exact = np.array([m.is_simple_edge(p, q) for p, q in zip(P, Q, strict=True)])
    assert batch.tolist() == exact.tolist()
    clear = np.array([lab != frozenset({"obstacle"}) for lab in m.label(P)]) & \
        np.array([lab != frozenset({"obstacle"}) for lab in m.label(Q)])
    assert not np.any(m.raster.collisions(P[batch & clear], Q[batch & clear]))


# ------------------------------------------------------------------------------ QA regressions


def test_map_yaml_reads_yaml12_exponents_and_refuses_quoted_numbers(tmp_path):
    # ROS's yaml-cpp reads 1e-1 (no dot) as a number; so do we, in map YAMLs and scenarios alike.
    pixels = np.full((4, 6), 254, dtype=np.uint8)
    write_map(tmp_path, "m", pixels)
    text = (tmp_path / "m.yaml").read_text().replace("resolution: 0.5", "resolution: 5e-1")
    text = text.replace("- 0.0\n- 0.0\n- 0.0", "- 1E0\n- -2e+0\n- 0")
    (tmp_path / "m.yaml").write_text(text)
    grid = read_grid(tmp_path / "m.yaml")
    assert grid.resolution == 0.5 and grid.origin == (1.0, -2.0)
    # A quoted number is text, refused naming the entry.
    (tmp_path / "m.yaml").write_text(text.replace("resolution: 5e-1", "resolution: '0.5'"))
    with pytest.raises(InputError, match=r"m\.yaml: resolution: expected a number, got '0\.5' \(quoted"):
        read_grid(tmp_path / "m.yaml")
    # A huge origin is a number, and the map's extent is then refused as unusable, not an internal error.
    (tmp_path / "m.yaml").write_text(text.replace("- 1E0", "- 1e20"))
    with pytest.raises(InputError, match=r"bad\.yaml: map: the map's extent .* unusable"):
        load_scenario(write_scenario(tmp_path, {"map": "m.yaml", "initial": [0.5, 0.5]}, "bad.yaml"))


@pytest.mark.parametrize("edit, entry", [
    ({"resolution": 10 ** 400}, "resolution: the number is too large"),
    ({"origin": [0, 10 ** 400, 0]}, r"origin\[1\]: the number is too large"),
    ({"image": "."}, r"image: image file '\.' is not a regular file \(a directory\)"),
    ({"image": "/dev/zero"}, r"image: image file '/dev/zero' is not a regular file \(a character device\)"),
    ({"origin": json.loads("[" * 40 + "]" * 40)}, "lists and mappings are nested more than 32 deep"),
])
def test_hostile_map_yaml_entries(tmp_path, edit, entry):
    write_map(tmp_path, "m", np.full((4, 6), 254, dtype=np.uint8), extra=edit)
    with pytest.raises(InputError, match=rf"m\.yaml: {entry}"):
        read_grid(tmp_path / "m.yaml")


def test_map_yaml_key_that_is_a_list_and_deep_nesting_are_refused(tmp_path):
    (tmp_path / "k.yaml").write_text("? [1, 2]\n: 3\nimage: m.pgm\n")
    with pytest.raises(InputError, match=r"k\.yaml: YAML syntax error at line 1.*not a list or mapping"):
        read_grid(tmp_path / "k.yaml")
    (tmp_path / "d.yaml").write_text("image: " + "[" * 3000 + "]" * 3000 + "\n")
    with pytest.raises(InputError, match=r"d\.yaml: lists and mappings are nested more than"):
        read_grid(tmp_path / "d.yaml")


def test_movingai_huge_header_is_refused(tmp_path):
    (tmp_path / "w.map").write_text(f"type octile\nheight 1\nwidth {10 ** 30}\nmap\n..\n")
    with pytest.raises(InputError, match=r"w\.map: line 5: expected 10+ symbols, got 2"):
        read_movingai(tmp_path / "w.map")
    (tmp_path / "h.map").write_text(f"type octile\nheight {'9' * 5000}\nwidth 2\nmap\n..\n")
    with pytest.raises(InputError, match=r"h\.map: height/width: expected whole numbers"):
        read_movingai(tmp_path / "h.map")


def test_fifo_map_and_mask_are_refused(tmp_path):
    import os

    write_map(tmp_path, "m", np.full((4, 6), 254, dtype=np.uint8))
    os.mkfifo(tmp_path / "f.yaml")
    with pytest.raises(InputError, match=r"bad\.yaml: map: map file .*f\.yaml' is not a regular file \(a"):
        load_scenario(write_scenario(tmp_path, {"map": "f.yaml", "initial": [1.0, 1.0]}, "bad.yaml"))
    with pytest.raises(InputError, match=r"masks\[0\]: map: map file .* is not a regular file \(a FIFO\)"):
        load_scenario(write_scenario(tmp_path, {"map": "m.yaml", "initial": [1.0, 1.0],
                                                "masks": [{"map": "f.yaml", "label": "keep"}]}, "bad.yaml"))


@pytest.mark.parametrize("doc_edit", [{"obstacle_label": "free"}, {"free_label": "obstacle"},
                                      {"obstacle_label": "wall", "free_label": "wall"}])
def test_walls_and_free_space_need_different_labels(tmp_path, doc_edit):
    with pytest.raises(InputError, match=r"bad\.yaml: obstacle_label: .* is also the free_label"):
        load_scenario(_bad(tmp_path, doc_edit))


def test_zone_and_mask_with_no_area_keep_their_propositions(tmp_path):
    """A zone inside a wall and an empty mask: warned about, and their labels are known but never true.

    Oracles: the RegionMap's label of every point (dense sample), Spot's emptiness check through a plan
    (``F za`` has none, ``G !za`` has one) and the grid MDP's probabilities (0 and 1).
    """
    import ltlplan as lp
    from ltlplan.errors import AbstractionWarning

    pixels = np.full((8, 12), 254, dtype=np.uint8)
    pixels[2:5, 5:8] = 0                                   # a wall: x in [2.5, 4], y in [1.5, 3]
    write_map(tmp_path, "base", pixels)
    write_map(tmp_path, "blank", np.full((8, 12), 254, dtype=np.uint8))
    doc = {"map": "base.yaml", "robot_radius": 0.1, "initial": [0.5, 0.5],
           "masks": [{"map": "blank.yaml", "label": "keepout"}],
           "regions": [{"name": "ZA", "labels": ["za"], "box": [[2.8, 3.6], [1.8, 2.6]]},
                       {"name": "ZB", "labels": ["zb"], "box": [[0.2, 1.0], [3.0, 3.8]]}]}
    with pytest.warns(AbstractionWarning) as caught:
        m = load_scenario(write_scenario(tmp_path, doc))
    messages = [str(w.message) for w in caught]
    assert any("regions[0] (ZA) has no area left" in s for s in messages), messages
    assert any("masks[0] (keepout) has no area left" in s for s in messages), messages
    assert not any("ZB" in s for s in messages)
    assert {"za", "keepout", "zb", "obstacle", "free"} <= set(m.propositions)
    assert m.unused_labels == frozenset({"za", "keepout"})
    pts = np.random.default_rng(1).uniform([0, 0], [6, 4], size=(5000, 2))
    assert not any(({"za", "keepout"} & set(labels)) for labels in m.label(pts))
    assert not lp.plan(m, "F za", samples=150, radius=1.0).found
    assert lp.plan(m, "G !za & G !keepout & F zb", samples=150, radius=1.0).found
    mdp = lp.grid_mdp(m, cell=0.5)
    assert not mdp.has_label("za").any() and not mdp.has_label("keepout").any()
    assert lp.synthesize(mdp, "F za").probability == 0.0
    assert lp.synthesize(mdp, "G !keepout").probability == 1.0


def test_map_without_walls_still_knows_the_obstacle_label(tmp_path):
    import warnings

    write_map(tmp_path, "open", np.full((4, 6), 254, dtype=np.uint8))
    with warnings.catch_warnings():
        warnings.simplefilter("error")                      # no walls is no loss: nothing to warn about
        m = load_scenario(write_scenario(tmp_path, {"map": "open.yaml", "initial": [1.0, 1.0]}))
    assert m.regions == () and m.propositions == ("free", "obstacle")
    import ltlplan as lp

    assert lp.plan(m, "G !obstacle & F free", samples=20, radius=1.0).found


# ------------------------------------------------------------------------------ mask kinds


@pytest.fixture
def keepout_room(tmp_path):
    """A 40 × 20 px room at 0.1 m: no walls but unknown border rows, a keepout block in the middle with a
    free lane above and below it, a zone mask in the left half; goals left and right, radius 0.3 m."""
    pixels = np.full((20, 40), 254, dtype=np.uint8)
    pixels[0, :] = pixels[-1, :] = 205
    keep = np.full((20, 40), 254, dtype=np.uint8)
    keep[7:13, 18:22] = 0                         # keepout: x in [1.8, 2.2], y in [0.7, 1.3]
    zone = np.full((20, 40), 254, dtype=np.uint8)
    zone[5:15, 10:14] = 0                         # zone: x in [1.0, 1.4], y in [0.5, 1.5]
    write_map(tmp_path, "room", pixels, resolution=0.1)
    write_map(tmp_path, "keep", keep, resolution=0.1)
    write_map(tmp_path, "zone", zone, resolution=0.1)
    doc = {"map": "room.yaml", "robot_radius": 0.3, "initial": [0.15, 1.0],
           "masks": [{"map": "keep.yaml", "label": "keepout"},
                     {"map": "zone.yaml", "label": "slow", "kind": "zone"}],
           "regions": [{"name": "A", "labels": ["a"], "box": [[0.3, 0.6], [0.8, 1.2]]},
                       {"name": "B", "labels": ["b"], "box": [[3.4, 3.8], [0.8, 1.2]]}]}
    return load_scenario(write_scenario(tmp_path, doc))


def test_keepout_grows_by_the_radius_and_a_zone_does_not(keepout_room):
    """Points within r of a keepout pixel are ``keepout``, points beyond the growth's margin are not;
    a zone mask holds exactly on its pixels. Oracle: GEOS distances to the pixel squares."""
    m, r = keepout_room, 0.3
    assert m.keepout_labels == frozenset({"keepout"}) and m.avoid_labels == {"obstacle", "keepout"}
    rng = np.random.default_rng(4)
    pts = rng.uniform([0.0, 0.35], [4.0, 1.65], size=(6000, 2))    # clear of the grown border rows
    grid = m.raster.grid
    keep = pixel_squares(grid, m.raster.keepouts[0].cells)
    zone = shapely.box(1.0, 0.5, 1.4, 1.5)
    d_keep = shapely.distance(keep, shapely.points(pts))
    d_zone = shapely.distance(zone.boundary, shapely.points(pts))
    labels = m.label(pts)
    has = np.array(["keepout" in lab for lab in labels])
    assert has[d_keep < r - 1e-9].all() and has[d_keep < r - 1e-9].size > 100
    margin = r / math.cos(math.pi / (4 * QUAD_SEGS)) * (1 + 1e-6)
    assert not has[d_keep > margin].any()
    in_zone = np.array(["slow" in lab for lab in labels])
    inside = shapely.contains_xy(zone, pts[:, 0], pts[:, 1]) & (d_zone > 1e-9) & (d_keep > margin)
    outside = ~shapely.contains_xy(zone, pts[:, 0], pts[:, 1]) & (d_zone > 1e-9)
    assert in_zone[inside].all() and inside.sum() > 100 and not in_zone[outside].any()


def _dense_distance(plan, cells_geometry, spacing=0.002):
    """The smallest distance from the plan's walked segments, sampled every ``spacing``, to a geometry."""
    pts = plan.transition_system.points
    samples = []
    for u, v in plan.walked_steps():
        n = max(2, int(np.ceil(np.linalg.norm(pts[v] - pts[u]) / spacing)) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        samples.append(pts[u] + t * (pts[v] - pts[u]))
    dense = np.concatenate(samples)
    return float(shapely.distance(cells_geometry, shapely.points(dense)).min())


def test_a_keepout_avoiding_plan_keeps_the_whole_disk_out(keepout_room):
    """``G !keepout`` for a disk of radius r: every point of the plan (dense samples of its segments) is
    at least r from every keepout pixel, and the pixel re-check passes; ``G F keepout`` may enter."""
    from ltlplan.planning.planner import plan

    m = keepout_room
    p = plan(m, "G !obstacle & G !keepout & G F a & G F b", samples=1500, radius=0.3, seed=0)
    assert p.found
    check = p.verify()
    assert check.passed["keepout"] and check.passed["raster"]
    keep = pixel_squares(m.raster.grid, m.raster.keepouts[0].cells)
    assert _dense_distance(p, keep) >= 0.3 - 1e-9
    inside = plan(m, "G !obstacle & G F keepout & G F a", samples=1500, radius=0.3, seed=0)
    assert inside.found and inside.verify().passed["keepout"]
    walk = np.concatenate([inside.prefix_states, inside.cycle_states])
    assert any("keepout" in lab for lab in m.label(inside.transition_system.points[walk]))
    # A Dubins car: the re-check runs along each step's dense curve.
    car = plan(m, "G !obstacle & G !keepout & G F a & G F b", samples=1500, radius=0.6, seed=0,
               robot="dubins", turning_radius=0.1)
    assert car.found and car.verify().passed["keepout"]


def test_verify_rejects_a_plan_whose_labels_deny_a_touched_keepout(keepout_room):
    """A doctored plan (its map's regions removed, so every label says free) passes within r of a
    keepout pixel: the simple-edge and label checks are fooled, the pixel re-check is not."""
    fooled = dataclasses.replace(keepout_room, regions=())
    # Step 1 runs along y = 0.45, 0.25 below the keepout pixels (y >= 0.7): within r = 0.3.
    doctored = [[0.2, 1.0], [0.5, 0.45], [3.5, 0.45], [3.5, 1.0]]
    check = _hand_plan(fooled, doctored).verify(strict=False)
    assert check.passed["simple"] and check.passed["labels"] and check.passed["raster"]
    assert not check.passed["keepout"]
    assert any("keepout: step 1 (1 -> 2)" in f for f in check.failures), check.failures
    # 0.35 below the pixels, there and back: clear of the disk.
    clear = [[0.2, 1.0], [0.5, 0.3501], [3.5, 0.3501], [3.5, 0.36]]
    assert _hand_plan(fooled, clear).verify(strict=False).passed["keepout"]


def test_speed_mask_is_parsed_and_labels_nothing(tmp_path):
    """A Nav2 speed-filter mask (``mode: scale``): map_server's values 0-100, limits base + multiplier·v,
    no label, no region, no warning; the labels are those of the map without it."""
    import warnings

    pixels = np.full((4, 6), 254, dtype=np.uint8)
    pixels[0, 0] = 0
    speed = np.full((4, 6), 254, dtype=np.uint8)
    speed[1, 1:5] = [0, 127, 191, 205]
    write_map(tmp_path, "base", pixels)
    write_map(tmp_path, "speed", speed, mode="scale", occupied_thresh=1.0, free_thresh=0.0)
    doc = {"map": "base.yaml", "initial": [2.0, 1.0]}
    plain = load_scenario(write_scenario(tmp_path, doc, "plain.yaml"))
    doc["masks"] = [{"map": "speed.yaml", "kind": "speed",
                     "speed": {"type": "percent", "base": 100.0, "multiplier": -1.0}}]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = load_scenario(write_scenario(tmp_path, doc))
    assert len(m.speed_masks) == 1 and m.propositions == plain.propositions == ("free", "obstacle")
    assert [r.labels for r in m.regions] == [r.labels for r in plain.regions]
    mask = m.speed_masks[0]
    assert mask.type == "percent" and (mask.base, mask.multiplier) == (100.0, -1.0)
    assert mask.values[1, 1:5].tolist() == [100, 50, 25, 20] and mask.values[0, 0] == 0
    assert mask.limits()[1, 1:5].tolist() == [math.inf, 50.0, 75.0, 80.0]   # 0 % is no limit, as in Nav2
    assert np.isinf(mask.limits()[0]).all()


def test_built_in_depot_has_its_keepout_grown_and_its_speed_mask():
    m = scenarios.depot()
    assert m.keepout_labels == frozenset({"keepout"}) and len(m.speed_masks) == 1
    assert m.speed_masks[0].values.shape == m.raster.blocked.shape
    keep = m.raster.keepouts[0]
    assert keep.label == "keepout" and keep.outranked_by == frozenset({"obstacle"})
    # A point 0.15 m (< r = 0.2 m) right of a keepout pixel's edge, clear of the walls, is keepout.
    row, col = np.argwhere(keep.cells & ~np.roll(keep.cells, -1, axis=1) & ~m.raster.blocked)[0]
    box = m.raster.grid.pixel_box(row, col)
    probe = [box[0, 1] + 0.15, box[1].mean()]
    assert m.label([probe])[0] & {"keepout", "obstacle"}


_SPEED = {"type": "percent", "base": 100.0, "multiplier": -1.0}


@pytest.mark.parametrize("mask, entry", [
    ({"map": "m.yaml", "label": "k", "kind": "wall"},
     r"masks\[0\]: kind: expected one of keepout, zone, speed"),
    ({"map": "m.yaml", "label": "k", "colour": 1}, r"masks\[0\]: unknown key 'colour' for a keepout mask"),
    ({"map": "m.yaml", "kind": "zone"}, r"masks\[0\]: missing key 'label'"),
    ({"label": "k"}, r"masks\[0\]: missing key 'map'"),
    ({"map": "m.yaml", "kind": "speed"}, r"masks\[0\]: missing key 'speed'"),
    ({"map": "m.yaml", "kind": "speed", "label": "s", "speed": _SPEED},
     r"masks\[0\]: unknown key 'label' for a speed mask \(a speed mask labels nothing\)"),
    ({"map": "m.yaml", "kind": "speed", "speed": [100, -1]}, r"masks\[0\]: speed: expected a mapping"),
    ({"map": "m.yaml", "kind": "speed", "speed": {**_SPEED, "type": "fast"}},
     r"masks\[0\]: speed\.type: expected percent or absolute, got 'fast'"),
    ({"map": "m.yaml", "kind": "speed", "speed": {"type": "absolute", "base": 0.5}},
     r"masks\[0\]: speed: missing key 'multiplier'"),
    ({"map": "m.yaml", "kind": "speed", "speed": {**_SPEED, "base": "100"}},
     r"masks\[0\]: speed\.base: expected a number, got '100' \(quoted"),
    ({"map": "m.yaml", "kind": "speed", "speed": {**_SPEED, "multiplier": float("nan")}},
     r"masks\[0\]: speed\.multiplier: expected a finite number"),
    ({"map": "m.yaml", "kind": "speed", "speed": {**_SPEED, "offset": 1}},
     r"masks\[0\]: speed: unknown key 'offset'"),
    ("m.yaml", r"masks\[0\]: expected a mapping with keys map, label and kind"),
])
def test_bad_mask_entries_are_refused(tmp_path, mask, entry):
    write_map(tmp_path, "m", np.full((4, 6), 254, dtype=np.uint8))
    with pytest.raises(InputError, match=rf"bad\.yaml: {entry}") as info:
        load_scenario(_bad(tmp_path, {"masks": [mask]}))
    assert "\n" not in str(info.value)


def test_keepout_listed_after_a_zone_mask_is_outranked_there(tmp_path):
    """[spec §8]'s precedence: a zone mask listed first wins where both hold, and the pixel re-check
    knows it (a segment labelled with the earlier mask may pass near the keepout pixels)."""
    zone = np.full((4, 6), 254, dtype=np.uint8)
    zone[:, 3:] = 0
    keep = np.full((4, 6), 254, dtype=np.uint8)
    keep[1:3, 2:5] = 0                           # x in [1, 2.5]: partly under the zone (x >= 1.5)
    write_map(tmp_path, "base", np.full((4, 6), 254, dtype=np.uint8))
    write_map(tmp_path, "zone", zone)
    write_map(tmp_path, "keep", keep)
    doc = {"map": "base.yaml", "initial": [0.2, 0.2], "robot_radius": 0.1,
           "masks": [{"map": "zone.yaml", "label": "dock", "kind": "zone"},
                     {"map": "keep.yaml", "label": "keepout"}]}
    m = load_scenario(write_scenario(tmp_path, doc))
    assert m.raster.keepouts[0].outranked_by == frozenset({"obstacle", "dock"})
    assert m.label([[2.25, 1.0]]) == [frozenset({"dock"})]
