"""Labelled regions of the configuration space and the simple-edge rule ([PPFM §3, §4.1.3]; [spec §1–§2]).

A :class:`RegionMap` is the environment E = (D, x0, R, AP, L) of [PPFM §3]: a box D, the initial
configuration x0, and closed regions with pairwise disjoint interiors, each carrying a set of atomic
propositions. The part of D covered by no region is the *free region*; it is labelled ``free_label`` and
counts as a region of its own for the simple-edge rule.

Two implementations of the simple-edge test ([PPFM §4.1.3], [spec §2]) live here:

* :meth:`RegionMap.is_simple_edge` is the scalar reference. It reads the float inputs as exact rationals
  (:class:`fractions.Fraction`) and decides the rule exactly, with no tolerance at all.
* :meth:`RegionMap.simple_edges` is the vectorized batch form used to build roadmaps. It cuts each
  segment at the points where it meets region boundaries (shapely/GEOS in 2-D, slab clipping for boxes),
  classifies the pieces in between by their midpoints with exact point predicates, and decides the rule
  with ragged reductions. The few segments where rounding could matter (within 1e-9 of D's size of a
  vertex, a box edge, or two boundaries at once) are handed to the reference, so both give the same
  answers.

Both use the same notion of "in the free region": the closure of D minus all regions, which is what a
robot may touch while it is in free space (it may run along an obstacle's edge, never through a gap
between two regions that share a boundary).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property

import numpy as np
import shapely

# Elements of one (segments × boxes × dims) temporary array in the box path; bounds peak memory.
_CHUNK_ELEMENTS = 1 << 22
# From this many 2-D regions on, candidate pairs come from an STRtree instead of a loop over regions.
_TREE_MIN_REGIONS = 32


@dataclass
class _Breaks:
    """Break points of a batch of segments (internal to :meth:`RegionMap.simple_edges`).

    ``seg``/``t`` name each break point (with its point ``xy`` for polygons, its face ``plane`` as
    (dim, coordinate) for boxes, dim -1 at an end point); ``met`` marks the segments that met a boundary,
    ``ambiguous`` those left to the exact reference; ``near_seg``/``near_reg`` are the (segment, region)
    pairs within rounding distance, sorted by segment.
    """

    seg: np.ndarray
    t: np.ndarray
    xy: np.ndarray | None
    plane: np.ndarray | None
    met: np.ndarray
    ambiguous: np.ndarray
    near_seg: np.ndarray
    near_reg: np.ndarray


def _ragged(start: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Expand ranges: for row i, the indices start[i] .. start[i] + count[i] - 1, with their row numbers."""
    count = np.asarray(count, dtype=np.intp)
    rows = np.repeat(np.arange(count.size), count)
    within = np.arange(rows.size) - np.repeat(np.cumsum(count) - count, count)
    return rows, np.repeat(np.asarray(start, dtype=np.intp), count) + within


def _overlaps(lo: np.ndarray, hi: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Rows whose closed box [lo, hi] meets the closed box ``box`` ((n, 2)); exact float comparisons."""
    hit = (hi[:, 0] >= box[0, 0]) & (lo[:, 0] <= box[0, 1])
    for d in range(1, box.shape[0]):
        hit &= (hi[:, d] >= box[d, 0]) & (lo[:, d] <= box[d, 1])
    return hit


def _polygon_of(region: Region) -> shapely.Geometry:
    """The 2-D shapely polygon of a region (built from the box when a box region was made bare)."""
    if region.geometry is not None:
        return region.geometry
    (x0, x1), (y0, y1) = region.box
    return shapely.box(x0, y0, x1, y1)


@dataclass(frozen=True, eq=False)
class Region:
    """One closed region R of the map with its labels L(R) ([PPFM §3]).

    Exactly one of ``polygon`` (2-D, shapely Polygon, holes allowed) or ``box`` ((n, 2) array of
    [low, high] per dimension) describes it. For a 2-D box, ``geometry`` is the equivalent shapely
    polygon too, so 2-D code can always use ``geometry``.
    """

    name: str
    labels: frozenset[str]
    box: np.ndarray | None = None          # (n, 2) float, or None for a polygon
    geometry: shapely.Geometry | None = None   # 2-D: shapely Polygon (also for boxes); None when n > 2

    @property
    def is_box(self) -> bool:
        return self.box is not None

    @classmethod
    def from_box(cls, name: str, labels, box) -> Region:
        """Return a box region; ``box`` holds one [low, high] row per dimension ([PPFM §3]).

        Examples
        --------
        >>> round(Region.from_box("G", {"goal1"}, [[0.6, 0.8], [0.6, 0.8]]).geometry.area, 3)
        0.04
        """
        arr = np.array(box, dtype=float).reshape(-1, 2)
        geom = shapely.box(arr[0, 0], arr[1, 0], arr[0, 1], arr[1, 1]) if arr.shape[0] == 2 else None
        return cls(name=name, labels=frozenset(labels), box=arr, geometry=geom)

    @classmethod
    def from_polygon(cls, name: str, labels, shell, holes=()) -> Region:
        """Return a 2-D polygon region from its shell vertices and optional hole rings ([PPFM §3])."""
        geom = shapely.Polygon(np.asarray(shell, dtype=float), [np.asarray(h, dtype=float) for h in holes])
        return cls(name=name, labels=frozenset(labels), geometry=geom)

    @property
    def bbox(self) -> np.ndarray:
        """(n, 2) bounding box [low, high] per dimension."""
        if self.box is not None:
            return self.box
        x0, y0, x1, y1 = self.geometry.bounds
        return np.array([[x0, x1], [y0, y1]])


@dataclass(frozen=True, eq=False)
class RegionMap:
    """The environment E = (D, x0, R, AP, L) of [PPFM §3], with the free region implicit ([spec §1]).

    Attributes
    ----------
    bounds
        (n, 2) array, one [low, high] row per dimension of the box D.
    initial
        (n,) array, x0.
    regions
        The regions in file order (the order breaks ties on shared boundaries).
    free_label
        Label of D minus all regions.
    name
        Free text from the scenario.
    """

    bounds: np.ndarray
    initial: np.ndarray
    regions: tuple[Region, ...]
    free_label: str = "free"
    name: str = ""
    source: str = field(default="", compare=False)  # file it was read from, for messages

    @property
    def dim(self) -> int:
        return int(self.bounds.shape[0])

    @property
    def free_index(self) -> int:
        """Index that stands for the free region in :meth:`region_index` (``len(regions)``)."""
        return len(self.regions)

    @property
    def propositions(self) -> tuple[str, ...]:
        """All atomic propositions AP: every region label and the free label, sorted."""
        props = {self.free_label}
        for region in self.regions:
            props |= region.labels
        return tuple(sorted(props))

    @property
    def region_labels(self) -> tuple[frozenset[str], ...]:
        """Label set of region k at index k, and of the free region at index ``len(regions)``."""
        return tuple(r.labels for r in self.regions) + (frozenset({self.free_label}),)

    # ------------------------------------------------------------------ derived geometry (cached)

    @cached_property
    def _all_boxes(self) -> bool:
        return all(r.is_box for r in self.regions)

    @cached_property
    def _box_array(self) -> np.ndarray:
        """(K, n, 2) array of region bounding boxes (the boxes themselves on an all-box map)."""
        if not self.regions:
            return np.zeros((0, self.dim, 2))
        return np.stack([r.bbox for r in self.regions]).astype(float)

    @cached_property
    def _geometries(self) -> np.ndarray:
        """Region polygons (2-D), prepared for repeated point and segment predicates."""
        geoms = np.array([_polygon_of(r) for r in self.regions], dtype=object)
        shapely.prepare(geoms)
        return geoms

    @cached_property
    def _tree(self) -> shapely.STRtree:
        return shapely.STRtree(self._geometries)

    @cached_property
    def _boundaries(self) -> np.ndarray:
        bounds = shapely.boundary(self._geometries)
        shapely.prepare(bounds)
        return bounds

    @cached_property
    def free_geometry(self) -> shapely.Geometry:
        """2-D only: the closure of D minus all regions, as a shapely geometry (closed set)."""
        (x0, x1), (y0, y1) = self.bounds
        free = shapely.box(x0, y0, x1, y1)
        if self.regions:
            free = shapely.difference(free, shapely.union_all(self._geometries))
        shapely.prepare(free)
        return free

    # ------------------------------------------------------------------ labels

    def region_index(self, points: np.ndarray) -> np.ndarray:
        """Return, for an (N, n) array, the index of each point's region (first in file order on shared
        boundaries), ``len(regions)`` for the free region. Vectorized ([PPFM §4.2]'s J; [spec §1]).

        Examples
        --------
        >>> m = RegionMap(np.array([[0.0, 1], [0, 1]]), np.zeros(2),
        ...               (Region.from_box("A", {"a"}, [[0, 0.5], [0, 1]]),
        ...                Region.from_box("B", {"b"}, [[0.5, 0.75], [0, 1]])))
        >>> m.region_index([[0.25, 0.5], [0.5, 0.5], [0.9, 0.5]]).tolist()
        [0, 0, 2]
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if pts.shape[1] != self.dim:
            raise ValueError(f"points have {pts.shape[1]} coordinates, the map has {self.dim}")
        out = np.full(pts.shape[0], len(self.regions), dtype=np.intp)
        if self.dim == 2 and len(self.regions) > _TREE_MIN_REGIONS:
            which, k = self._tree.query(shapely.points(pts), predicate="intersects")
            np.minimum.at(out, which, k)
            return out
        todo = np.ones(pts.shape[0], dtype=bool)
        for k, region in enumerate(self.regions):
            bb = self._box_array[k]
            # Exact float comparisons: a point on the bbox boundary stays a candidate.
            cand = todo & _overlaps(pts, pts, bb)
            if not region.is_box:
                idx = np.flatnonzero(cand)
                hit = shapely.intersects_xy(self._geometries[k], pts[idx, 0], pts[idx, 1])
                cand[idx[~hit]] = False
            out[cand] = k
            todo &= ~cand
        return out

    def label(self, points: np.ndarray) -> list[frozenset[str]]:
        """Return label(x) for each row of an (N, n) array ([spec §1])."""
        labels = self.region_labels
        return [labels[k] for k in self.region_index(np.atleast_2d(points))]

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Return whether each row of an (N, n) array lies in the closed box D."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        return np.all((pts >= self.bounds[:, 0]) & (pts <= self.bounds[:, 1]), axis=1)

    # ------------------------------------------------------------------ simple edges: scalar reference

    def is_simple_edge(self, p: np.ndarray, q: np.ndarray) -> bool:
        """Return whether the segment [p, q] is simple ([spec §2]). Scalar reference form.

        Implements isSimpleEdge of [PPFM §4.1.3] exactly: the float coordinates are read as exact
        rationals, the segment is cut at every point where it meets a region boundary, and each piece is
        classified at its midpoint. The segment is simple when it lies in D and some split point c has
        [p, c] in the region of p and [c, q] in the region of q (the closure, for the free region).

        Parameters
        ----------
        p, q
            (n,) end points.

        Returns
        -------
        bool

        Examples
        --------
        >>> m = RegionMap(np.array([[0.0, 1], [0, 1]]), np.zeros(2),
        ...               (Region.from_box("O", {"obstacle"}, [[0.4, 0.6], [0.4, 0.6]]),))
        >>> m.is_simple_edge([0.1, 0.5], [0.9, 0.5]), m.is_simple_edge([0.1, 0.5], [0.5, 0.5])
        (False, True)
        """
        p = np.asarray(p, dtype=float).reshape(-1)
        q = np.asarray(q, dtype=float).reshape(-1)
        if p.shape != (self.dim,) or q.shape != (self.dim,):
            raise ValueError(f"end points must have {self.dim} coordinates")
        if not (self.contains(p)[0] and self.contains(q)[0]):
            return False
        if np.array_equal(p, q):
            return True
        r1, r2 = (int(k) for k in self.region_index(np.stack([p, q])))
        P = [Fraction(float(c)) for c in p]
        V = [Fraction(float(b)) - a for a, b in zip(P, q, strict=True)]
        ts = self._exact_breaks_2d(P, V, p, q) if self.dim == 2 else self._exact_breaks_boxes(P, V)
        ts = sorted(set(ts) | {Fraction(0), Fraction(1)})
        first_out_r1, last_out_r2 = len(ts), -1
        for j, (ta, tb) in enumerate(itertools.pairwise(ts)):
            tm = (ta + tb) / 2
            m = [a + tm * b for a, b in zip(P, V, strict=True)]
            if not self._exact_in(r1, m, V):
                first_out_r1 = min(first_out_r1, j)
            if not self._exact_in(r2, m, V):
                last_out_r2 = j
        return last_out_r2 < first_out_r1

    @cached_property
    def _exact_rings(self) -> list[list[list[tuple[Fraction, Fraction]]]]:
        """Per 2-D region, its rings as exact vertex lists, oriented with the interior on the left."""
        out = []
        for region in self.regions:
            geom = _polygon_of(region)
            rings = []
            for k, ring in enumerate([geom.exterior, *geom.interiors]):
                pts = [(Fraction(x), Fraction(y)) for x, y in np.asarray(ring.coords)[:-1]]
                area2 = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(pts, pts[1:] + pts[:1], strict=True))
                # Shells run counter-clockwise and holes clockwise, so the interior is always on the left.
                if (area2 > 0) != (k == 0):
                    pts.reverse()
                rings.append(pts)
            out.append(rings)
        return out

    @cached_property
    def _exact_boxes(self) -> list[list[tuple[Fraction, Fraction]]]:
        """Region bounding boxes (the boxes themselves for box regions) as exact rationals."""
        return [[(Fraction(lo), Fraction(hi)) for lo, hi in bb] for bb in self._box_array]

    def _exact_breaks_2d(self, P, V, p, q) -> list[Fraction]:
        lo, hi = np.minimum(p, q), np.maximum(p, q)
        ts = []
        for k, rings in enumerate(self._exact_rings):
            bb = self._box_array[k]
            if np.any(hi < bb[:, 0]) or np.any(lo > bb[:, 1]):
                continue
            for ring in rings:
                for a, b in zip(ring, ring[1:] + ring[:1], strict=True):
                    e = (b[0] - a[0], b[1] - a[1])
                    ap = (a[0] - P[0], a[1] - P[1])
                    den = V[0] * e[1] - V[1] * e[0]
                    if den != 0:
                        t = (ap[0] * e[1] - ap[1] * e[0]) / den
                        s = (ap[0] * V[1] - ap[1] * V[0]) / den
                        if 0 <= t <= 1 and 0 <= s <= 1:
                            ts.append(t)
                    elif ap[0] * V[1] - ap[1] * V[0] == 0:
                        vv = V[0] * V[0] + V[1] * V[1]
                        for w in (a, b):
                            t = ((w[0] - P[0]) * V[0] + (w[1] - P[1]) * V[1]) / vv
                            if 0 <= t <= 1:
                                ts.append(t)
        return ts

    def _exact_breaks_boxes(self, P, V) -> list[Fraction]:
        ts = []
        for bb in self._box_array:
            t_in, t_out = Fraction(0), Fraction(1)
            for d, (lo, hi) in enumerate(bb):
                lo, hi = Fraction(lo) - P[d], Fraction(hi) - P[d]
                if V[d] == 0:
                    if lo > 0 or hi < 0:
                        t_in, t_out = Fraction(1), Fraction(0)
                    continue
                a, b = lo / V[d], hi / V[d]
                t_in, t_out = max(t_in, min(a, b)), min(t_out, max(a, b))
            if t_in <= t_out:
                ts += [t_in, t_out]
        return ts

    def _exact_in(self, k: int, m: list[Fraction], V: list[Fraction]) -> bool:
        """Whether m lies in region k (closed), or in the closure of the free region for k = K."""
        if k < len(self.regions):
            return self._exact_side(k, m, V) is not False
        if self.dim == 2:
            return self._exact_in_free_2d(m, V)
        return self._exact_in_free_boxes(m)

    def _exact_side(self, k: int, m, V):
        """Locate m against region k: True inside (interior), False outside, else the set of sides of
        the direction V ("L" left, "R" right) that the region covers next to m (m on its boundary)."""
        bb = self._exact_boxes[k]
        if not all(lo <= x <= hi for x, (lo, hi) in zip(m, bb, strict=True)):
            return False
        if self.dim != 2:
            return True if all(lo < x < hi for x, (lo, hi) in zip(m, bb, strict=True)) else set()
        sides: set[str] = set()
        crossings = 0
        for ring in self._exact_rings[k]:
            for a, b in zip(ring, ring[1:] + ring[:1], strict=True):
                cross = (b[0] - a[0]) * (m[1] - a[1]) - (b[1] - a[1]) * (m[0] - a[0])
                if (cross == 0 and min(a[0], b[0]) <= m[0] <= max(a[0], b[0])
                        and min(a[1], b[1]) <= m[1] <= max(a[1], b[1])):
                    # m is never a vertex or a transversal crossing (those are break points), so
                    # this edge runs along V and the interior, on its left, is on one side of V.
                    sides.add("L" if (b[0] - a[0]) * V[0] + (b[1] - a[1]) * V[1] > 0 else "R")
                elif (a[1] > m[1]) != (b[1] > m[1]):
                    # Half-open rule on y: each ray crossing is counted once.
                    x_at = a[0] + (m[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
                    if x_at > m[0]:
                        crossings += 1
        if sides:
            return sides
        return crossings % 2 == 1

    def _exact_in_free_2d(self, m, V) -> bool:
        covered: set[str] = set()
        for k in range(len(self.regions)):
            where = self._exact_side(k, m, V)
            if where is True:
                return False
            if where:
                covered |= where
        # Outside D counts as covered: on a face of D (parallel to V) the outer side is not free.
        for d, (lo, hi) in enumerate(self.bounds):
            other = 1 - d
            for face, outward in ((lo, -1), (hi, 1)):
                if m[d] == Fraction(face):
                    # Outward normal along axis d; its side of V is the sign of cross(V, normal).
                    c = V[other] * outward * (-1 if d == 0 else 1)
                    covered.add("L" if c > 0 else "R")
        return covered != {"L", "R"}

    def _exact_in_free_boxes(self, m) -> bool:
        boxes = self._exact_boxes
        faces = [(Fraction(lo), Fraction(hi)) for lo, hi in self.bounds]
        # Probe the 2^n orthants at m with a step smaller than the distance to every face not through m:
        # m is in the closure of the free region iff some probe lies in D and in no region.
        gaps = [abs(x - f) for bb in [*boxes, faces] for x, face in zip(m, bb, strict=True) for f in face]
        eps = min((g for g in gaps if g > 0), default=Fraction(1)) / 2
        for signs in itertools.product((-1, 1), repeat=self.dim):
            probe = [x + s * eps for x, s in zip(m, signs, strict=True)]
            if not all(lo <= x <= hi for x, (lo, hi) in zip(probe, faces, strict=True)):
                continue
            if not any(all(lo <= x <= hi for x, (lo, hi) in zip(probe, bb, strict=True)) for bb in boxes):
                return True
        return False

    # ------------------------------------------------------------------ simple edges: batch

    @cached_property
    def _tol(self) -> float:
        """Distance below which two features count as touching "up to rounding" (relative to D's size)."""
        return 1e-9 * float(np.max(self.bounds[:, 1] - self.bounds[:, 0]))

    @cached_property
    def _edge_sets(self):
        """2-D: every region's vertices (concatenated, with offsets) and its boundary split by direction:
        without vertical edges, without horizontal edges, and the slanted edges alone."""
        verts, no_vertical, no_horizontal, slanted = [], [], [], []
        for geom in self._geometries:
            rings = [np.asarray(r.coords) for r in [geom.exterior, *geom.interiors]]
            a = np.concatenate([r[:-1] for r in rings])
            b = np.concatenate([r[1:] for r in rings])
            verts.append(a)
            vertical, horizontal = a[:, 0] == b[:, 0], a[:, 1] == b[:, 1]
            for out, keep in ((no_vertical, ~vertical), (no_horizontal, ~horizontal),
                              (slanted, ~vertical & ~horizontal)):
                lines = shapely.linestrings(np.stack([a[keep], b[keep]], axis=1)) if keep.any() else []
                out.append(shapely.multilinestrings(lines) if len(lines) else shapely.MultiLineString())
        counts = np.array([len(v) for v in verts], dtype=np.intp)
        offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
        sets = [np.array(s, dtype=object) for s in (no_vertical, no_horizontal, slanted)]
        for s in sets:
            shapely.prepare(s)
        return np.concatenate(verts) if verts else np.zeros((0, 2)), offsets, counts, *sets

    def simple_edges(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Batch form: (E, n) start and end arrays → (E,) bool, equal to ``is_simple_edge`` row by row.

        Vectorized isSimpleEdge ([PPFM §4.1.3], [spec §2]). Segments that meet no region boundary are
        decided at once; the others are cut where they meet boundaries (GEOS intersections for 2-D
        polygons, slab clipping for boxes) and their pieces are classified by midpoint with exact point
        predicates. A segment that comes within rounding distance (1e-9 of D's size) of a degenerate
        contact (a vertex or box edge, a piece that short, a midpoint that close to a boundary, two
        slanted boundaries at one crossing) is handed to the exact reference :meth:`is_simple_edge`, so
        that the answer never depends on rounding; random roadmap segments almost never are.

        Parameters
        ----------
        starts, ends
            (E, n) arrays of segment end points.

        Returns
        -------
        numpy.ndarray
            (E,) bool.
        """
        return self._simple_edges(starts, ends, exact_fallback=True)

    def _simple_edges(self, starts, ends, exact_fallback: bool = True) -> np.ndarray:
        P = np.asarray(starts, dtype=float).reshape(-1, self.dim)
        Q = np.asarray(ends, dtype=float).reshape(-1, self.dim)
        if P.shape != Q.shape:
            raise ValueError("starts and ends must have the same shape")
        out = np.zeros(P.shape[0], dtype=bool)
        inside = self.contains(P) & self.contains(Q)
        point = inside & np.all(P == Q, axis=1)
        out[point] = True
        todo = np.flatnonzero(inside & ~point)
        if todo.size == 0:
            return out
        P, Q = P[todo], Q[todo]
        r1, r2 = self.region_index(P), self.region_index(Q)
        brk = self._box_breaks(P, Q) if self._all_boxes else self._polygon_breaks(P, Q)
        # A segment that meets no boundary lies in one region's interior or in open free space.
        res = r1 == r2
        if brk.seg.size:
            simple, ambiguous = self._decide(brk, P, Q, r1, r2)
            res[brk.met] = simple[brk.met]
            brk.ambiguous |= ambiguous
        if exact_fallback:
            for i in np.flatnonzero(brk.ambiguous):
                res[i] = self.is_simple_edge(P[i], Q[i])
        out[todo] = res
        return out

    def _polygon_breaks(self, P, Q) -> _Breaks:
        """Break points of 2-D segments on region boundaries, and the segments that come within rounding
        distance of a vertex or of two slanted boundaries at one crossing."""
        n_seg, tol = P.shape[0], self._tol
        ambiguous = np.zeros(n_seg, dtype=bool)
        if len(self.regions) > _TREE_MIN_REGIONS:
            all_lines = shapely.linestrings(np.stack([P, Q], axis=1))
            seg, reg = self._tree.query(all_lines, predicate="dwithin", distance=tol)
            lines = all_lines[seg]
        else:
            # Few regions: bounding-box tests in numpy are cheaper than building every segment.
            lo, hi = np.minimum(P, Q) - tol, np.maximum(P, Q) + tol
            segs, regs = [np.zeros(0, dtype=np.intp)], [np.zeros(0, dtype=np.intp)]
            verts, offsets, counts = self._edge_sets[:3]
            for k, bb in enumerate(self._box_array):
                c = np.flatnonzero(_overlaps(lo, hi, bb))
                # Keep the segments whose box meets the box of one of the region's edges.
                a = verts[offsets[k]:offsets[k] + counts[k]]
                b = np.roll(a, -1, axis=0)
                elo, ehi = np.minimum(a, b), np.maximum(a, b)
                step = max(1, _CHUNK_ELEMENTS // max(1, a.shape[0]))
                keep = np.concatenate([np.zeros(0, dtype=bool)] + [
                    ((hi[c[i:i + step], None, 0] >= elo[:, 0]) & (lo[c[i:i + step], None, 0] <= ehi[:, 0])
                     & (hi[c[i:i + step], None, 1] >= elo[:, 1]) & (lo[c[i:i + step], None, 1] <= ehi[:, 1])
                     ).any(axis=1) for i in range(0, c.size, step)])
                c = c[keep]
                segs.append(c)
                regs.append(np.full(c.size, k))
            seg, reg = np.concatenate(segs), np.concatenate(regs)
            lines = shapely.linestrings(np.stack([P[seg], Q[seg]], axis=1)) if seg.size else np.zeros(0, "O")
        near = shapely.dwithin(lines, self._boundaries[reg], tol)
        seg, reg, lines = seg[near], reg[near], lines[near]
        order = np.lexsort((reg, seg))
        seg, reg, lines = seg[order], reg[order], lines[order]
        verts, offsets, counts, _, _, slanted = self._edge_sets
        # Passing within rounding distance of a vertex: corners may be clipped or missed.
        pair, vid = _ragged(offsets[reg], counts[reg])
        w = verts[vid] - P[seg[pair]]
        v = Q[seg[pair]] - P[seg[pair]]
        tt = np.clip(np.einsum("ij,ij->i", w, v) / np.einsum("ij,ij->i", v, v), 0.0, 1.0)
        ambiguous[seg[pair[np.linalg.norm(w - tt[:, None] * v, axis=1) < tol]]] = True
        hit = shapely.intersects(lines, self._boundaries[reg])
        inter = shapely.intersection(lines[hit], self._boundaries[reg[hit]])
        xy, idx = shapely.get_coordinates(inter, return_index=True)
        bseg = seg[hit][idx]
        # A crossing next to slanted edges of two regions: they may share the edge or leave a sliver.
        first, cnt = np.searchsorted(seg, bseg, "left"), np.searchsorted(seg, bseg, "right")
        bp, pj = _ragged(first, cnt - first)
        close = shapely.dwithin(slanted[reg[pj]], shapely.points(xy[bp]), tol)
        ambiguous[bseg[np.flatnonzero(np.bincount(bp[close], minlength=bseg.size) >= 2)]] = True
        met_ids = np.unique(seg[hit])
        # End points join as break points t = 0 and t = 1 of every segment that met a boundary.
        all_seg = np.concatenate([bseg, met_ids, met_ids])
        all_xy = np.concatenate([xy, P[met_ids], Q[met_ids]])
        v = Q[all_seg] - P[all_seg]
        t = np.clip(np.einsum("ij,ij->i", all_xy - P[all_seg], v) / np.einsum("ij,ij->i", v, v), 0.0, 1.0)
        t[bseg.size:bseg.size + met_ids.size] = 0.0
        t[bseg.size + met_ids.size:] = 1.0
        met = np.zeros(n_seg, dtype=bool)
        met[met_ids] = True
        return _Breaks(seg=all_seg, t=t, xy=all_xy, plane=None, met=met, ambiguous=ambiguous,
                       near_seg=seg, near_reg=reg)

    def _box_breaks(self, P, Q) -> _Breaks:
        """Break points of segments on box boundaries by slab clipping, each with the face plane it lies
        on, and the segments that pass within rounding distance of a box edge or corner."""
        n_seg, n = P.shape
        boxes = self._box_array
        K, tol = boxes.shape[0], self._tol
        length = np.linalg.norm(Q - P, axis=1)
        chunk = max(1, _CHUNK_ELEMENTS // max(1, K * n))
        ambiguous = np.zeros(n_seg, dtype=bool)
        segs, ts, planes, near_s, near_k = [], [], [], [], []
        for s in range(0, n_seg, chunk):
            p, v = P[s:s + chunk, None, :], (Q - P)[s:s + chunk, None, :]
            lo, hi = boxes[None, :, :, 0] - p, boxes[None, :, :, 1] - p
            with np.errstate(divide="ignore", invalid="ignore"):
                a, b = lo / v, hi / v
            flat = v == 0
            # A coordinate that does not move constrains nothing if it lies in the slab, else everything.
            in_slab = (lo <= 0) & (hi >= 0)
            a = np.where(flat, np.where(in_slab, -np.inf, np.inf), a)
            b = np.where(flat, np.where(in_slab, np.inf, -np.inf), b)
            enter, leave = np.minimum(a, b), np.maximum(a, b)
            d_in, d_out = enter.argmax(axis=2), leave.argmin(axis=2)
            t_in = np.take_along_axis(enter, d_in[..., None], 2)[..., 0]
            t_out = np.take_along_axis(leave, d_out[..., None], 2)[..., 0]
            eps = (tol / length[s:s + chunk])[:, None]
            near = (t_in <= t_out + eps) & (t_in <= 1 + eps) & (t_out >= -eps)
            # Entering or leaving through an edge or corner (two faces at once), or only grazing the box.
            second_in = np.sort(enter, axis=2)[..., -2] if n > 1 else np.full_like(t_in, -np.inf)
            second_out = np.sort(leave, axis=2)[..., 1] if n > 1 else np.full_like(t_out, np.inf)
            degenerate = ((np.abs(t_out - t_in) < eps)
                          | ((t_in - second_in < eps) & (t_in > -eps) & (t_in < 1 + eps))
                          | ((second_out - t_out < eps) & (t_out > -eps) & (t_out < 1 + eps)))
            e_amb = np.flatnonzero((near & degenerate).any(axis=1))
            ambiguous[s + e_amb] = True
            e, k = np.nonzero(near)
            near_s.append(e + s)
            near_k.append(k)
            valid = np.maximum(t_in[e, k], 0.0) <= np.minimum(t_out[e, k], 1.0)
            e, k = e[valid], k[valid]
            vin = np.take_along_axis(v[e, 0], d_in[e, k, None], 1)[:, 0]
            vout = np.take_along_axis(v[e, 0], d_out[e, k, None], 1)[:, 0]
            # The plane of each break point: dimension and coordinate, or -1 for an end point.
            dim_in = np.where(t_in[e, k] > 0, d_in[e, k], -1)
            dim_out = np.where(t_out[e, k] < 1, d_out[e, k], -1)
            val_in = np.where(vin > 0, boxes[k, d_in[e, k], 0], boxes[k, d_in[e, k], 1])
            val_out = np.where(vout > 0, boxes[k, d_out[e, k], 1], boxes[k, d_out[e, k], 0])
            segs += [e + s, e + s]
            ts += [np.maximum(t_in[e, k], 0.0), np.minimum(t_out[e, k], 1.0)]
            planes += [np.stack([dim_in, np.where(dim_in >= 0, val_in, 0.0)], axis=1),
                       np.stack([dim_out, np.where(dim_out >= 0, val_out, 0.0)], axis=1)]
        seg = np.concatenate(segs)
        met_ids = np.unique(seg)
        seg = np.concatenate([seg, met_ids, met_ids])
        t = np.concatenate([*ts, np.zeros(met_ids.size), np.ones(met_ids.size)])
        plane = np.concatenate([*planes, np.tile([-1.0, 0.0], (2 * met_ids.size, 1))])
        met = np.zeros(n_seg, dtype=bool)
        met[met_ids] = True
        near_seg, near_reg = np.concatenate(near_s), np.concatenate(near_k)
        order = np.lexsort((near_reg, near_seg))
        return _Breaks(seg=seg, t=t, xy=None, plane=plane, met=met, ambiguous=ambiguous,
                       near_seg=near_seg[order], near_reg=near_reg[order])

    def _decide(self, brk: _Breaks, P, Q, r1, r2) -> tuple[np.ndarray, np.ndarray]:
        """Apply the split-point rule to the pieces between sorted break points (per segment); also say
        which segments have a piece too short or a midpoint too close to a boundary to trust rounding."""
        n_seg, tol = P.shape[0], self._tol
        ambiguous = np.zeros(n_seg, dtype=bool)
        order = np.lexsort((brk.t, brk.seg))
        seg, t = brk.seg[order], brk.t[order]
        V = Q - P
        length = np.linalg.norm(V, axis=1)
        same = seg[1:] == seg[:-1]
        gap = (t[1:] - t[:-1]) * length[seg[:-1]]
        if brk.plane is not None:
            # Two break points at (nearly) one place on different face planes: their order is rounding's.
            # Break points on one plane, or an end point and a plane exactly through it, are one place.
            plane = brk.plane[order]
            dim, val = plane[:, 0].astype(np.intp), plane[:, 1]
            face = dim >= 0
            end_pt = np.where((t == 0)[:, None], P[seg], Q[seg])
            on_end = face & ((t == 0) | (t == 1)) & (end_pt[np.arange(seg.size), np.maximum(dim, 0)] == val)
            a, b = slice(None, -1), slice(1, None)
            one_place = (((dim[a] == dim[b]) & (val[a] == val[b]))
                         | ((gap == 0) & ((~face[a] & on_end[b]) | (on_end[a] & ~face[b]))))
            ambiguous[seg[:-1][same & (gap < tol) & ~one_place]] = True
        nxt = np.flatnonzero(same & (t[1:] > t[:-1]))
        pseg = seg[nxt]
        ambiguous[pseg[gap[nxt] < tol]] = True
        if brk.xy is not None:
            # Midpoints from the break points themselves: exact along an edge between two vertices.
            xy = brk.xy[order]
            mid = (xy[nxt] + xy[nxt + 1]) / 2
        else:
            tm = (t[nxt] + t[nxt + 1]) / 2
            mid = P[pseg] + tm[:, None] * V[pseg]
        ambiguous |= self._near_midpoints(brk, pseg, mid, V)
        in1 = self._piece_in(r1[pseg], mid)
        in2 = self._piece_in(r2[pseg], mid)
        pos = np.arange(pseg.size)
        first_out1 = np.full(n_seg, np.iinfo(np.intp).max)
        last_out2 = np.full(n_seg, -1)
        np.minimum.at(first_out1, pseg[~in1], pos[~in1])
        np.maximum.at(last_out2, pseg[~in2], pos[~in2])
        return last_out2 < first_out1, ambiguous

    def _near_midpoints(self, brk: _Breaks, pseg, mid, V) -> np.ndarray:
        """Segments with a piece midpoint within rounding distance of a boundary it may not lie on
        exactly (a coordinate that does not move along the segment stays exact)."""
        ambiguous = np.zeros(V.shape[0], dtype=bool)
        first = np.searchsorted(brk.near_seg, pseg, "left")
        last = np.searchsorted(brk.near_seg, pseg, "right")
        piece, pair = _ragged(first, last - first)
        if piece.size == 0:
            return ambiguous
        s, k, m = pseg[piece], brk.near_reg[pair], mid[piece]
        tol = self._tol
        if brk.xy is None:
            lo, hi = self._box_array[k, :, 0], self._box_array[k, :, 1]
            close = np.all((m >= lo - tol) & (m <= hi + tol), axis=1)
            moving = V[s] != 0
            at_face = ((np.abs(m - lo) < tol) | (np.abs(m - hi) < tol)) & moving
            ambiguous[s[close & at_face.any(axis=1)]] = True
            return ambiguous
        _, _, _, no_vertical, no_horizontal, _ = self._edge_sets
        # Along a vertical segment, vertical edges are exactly where they are (x never changes); same
        # for horizontal ones.
        vertical, horizontal = V[s, 0] == 0, V[s, 1] == 0
        rel = np.where(vertical, no_vertical[k], np.where(horizontal, no_horizontal[k], self._boundaries[k]))
        close = shapely.dwithin(rel, shapely.points(m), tol)
        ambiguous[s[close]] = True
        return ambiguous

    def _piece_in(self, k: np.ndarray, mid: np.ndarray) -> np.ndarray:
        """Whether each midpoint lies in region k[i] (closed), the free region's closure for k = K."""
        res = np.zeros(k.size, dtype=bool)
        K = len(self.regions)
        for j in np.unique(k):
            sel = np.flatnonzero(k == j)
            m = mid[sel]
            if j == K:
                if self._all_boxes:
                    res[sel] = self._in_free_boxes(m)
                else:
                    res[sel] = shapely.intersects_xy(self.free_geometry, m[:, 0], m[:, 1])
            elif self.regions[j].is_box:
                bb = self.regions[j].box
                res[sel] = np.all((m >= bb[:, 0]) & (m <= bb[:, 1]), axis=1)
            else:
                res[sel] = shapely.intersects_xy(self._geometries[j], m[:, 0], m[:, 1])
        return res

    def _in_free_boxes(self, m: np.ndarray) -> np.ndarray:
        """Closure of D minus all boxes: m is in it unless boxes (and the outside of D) cover every orthant
        at m."""
        n_pts, n = m.shape
        boxes = self._box_array
        free = np.ones(n_pts, dtype=bool)
        if boxes.shape[0] == 0 or n_pts == 0:
            return free
        chunk = max(1, _CHUNK_ELEMENTS // max(1, boxes.shape[0] * n))
        D = self.bounds
        for s in range(0, n_pts, chunk):
            x = m[s:s + chunk, None, :]
            lo, hi = boxes[None, :, :, 0], boxes[None, :, :, 1]
            inside = (x >= lo) & (x <= hi)
            strict = (x > lo) & (x < hi)
            contains = inside.all(axis=2)
            interior = strict.all(axis=2).any(axis=1)
            touching = contains.any(axis=1) & ~interior
            free[s:s + chunk][interior] = False
            idx = np.flatnonzero(touching)
            if idx.size == 0:
                continue
            xc = x[idx]
            at_lo = (xc == lo) & contains[idx][:, :, None]      # box extends to the + side only
            at_hi = (xc == hi) & contains[idx][:, :, None]      # box extends to the - side only
            mid_ = strict[idx] & contains[idx][:, :, None]
            d_lo = xc[:, 0, :] == D[:, 0]
            d_hi = xc[:, 0, :] == D[:, 1]
            all_covered = np.ones(idx.size, dtype=bool)
            for signs in itertools.product((False, True), repeat=n):
                plus = np.array(signs)
                ok_dim = mid_ | np.where(plus, at_lo, at_hi)
                covered = ok_dim.all(axis=2).any(axis=1)
                covered |= np.where(plus, d_hi, d_lo).any(axis=1)
                all_covered &= covered
            free[s + idx] = ~all_covered
        return free
