"""Planning on the maps robots already have: occupancy grids, masks and a disk footprint ([spec §8]).

:func:`region_map_from_map` turns an occupancy grid (:mod:`ltlplan.world.occupancy`), optional Nav2
costmap-filter masks and optional zones into an ordinary :class:`~ltlplan.world.regions.RegionMap`, so
every rule of [spec §2–§5] holds unchanged, and attaches a :class:`RasterMap` that re-checks plans
against the pixels themselves. The module is about 550 lines because the reader, its masks and the pixel
re-check share one grid frame and one growth rule, which must not drift apart.

Geometry, exactly
-----------------
The obstacle cells (occupied, and unknown unless ``unknown: free``) become polygons in integer pixel
coordinates: one rectangle per horizontal run of cells, unioned (GEOS on integer coordinates is exact),
then collinear vertices merged (``simplify(0)`` removes only points at distance 0 from the line through
their neighbours, which integer arithmetic decides exactly: no boundary moves). The pixel (row, col)
frame of [spec §8] maps pixel coordinates (X, Y) to the world point (x0 + X·res, y0 + Y·res) with
Y = H − row, so an ungrown obstacle has its vertices exactly on the cell corners the raster uses.

Growing by the robot radius, conservatively
------------------------------------------
The robot is the closed disk B_r about the planned point; it collides when the point lies in A ⊕ B_r
(A: the obstacle cells). GEOS buffers A by a distance d with straight offsets at distance d from A's
edges, reflex corners where two offsets meet, and round joins at convex corners replaced by chords: each
join's arc (radius d, angle α ≤ π/2 for a rectilinear A) is cut into ⌈α / (π/(2q))⌉ equal chords whose
end points lie on the circle (q = ``quad_segs``). A chord of angle β ≤ π/(2q) lies at distance
d·cos(β/2) ≥ d·cos(π/(4q)) from the corner. Every boundary point of the buffer is thus at distance
≥ d·cos(π/(4q)) from A, and the buffer is a closed set containing A, so it contains A ⊕ B_ρ with
ρ = d·cos(π/(4q)) (a point within ρ of A that were outside would have a boundary point between it and
A, closer than ρ). We buffer by d = r / cos(π/(4q)) · (1 + 1e-9) + 1e-9 (the two small terms cover the
rounding of GEOS and of the scaling to world units), so ρ > r: the grown region contains the true
Minkowski sum, and it exceeds it by at most d − r ≈ 2 % of r (q = 4). GEOS also simplifies its input
by removing shallow *concavities* on the buffered side before offsetting, which only enlarges the result.
``tests/world/test_maps.py`` checks both directions on sampled points of the true sum's boundary.

Keepout masks are grown the same way (the same :func:`grow`), so their label holds wherever the robot's
disk would touch a mask cell and ``G !keepout`` keeps the whole disk out; zone masks are not grown; speed
masks become no layer at all, only :class:`SpeedMask` data on the RegionMap ([spec §8]).

Precedence
----------
obstacle > masks (in order) > zones > free ([spec §8]): each lower layer has every higher layer
subtracted, so the regions of the result have pairwise disjoint interiors; obstacle pieces come first in
the region order, so a point on the grown obstacle's boundary is labelled ``{obstacle}``. The obstacle
label and the keepout labels are recorded on the RegionMap (``obstacle_label``, ``keepout_labels``) as
the labels to avoid: nothing downstream relies on a label's name.

Independent re-check
--------------------
:class:`RasterMap` decides collisions from the pixels alone, sharing no geometry with the polygons: a
segment collides when the disk swept along it overlaps an obstacle cell, i.e. its distance to a cell's
closed square is < r, or (for r = 0) it passes through a cell's interior. Running along a wall at
distance exactly r is allowed, as the closure rule of [spec §2] allows it. Keepout masks are re-checked the
same way (:meth:`RasterMap.keepout_hits`) for the segments whose end labels deny the mask: a simple segment
between two points outside a layer L and outside every layer above it lies in lower layers, from which the
grown L was subtracted, so it never enters the interior of grown L, which holds every point closer than r
to a cell of L. A segment that does come closer exposes a fault in the growth, the partition or the
simple-edge test.
"""

from __future__ import annotations

import math
import warnings
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ltlplan.errors import AbstractionWarning, InputError
from ltlplan.ragged import ranges
from ltlplan.world.inputs import check_bounds, check_regular_file, number, proposition_problem, shown
from ltlplan.world.occupancy import OCCUPIED, UNKNOWN, OccupancyGrid, read_grid
from ltlplan.world.regions import Region, RegionMap

QUAD_SEGS = 4
# (segment, cell) pairs per chunk of the raster check: bounds its temporary arrays.
_RASTER_CHUNK = 1 << 21


# The two costly pure functions of a map's reading (GEOS unions and buffers, about a second on a real
# map), memoised on their arguments' bytes: a team reads its map once per robot, each time with the same
# pixels and, mostly, the same radius. The results are immutable GEOS geometries, so sharing them is safe.
_MEMO: OrderedDict[tuple, shapely.Geometry] = OrderedDict()
_MEMO_SIZE = 16


def _memoised(key: tuple, compute: Any) -> shapely.Geometry:
    """``compute()``, or its result for the same ``key`` from an earlier call (least recently used kept)."""
    if key in _MEMO:
        _MEMO.move_to_end(key)
        return _MEMO[key]
    value = compute()
    _MEMO[key] = value
    if len(_MEMO) > _MEMO_SIZE:
        _MEMO.popitem(last=False)
    return value


def cells_polygon(mask: np.ndarray) -> shapely.Geometry:
    """The union of the closed cells of a (H, W) bool mask, in pixel coordinates (X = col, Y = H − row).

    Exact: integer coordinates, unioned and with collinear vertices merged.

    Examples
    --------
    >>> g = cells_polygon(np.array([[1, 1, 0], [0, 1, 0]], dtype=bool))
    >>> g.area, sorted(shapely.get_coordinates(g).tolist())[:3]
    (3.0, [[0.0, 1.0], [0.0, 2.0], [1.0, 0.0]])
    """
    mask = np.asarray(mask, dtype=bool)
    return _memoised(("cells", mask.shape, mask.tobytes()), lambda: _cells_polygon(mask))


def _cells_polygon(mask: np.ndarray) -> shapely.Geometry:
    h, w = mask.shape
    padded = np.zeros((h, w + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    step = np.diff(padded, axis=1)
    rows, c_start = np.nonzero(step == 1)
    c_end = np.nonzero(step == -1)[1]
    if rows.size == 0:
        return shapely.Polygon()
    # Starts and ends come row-major, so the k-th start and the k-th end bound the same run. Runs with the
    # same columns in consecutive rows are stacked into one rectangle first: the union's input shrinks by
    # the walls' lengths (a 1000² maze: 51,628 runs, 5,859 rectangles, the union 5.5× faster) and the
    # point set, hence the unioned polygon, is the same.
    order = np.lexsort((rows, c_end, c_start))
    r, a, b = rows[order], c_start[order], c_end[order]
    first = np.ones(r.size, dtype=bool)
    first[1:] = (a[1:] != a[:-1]) | (b[1:] != b[:-1]) | (r[1:] != r[:-1] + 1)
    top = np.flatnonzero(first)
    bottom = np.append(top[1:], r.size) - 1
    boxes = shapely.box(a[top].astype(float), (h - 1 - r[bottom]).astype(float),
                        b[top].astype(float), (h - r[top]).astype(float))
    union = shapely.union_all(boxes)
    return shapely.simplify(union, 0.0)


def grow(geometry: shapely.Geometry, radius: float) -> shapely.Geometry:
    """Return a polygon containing ``geometry ⊕ B_radius`` and at most ~2 % wider (module docstring).

    Examples
    --------
    >>> g = grow(shapely.box(0, 0, 1, 1), 0.5)
    >>> bool(g.covers(shapely.Point(1 + 0.5 / 2 ** 0.5, 1 + 0.5 / 2 ** 0.5)))
    True
    """
    if radius <= 0 or geometry.is_empty:
        return geometry
    d = radius / math.cos(math.pi / (4 * QUAD_SEGS)) * (1 + 1e-9) + 1e-9
    return _memoised(("grow", shapely.to_wkb(geometry), float(d)),
                     lambda: shapely.buffer(geometry, d, quad_segs=QUAD_SEGS))


def _to_world(geometry: shapely.Geometry, grid: OccupancyGrid) -> shapely.Geometry:
    x0, y0 = grid.origin
    res = grid.resolution
    return shapely.transform(geometry, lambda xy: np.column_stack([x0 + xy[:, 0] * res, y0 + xy[:, 1] * res]))


def _polygons(geometry: shapely.Geometry) -> list[shapely.Polygon]:
    parts = shapely.get_parts(geometry)
    return [p for p in parts if isinstance(p, shapely.Polygon) and p.area > 0.0]


@dataclass(frozen=True, eq=False)
class KeepoutCells:
    """The occupied cells of one keepout mask, for the pixel re-check of :meth:`RasterMap.keepout_hits`.

    Attributes
    ----------
    label
        The mask's label.
    cells
        (H, W) bool: the mask's occupied cells, in the map's grid frame.
    outranked_by
        The labels of the layers above this mask (the obstacle label, the masks listed before it,
        [spec §8]): where one of them holds, the point is not labelled ``label`` even inside the grown mask.
    """

    label: str
    cells: np.ndarray
    outranked_by: frozenset[str] = frozenset()


@dataclass(frozen=True, eq=False)
class RasterMap:
    """Collision check from the pixels themselves ([spec §8]), attached to a map's RegionMap as ``raster``.

    Attributes
    ----------
    grid
        The occupancy grid (its image is drawn as a plot's background).
    blocked
        (H, W) bool: the obstacle cells (occupied, and unknown unless counted as free).
    radius
        The robot's radius.
    unknown
        The scenario's ``unknown`` choice (``"obstacle"`` or ``"free"``): what space outside the pixels
        counts as where a grid MDP pads D to whole cells ([spec §8]).
    keepouts
        The keepout masks' cells, in the scenario's order ([spec §8]).

    Examples
    --------
    >>> from ltlplan.world.occupancy import OccupancyGrid
    >>> g = OccupancyGrid(np.array([[0, 0], [0, 1]], np.uint8), 1.0, (0.0, 0.0),
    ...                   np.zeros((2, 2), np.uint8), "m")
    >>> r = RasterMap(g, g.cells == 1, 0.25)
    >>> r.collisions([[0.0, 1.8], [0.0, 1.5]], [[2.0, 1.8], [0.7, 0.3]]).tolist()
    [False, False]
    >>> r.collisions([[0.0, 1.2]], [[2.0, 1.2]]).tolist()
    [True]
    """

    grid: OccupancyGrid
    blocked: np.ndarray
    radius: float
    unknown: str = "obstacle"
    keepouts: tuple[KeepoutCells, ...] = ()

    def collisions(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Return, per segment, whether the disk robot moving along it overlaps an obstacle cell."""
        return self.touches(self.blocked, starts, ends)

    def keepout_hits(self, starts: np.ndarray, ends: np.ndarray, start_labels: Sequence[frozenset[str]],
                     end_labels: Sequence[frozenset[str]]) -> np.ndarray:
        """Return, per segment, whether its labels deny a keepout mask that the disk robot touches.

        A segment whose end labels carry neither a keepout mask's label nor a label that outranks the
        mask ([spec §8]'s precedence) claims to keep the robot's disk off that mask; it fails when the
        disk along it overlaps one of the mask's cells (distance < r, as for walls). A plan that is
        allowed to enter the keepout zone (its vertices labelled so) is not a failure: the check is that
        the labels the plan was verified against agree with the pixels.
        """
        P = np.atleast_2d(np.asarray(starts, dtype=float))
        out = np.zeros(P.shape[0], dtype=bool)
        for keep in self.keepouts:
            excused = keep.outranked_by | {keep.label}
            claim = np.array([not (excused & a or excused & b)
                              for a, b in zip(start_labels, end_labels, strict=True)], dtype=bool)
            if claim.any():
                idx = np.flatnonzero(claim)
                out[idx] |= self.touches(keep.cells, P[idx], np.atleast_2d(np.asarray(ends, float))[idx])
        return out

    def touches(self, cells: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Return, per segment, whether the disk robot moving along it overlaps one of ``cells`` ((H, W)
        bool in the grid's frame): its distance to the cell's closed square is < r, or (r = 0) it passes
        through the square's interior.

        Only the cells within the segment's bounding box grown by the radius are examined, in chunks.
        """
        P = np.atleast_2d(np.asarray(starts, dtype=float))[:, :2]
        Q = np.atleast_2d(np.asarray(ends, dtype=float))[:, :2]
        out = np.zeros(P.shape[0], dtype=bool)
        h, w = cells.shape
        x0, y0 = self.grid.origin
        res, r = self.grid.resolution, self.radius
        lo, hi = np.minimum(P, Q) - r, np.maximum(P, Q) + r
        c0 = np.clip(np.floor((lo[:, 0] - x0) / res).astype(np.int64) - 1, 0, w - 1)
        c1 = np.clip(np.floor((hi[:, 0] - x0) / res).astype(np.int64) + 1, 0, w - 1)
        # Y index j = H - 1 - row counts cells from the bottom.
        j0 = np.clip(np.floor((lo[:, 1] - y0) / res).astype(np.int64) - 1, 0, h - 1)
        j1 = np.clip(np.floor((hi[:, 1] - y0) / res).astype(np.int64) + 1, 0, h - 1)
        seg_rows, j = ranges(j0, np.maximum(j1 - j0 + 1, 0))
        per = np.maximum(c1 - c0 + 1, 0)[seg_rows]
        cum = np.cumsum(per)
        start = 0
        while start < seg_rows.size:
            done = int(cum[start - 1]) if start else 0
            stop = max(start + 1, int(np.searchsorted(cum, done + _RASTER_CHUNK, "right")))
            sr, jj = seg_rows[start:stop], j[start:stop]
            owner, col = ranges(c0[sr], per[start:stop])
            start = stop
            seg, row = sr[owner], h - 1 - jj[owner]
            keep = cells[row, col]
            seg, row, col = seg[keep], row[keep], col[keep]
            if seg.size == 0:
                continue
            box_lo = np.column_stack([x0 + col * res, y0 + (h - 1 - row) * res])
            box_hi = np.column_stack([x0 + (col + 1) * res, y0 + (h - row) * res])
            hit = _segment_box_hits(P[seg], Q[seg], box_lo, box_hi, r)
            out[np.unique(seg[hit])] = True
        return out


@dataclass(frozen=True, eq=False)
class SpeedMask:
    """A Nav2 speed-filter mask ([spec §8]): per map cell, a speed limit; it labels nothing.

    Attributes
    ----------
    values
        (H, W) int16: the mask's map_server cell values (0-100, -1 unknown), row 0 the top.
    type
        ``"percent"`` (limits in percent of the robot's ``max_speed``) or ``"absolute"`` (m/s).
    base, multiplier
        Nav2's CostmapFilterInfo numbers: a cell of value v in 1..100 limits the speed to
        base + multiplier · v.
    source
        The mask file, for messages.

    Examples
    --------
    >>> m = SpeedMask(np.array([[0, 20, 100, -1]], np.int16), "percent", 100.0, -1.0, "speed.yaml")
    >>> m.limits().tolist()
    [[inf, 80.0, inf, inf]]
    """

    values: np.ndarray
    type: str
    base: float
    multiplier: float
    source: str = ""

    def limits(self) -> np.ndarray:
        """(H, W) float: the limit of every cell (percent or m/s, as ``type``), ``inf`` where there is none.

        0 and unknown mean no limit; so does a limit outside (0, 100] percent, or one that is not a
        positive speed (Nav2 ignores such limits).
        """
        v = self.values.astype(np.float64)
        limit = self.base + self.multiplier * v
        valid = (self.values >= 1) & (self.values <= 100) & (limit > 0)
        if self.type == "percent":
            valid &= limit <= 100.0
        return np.where(valid, limit, np.inf)


def _segment_box_hits(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, r: float) -> np.ndarray:
    """Per row: whether segment [p, q] passes through the open box (lo, hi) or within distance < r of it."""
    v = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = (lo - p) / v, (hi - p) / v
    flat = v == 0
    inside_open = (p > lo) & (p < hi)
    enter = np.where(flat, np.where(inside_open, -np.inf, np.inf), np.minimum(a, b))
    leave = np.where(flat, np.where(inside_open, np.inf, -np.inf), np.maximum(a, b))
    t_in = np.maximum(enter.max(axis=1), 0.0)
    t_out = np.minimum(leave.min(axis=1), 1.0)
    through = t_in < t_out
    if r <= 0:
        return through
    # Disjoint convex sets: the distance is reached at an end point of the segment or a corner of the box.
    d = np.minimum(_point_box_distance(p, lo, hi), _point_box_distance(q, lo, hi))
    vv = np.einsum("ij,ij->i", v, v)
    for cx, cy in ((lo[:, 0], lo[:, 1]), (hi[:, 0], lo[:, 1]), (lo[:, 0], hi[:, 1]), (hi[:, 0], hi[:, 1])):
        c = np.column_stack([cx, cy])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(vv > 0, np.clip(np.einsum("ij,ij->i", c - p, v) / vv, 0.0, 1.0), 0.0)
        d = np.minimum(d, np.linalg.norm(p + t[:, None] * v - c, axis=1))
    return through | (d < r)


def _point_box_distance(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.maximum(np.maximum(lo - x, x - hi), 0.0), axis=1)


def _partition(layers: list[tuple[str, frozenset[str], shapely.Geometry]]
               ) -> list[tuple[str, frozenset[str], shapely.Polygon]]:
    """Cut overlapping layers into interior-disjoint pieces, earlier layers winning (module docstring).

    All boundaries are noded together once and polygonized into faces; each face goes to the first
    layer that contains it, and each layer's faces are unioned. Neighbouring pieces therefore share their
    common boundary vertex for vertex (the simple-edge rule sees one edge, not two nearly equal ones),
    and a layer only loses what an earlier layer covers.
    """
    geoms = [g for _, _, g in layers if not g.is_empty]
    if not geoms:
        return []
    faces = np.asarray(shapely.get_parts(shapely.polygonize([shapely.union_all(shapely.boundary(geoms))])))
    faces = faces[shapely.area(faces) > 0.0]
    inside = shapely.point_on_surface(faces)
    owner = np.full(faces.size, -1)
    for k in range(len(layers) - 1, -1, -1):
        shapely.prepare(layers[k][2])
        owner[shapely.intersects(layers[k][2], inside)] = k
    out = []
    for k, (name, labels, _) in enumerate(layers):
        parts = _polygons(shapely.union_all(faces[owner == k])) if np.any(owner == k) else []
        for j, poly in enumerate(parts):
            out.append((name if len(parts) == 1 else f"{name}#{j + 1}", labels, poly))
    return out


# ---------------------------------------------------------------------------------------- scenarios


def _resolve(value: Any, entry: str, source: str, base: Path) -> Path:
    if not isinstance(value, str) or not value:
        raise InputError(f"{entry}: expected a map file name, got {shown(value)}", source)
    path = Path(value)
    return path if path.is_absolute() else base / path


def _read(path: Path, entry: str, source: str, map_resolution: float | None) -> OccupancyGrid:
    check_regular_file(path, source, f"{entry}: map file {str(path)!r}")
    try:
        return read_grid(path, map_resolution)
    except InputError as exc:
        raise InputError(f"{entry}: {exc}", source) from None


def region_map_from_map(data: Mapping, source: str, base_dir: str | Path | None,
                        zones: tuple[Region, ...], initial: np.ndarray, free_label: str,
                        name: str, obstacle_label: str = "obstacle") -> RegionMap:
    """Build the RegionMap of a scenario with a ``map:`` key ([spec §8]).

    The scenario reader (:func:`ltlplan.world.scenario.region_map_from_dict`) has already validated the
    §1 keys (``zones`` are its ``regions``, pairwise non-overlapping; ``obstacle_label``); this reads the
    map keys, the grid and its masks, and applies the precedence obstacle > masks > zones > free.

    Raises
    ------
    InputError
        A bad map or mask (naming the scenario file, the entry and the map file), a zone or ``initial``
        outside the map, or ``initial`` inside the grown obstacle.

    Examples
    --------
    >>> from ltlplan.world.scenario import load_scenario
    >>> m = load_scenario("depot")          # a scenario whose ``map:`` is Nav2's depot
    >>> m.bounds.round(2).tolist(), m.raster.radius, m.label([m.initial])
    ([[0.0, 30.2], [0.0, 15.35]], 0.2, [frozenset({'free'})])
    """
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    map_res = None
    if "map_resolution" in data:
        map_res = number(data["map_resolution"], "map_resolution", source)
        if map_res <= 0:
            raise InputError(f"map_resolution: must be positive, got {map_res:g}", source)
    grid = _read(_resolve(data["map"], "map", source, base), "map", source, map_res)
    unknown = data.get("unknown", "obstacle")
    if unknown not in ("obstacle", "free"):
        raise InputError(f"unknown: expected 'obstacle' or 'free', got {shown(unknown)}", source)
    radius = number(data.get("robot_radius", 0.0), "robot_radius", source)
    if radius < 0:
        raise InputError(f"robot_radius: must be at least 0, got {radius:g}", source)
    blocked = grid.cells == OCCUPIED
    if unknown == "obstacle":
        blocked |= grid.cells == UNKNOWN
    bounds = grid.bounds
    try:
        check_bounds(bounds, source)
    except InputError as exc:
        raise InputError(f"map: the map's extent D = {bounds.tolist()} is unusable: {exc.detail}",
                         source) from None
    h, w = grid.shape
    pixel_box = shapely.box(0.0, 0.0, float(w), float(h))
    obstacle_px = shapely.intersection(grow(cells_polygon(blocked), radius / grid.resolution), pixel_box)
    obstacle = _to_world(obstacle_px, grid)
    layers: list[tuple[str, frozenset[str], shapely.Geometry]] = [("obstacle", frozenset({obstacle_label}),
                                                                    obstacle)]
    kinds = ["the obstacle"]   # per layer, how a warning names it
    masks = data.get("masks", [])
    if not isinstance(masks, list):
        raise InputError(f"masks: expected a list of {{map, label, kind}} entries, got {shown(masks)}",
                         source)
    keepouts: list[KeepoutCells] = []
    speed_masks: list[SpeedMask] = []
    above = {obstacle_label}          # labels of the layers so far: they outrank the next mask
    for i, entry in enumerate(masks):
        where = f"masks[{i}]"
        kind, label, speed = _mask_entry(entry, where, source)
        mask_path = _resolve(entry["map"], f"{where}: map", source, base)
        # map_resolution belongs to MovingAI files; a map_server mask gives its own.
        mask_res = map_res if mask_path.suffix.lower() == ".map" else None
        mask = _read(mask_path, f"{where}: map", source, mask_res)
        if not mask.same_frame(grid):
            raise InputError(f"{where}: mask {mask.source!r} has size {mask.shape[1]} × {mask.shape[0]}, "
                             f"resolution {mask.resolution:g}, origin {list(mask.origin)}; the map has "
                             f"{w} × {h}, {grid.resolution:g}, {list(grid.origin)} (a mask must share the "
                             "map's grid frame)", source)
        if kind == "speed":
            assert speed is not None and mask.values is not None
            speed_masks.append(SpeedMask(mask.values, speed[0], speed[1], speed[2], mask.source))
            continue
        assert label is not None
        cells = mask.cells == OCCUPIED
        geom_px = cells_polygon(cells)
        if kind == "keepout":
            # Grown like the walls: the label holds wherever the robot's disk would touch a mask cell.
            geom_px = shapely.intersection(grow(geom_px, radius / grid.resolution), pixel_box)
            keepouts.append(KeepoutCells(label, cells, frozenset(above)))
        layers.append((label, frozenset({label}), _to_world(geom_px, grid)))
        kinds.append(f"{where} ({label})")
        above.add(label)
    dbox = shapely.box(bounds[0, 0], bounds[1, 0], bounds[0, 1], bounds[1, 1])
    for k, zone in enumerate(zones):
        assert zone.geometry is not None
        if not shapely.covers(dbox, zone.geometry):
            raise InputError(f"regions[{k}] ({zone.name}) is not inside the map's extent D = "
                             f"{bounds.tolist()}", source)
        layers.append((zone.name, zone.labels, zone.geometry))
        kinds.append(f"regions[{k}] ({zone.name})")
    pieces = _partition(layers)
    regions = [Region(name=piece, labels=labels, geometry=poly) for piece, labels, poly in pieces]
    # A zone or mask that the layers above took entirely (or a mask with no occupied pixel) keeps its
    # labels as propositions: a formula over them stays valid, and they hold nowhere ([spec §8]).
    names = [piece for piece, _, _ in pieces]
    for k, (layer, _, _) in enumerate(layers):
        if k > 0 and not any(n == layer or n.startswith(f"{layer}#") for n in names):
            warnings.warn(AbstractionWarning(
                f"{source}: {kinds[k]} has no area left (covered by walls or higher layers, or no occupied "
                "pixel); its labels hold nowhere"), stacklevel=2)
    carried = frozenset().union(*(labels for _, labels, _ in pieces))
    unused = frozenset().union(*(labels for _, labels, _ in layers)) - carried - {free_label}
    if initial.shape != (2,) or not (np.all(initial >= bounds[:, 0]) and np.all(initial <= bounds[:, 1])):
        raise InputError(f"initial: x0 = {initial.tolist()} lies outside the map's extent D = "
                         f"{bounds.tolist()}", source)
    if shapely.intersects_xy(obstacle, initial[0], initial[1]):
        raise InputError(f"initial: x0 = {initial.tolist()} lies inside the obstacle region (occupied cells "
                         f"grown by robot_radius {radius:g}); move it into free space", source)
    region_map = RegionMap(bounds=bounds, initial=initial, regions=tuple(regions), free_label=free_label,
                           name=name, source=source, unused_labels=unused,
                           raster=RasterMap(grid, blocked, radius, unknown, tuple(keepouts)),
                           obstacle_label=obstacle_label,
                           keepout_labels=frozenset(k.label for k in keepouts),
                           speed_masks=tuple(speed_masks))
    return region_map


MASK_KINDS = ("keepout", "zone", "speed")
SPEED_TYPES = ("percent", "absolute")
_SPEED_KEYS = ("type", "base", "multiplier")


def _mask_entry(entry: Any, where: str, source: str
                ) -> tuple[str, str | None, tuple[str, float, float] | None]:
    """Validate one ``masks`` entry ([spec §8]); return (kind, label or None, speed numbers or None).

    keepout and zone masks have keys ``map``, ``label`` and optionally ``kind``; a speed mask has ``map``,
    ``kind: speed`` and ``speed: {type, base, multiplier}`` and no label (it labels nothing).
    """
    if not isinstance(entry, Mapping):
        raise InputError(f"{where}: expected a mapping with keys map, label and kind, got {shown(entry)}",
                         source)
    kind = entry.get("kind", "keepout")
    if kind not in MASK_KINDS:
        raise InputError(f"{where}: kind: expected one of {', '.join(MASK_KINDS)}, got {shown(kind)}", source)
    keys = ("map", "kind", "speed") if kind == "speed" else ("map", "label", "kind")
    required = ("map", "kind", "speed") if kind == "speed" else ("map", "label")
    for key in entry:
        if key not in keys:
            extra = " (a speed mask labels nothing)" if key == "label" else ""
            raise InputError(f"{where}: unknown key {shown(key)} for a {kind} mask{extra} (its keys: "
                             f"{', '.join(keys)})", source)
    for key in required:
        if key not in entry:
            raise InputError(f"{where}: missing key {shown(key)} (a {kind} mask has keys {', '.join(keys)})",
                             source)
    if kind != "speed":
        problem = proposition_problem(entry["label"])
        if problem:
            raise InputError(f"{where}: label: {problem}", source)
        return kind, entry["label"], None
    speed = entry["speed"]
    if not isinstance(speed, Mapping):
        raise InputError(f"{where}: speed: expected a mapping with keys {', '.join(_SPEED_KEYS)}, got "
                         f"{shown(speed)}", source)
    for key in speed:
        if key not in _SPEED_KEYS:
            raise InputError(f"{where}: speed: unknown key {shown(key)} (its keys: {', '.join(_SPEED_KEYS)})",
                             source)
    for key in _SPEED_KEYS:
        if key not in speed:
            raise InputError(f"{where}: speed: missing key {shown(key)}", source)
    if speed["type"] not in SPEED_TYPES:
        raise InputError(f"{where}: speed.type: expected percent or absolute, got {shown(speed['type'])}",
                         source)
    base = number(speed["base"], f"{where}: speed.base", source)
    multiplier = number(speed["multiplier"], f"{where}: speed.multiplier", source)
    return "speed", None, (speed["type"], base, multiplier)
