"""Uniform and automaton-guided sampling of the configuration space ([PPFM §4.1.1, §4.3]).

The report's modified PRM draws i.i.d. samples whose distribution has support on all of D ([PPFM §4.1.1]);
probabilistic completeness ([PPFM §4.3]) rests on nothing else. This module keeps that guarantee while
spending most samples where the *specification* needs them. The roadmap is grown in batches; after each
batch the product T × B is read cheaply (:func:`product_reachability`: reachability from the initial
product states and one strongly-connected-component pass, no search) and the next batch is drawn from a
mixture (:class:`GuidedSampler`) of

- **uniform** samples over D — a fixed share (30 % by default), so the support stays all of D;
- **lead** samples along the cheapest accepting lasso of a coarse lattice abstraction × B
  (:class:`LatticeLead`), where the reached product stops following it (the lead of Bhatia, Kavraki
  and Vardi 2010);
- **region** samples inside the regions whose labels enable a transition that brings a reached
  automaton state closer to an accepting cycle (:class:`AutomatonGuide`; the biased sampling towards
  the next automaton state of Kantaros and Zavlanos, STyLuS*, 2020);
- **boundary pairs** straddling the boundary of those regions, closer than r, because a simple edge
  ([PPFM §4.1.3]) into a region needs a vertex on each side of its boundary, close together;
- **frontier** samples within r of reached roadmap vertices that have few edges (expansive-space
  sampling);
- **bridge** samples: midpoints of short segments whose two ends lie in regions that would end every
  reached automaton state's run (the bridge test of Hsu, Jiang, Reif and Sun 2003, with "obstacle" read
  off the automaton instead of the geometry), which lands samples in narrow passages.

The shares adapt to what each component achieved in earlier batches, the uniform share never dropping
below its floor. ``docs/guided_sampling.md`` describes the algorithm, its sources and the completeness
argument. :func:`guided_roadmap` builds a guided roadmap of m samples; :func:`plan_until_found` is the
anytime planner (uniform or guided). Everything here is plain numpy and scipy: OMPL stays inside
:mod:`ltlplan.roadmap.prm`, Spot inside :mod:`ltlplan.automata`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
import shapely
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from ltlplan.automata import BuchiAutomaton, buchi_automaton
from ltlplan.errors import InputError
from ltlplan.planning.product import product_arrays
from ltlplan.roadmap.transys import TransitionSystem
from ltlplan.world.regions import RegionMap

if TYPE_CHECKING:
    from ltlplan.planning.plan import Plan

SAMPLERS = ("uniform", "guided")
"""Names accepted by ``sampler=`` throughout ltlplan."""

# Rejection rounds before a draw falls back to uniform samples over D (which is always correct: it only
# weakens the bias, never the support).
_REJECTION_ROUNDS = 4


# --------------------------------------------------------------------------------------------------
# Mixture weights
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GuidanceShares:
    """Shares of each batch drawn by each component of the guided sampler ([PPFM §4.1.1, §4.3]).

    The shares must be non-negative and sum to 1. ``uniform`` must be positive: it is the fixed share
    that keeps the support of the sampling distribution equal to D, on which probabilistic completeness
    rests ([PPFM §4.3]). A component with nothing to do (no target region, no blocking region) hands its
    share to the uniform component, so the bias only ever weakens.
    """

    uniform: float = 0.3
    lead: float = 0.3
    region: float = 0.1
    boundary: float = 0.1
    frontier: float = 0.1
    bridge: float = 0.1

    def __post_init__(self) -> None:
        values = self.as_array()
        if not np.all(np.isfinite(values)) or np.any(values < 0):
            raise InputError(f"guidance shares must be non-negative numbers, got {self}", source="shares")
        if abs(values.sum() - 1.0) > 1e-9:
            raise InputError(f"guidance shares must sum to 1, got {values.sum():g}", source="shares")
        if self.uniform <= 0:
            raise InputError("the uniform share must be positive, so that every part of D can be sampled "
                             "(probabilistic completeness, [PPFM §4.3])", source="shares")

    def as_array(self) -> np.ndarray:
        """The shares in the order uniform, lead, region, boundary, frontier, bridge."""
        return np.array([self.uniform, self.lead, self.region, self.boundary, self.frontier, self.bridge],
                        dtype=float)


def _split_count(count: int, weights: np.ndarray) -> np.ndarray:
    """Split ``count`` into integers proportional to ``weights`` (largest remainder, deterministic)."""
    weights = np.asarray(weights, dtype=float)
    total = weights.sum()
    if count <= 0 or total <= 0:
        return np.zeros(len(weights), dtype=np.int64)
    exact = count * weights / total
    base = np.floor(exact).astype(np.int64)
    rest = count - int(base.sum())
    # Ties go to the earlier component, so the split never depends on floating-point noise in the order.
    order = np.lexsort((np.arange(len(weights)), -(exact - base)))
    base[order[:rest]] += 1
    return base


# --------------------------------------------------------------------------------------------------
# Geometry: where samples can be put
# --------------------------------------------------------------------------------------------------


def _reflect_into(points: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Mirror points that left the box D back across its faces (then clip against round-off).

    Mirroring instead of clipping keeps the density smooth near the boundary of D rather than piling
    mass onto its faces, and never increases a point's distance to where it was drawn from.
    """
    lo, hi = bounds[:, 0], bounds[:, 1]
    points = np.where(points < lo, 2 * lo - points, points)
    points = np.where(points > hi, 2 * hi - points, points)
    return np.clip(points, lo, hi)


def _ball(count: int, dim: int, radius: float, rng: np.random.Generator) -> np.ndarray:
    """``count`` points uniform in the n-ball of ``radius`` around the origin."""
    direction = rng.standard_normal((count, dim))
    direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-300)
    return direction * (radius * rng.random((count, 1)) ** (1.0 / dim))


@dataclass(frozen=True, eq=False)
class RegionGeometry:
    """Sampling data for the regions of a map: pieces to sample interiors, elements to sample boundaries.

    Region ``k`` is ``region_map.regions[k]``; index ``len(regions)`` is the free region ([spec §1]).
    Interiors are cut into pieces that are easy to sample exactly: boxes (any n) and triangles (2-D
    polygons, by constrained Delaunay triangulation, holes respected). Boundaries are cut into elements:
    box faces (any n) and polygon ring segments (2-D); elements lying on the boundary of D are left out,
    since no simple edge can cross there.

    Attributes
    ----------
    region_map
        The map.
    volumes
        (K + 1,) area or volume of every region, the free region last.
    piece_region, piece_kind, piece_data, piece_measure
        Interior pieces: owning region, 0 for a box / 1 for a triangle, an (P, 3, n) array holding
        ``[lo, hi, unused]`` for boxes and the three corners for triangles, and the piece's volume.
    element_region, element_origin, element_span, element_normal, element_measure
        Boundary elements. A face of a box is ``origin + u * span`` with ``u`` uniform in [0, 1]^n
        (``span`` is 0 along the face's axis); a segment is ``origin + t * span`` with ``t`` in [0, 1]
        (the same formula, with the span along the segment). ``normal`` is a unit normal.
    """

    region_map: RegionMap
    volumes: np.ndarray
    piece_region: np.ndarray
    piece_kind: np.ndarray
    piece_data: np.ndarray
    piece_measure: np.ndarray
    element_region: np.ndarray
    element_origin: np.ndarray
    element_span: np.ndarray
    element_normal: np.ndarray
    element_measure: np.ndarray
    element_is_segment: np.ndarray

    @property
    def num_regions(self) -> int:
        """K + 1: the regions of the map and the free region."""
        return len(self.region_map.regions) + 1

    @property
    def free_index(self) -> int:
        return len(self.region_map.regions)

    @classmethod
    def from_region_map(cls, region_map: RegionMap) -> RegionGeometry:
        """Precompute the pieces and boundary elements of every region of ``region_map``."""
        bounds = np.asarray(region_map.bounds, dtype=float)
        dim = bounds.shape[0]
        lo_d, hi_d = bounds[:, 0], bounds[:, 1]
        extent = hi_d - lo_d
        tol = 1e-12 * max(float(extent.max()), 1.0)
        p_region, p_kind, p_data, p_measure = [], [], [], []
        e_region, e_origin, e_span, e_normal, e_measure, e_segment = [], [], [], [], [], []
        volumes = np.zeros(len(region_map.regions) + 1)
        for k, region in enumerate(region_map.regions):
            if region.box is not None:
                box = np.asarray(region.box, dtype=float)
                lo, hi = box[:, 0], box[:, 1]
                volumes[k] = float(np.prod(hi - lo))
                p_region.append(k)
                p_kind.append(0)
                p_data.append(np.stack([lo, hi, np.zeros(dim)]))
                p_measure.append(volumes[k])
                for axis in range(dim):
                    for side, value in ((0, lo[axis]), (1, hi[axis])):
                        if abs(value - (lo_d[axis] if side == 0 else hi_d[axis])) <= tol:
                            continue
                        origin = lo.copy()
                        origin[axis] = value
                        span = hi - lo
                        span[axis] = 0.0
                        normal = np.zeros(dim)
                        normal[axis] = 1.0
                        e_region.append(k)
                        e_origin.append(origin)
                        e_span.append(span)
                        e_normal.append(normal)
                        e_measure.append(float(np.prod(np.delete(hi - lo, axis))))
                        e_segment.append(False)
                continue
            polygon = region.geometry
            volumes[k] = float(polygon.area)
            triangles = shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))
            corners = shapely.get_coordinates(triangles).reshape(len(triangles), 4, 2)[:, :3]
            areas = shapely.area(triangles)
            keep = areas > 0
            for tri, area in zip(corners[keep], areas[keep], strict=True):
                p_region.append(k)
                p_kind.append(1)
                p_data.append(tri)
                p_measure.append(float(area))
            for ring in shapely.get_rings(polygon):
                coords = shapely.get_coordinates(ring)
                a, b = coords[:-1], coords[1:]
                span = b - a
                length = np.linalg.norm(span, axis=1)
                on_d = np.zeros(len(a), dtype=bool)
                for axis in range(2):
                    for value in (lo_d[axis], hi_d[axis]):
                        on_d |= (np.abs(a[:, axis] - value) <= tol) & (np.abs(b[:, axis] - value) <= tol)
                keep = (length > 0) & ~on_d
                normal = np.stack([-span[:, 1], span[:, 0]], axis=1) / np.maximum(length, 1e-300)[:, None]
                for i in np.flatnonzero(keep):
                    e_region.append(k)
                    e_origin.append(a[i])
                    e_span.append(span[i])
                    e_normal.append(normal[i])
                    e_measure.append(float(length[i]))
                    e_segment.append(True)
        volumes[-1] = max(float(np.prod(extent)) - volumes[:-1].sum(), 0.0)

        def stack(rows: list, shape: tuple[int, ...]) -> np.ndarray:
            return np.array(rows, dtype=float).reshape((len(rows),) + shape)

        return cls(
            region_map=region_map,
            volumes=volumes,
            piece_region=np.array(p_region, dtype=np.int64),
            piece_kind=np.array(p_kind, dtype=np.int64),
            piece_data=stack(p_data, (3, dim)),
            piece_measure=np.array(p_measure, dtype=float),
            element_region=np.array(e_region, dtype=np.int64),
            element_origin=stack(e_origin, (dim,)),
            element_span=stack(e_span, (dim,)),
            element_normal=stack(e_normal, (dim,)),
            element_measure=np.array(e_measure, dtype=float),
            element_is_segment=np.array(e_segment, dtype=bool),
        )

    # -- draws ------------------------------------------------------------------------------------

    def uniform(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """``count`` i.i.d. points uniform over the box D ([PPFM §4.1.1])."""
        bounds = np.asarray(self.region_map.bounds, dtype=float)
        return bounds[:, 0] + rng.random((count, bounds.shape[0])) * (bounds[:, 1] - bounds[:, 0])

    def in_regions(self, weights: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
        """``count`` points: a region drawn with probability ∝ ``weights`` ((K + 1,)), then a point
        uniform inside it (the free region by rejection from D, falling back to uniform over D)."""
        dim = self.region_map.dim
        out = np.empty((count, dim))
        if count == 0:
            return out
        choice = rng.choice(self.num_regions, size=count, p=weights / weights.sum())
        for k in np.unique(choice):
            rows = np.flatnonzero(choice == k)
            out[rows] = self._inside(int(k), len(rows), rng)
        return out

    def _inside(self, k: int, count: int, rng: np.random.Generator) -> np.ndarray:
        if k == self.free_index:
            return self._rejection(lambda idx: idx == k, count, rng)
        pieces = np.flatnonzero(self.piece_region == k)
        measure = self.piece_measure[pieces]
        if measure.sum() <= 0:
            return self.uniform(count, rng)
        pick = pieces[rng.choice(len(pieces), size=count, p=measure / measure.sum())]
        data = self.piece_data[pick]
        u = rng.random((count, 2))
        # Box: lo + u (hi − lo). Triangle: fold the unit square onto the unit simplex, then barycentric.
        box_points = data[:, 0] + rng.random((count, self.region_map.dim)) * (data[:, 1] - data[:, 0])
        fold = u.sum(axis=1) > 1
        u[fold] = 1 - u[fold]
        tri_points = data[:, 0] + u[:, :1] * (data[:, 1] - data[:, 0]) + u[:, 1:] * (data[:, 2] - data[:, 0])
        return np.where((self.piece_kind[pick] == 0)[:, None], box_points, tri_points)

    def _rejection(self, accept, count: int, rng: np.random.Generator) -> np.ndarray:
        """Uniform points of D whose region index passes ``accept``; uniform over D after a few rounds."""
        found: list[np.ndarray] = []
        need = count
        for _ in range(_REJECTION_ROUNDS):
            if need <= 0:
                break
            trial = self.uniform(max(4 * need, 16), rng)
            good = trial[accept(self.region_map.region_index(trial))][:need]
            found.append(good)
            need -= len(good)
        if need > 0:
            found.append(self.uniform(need, rng))
        return np.concatenate(found) if found else np.empty((0, self.region_map.dim))

    def straddling_pairs(self, weights: np.ndarray, pairs: int, radius: float,
                         rng: np.random.Generator) -> np.ndarray:
        """``2 * pairs`` points: pairs on opposite sides of a region boundary, at most ``radius`` apart.

        A boundary element of region k is drawn with probability ∝ ``weights[k]`` × its share of k's
        boundary, a point b uniform on it, and the pair is ``b + u1``, ``b − u2`` with ``u1``, ``u2``
        uniform in the half-ball of radius r/2 on the outer and inner side. Such a pair can carry the
        simple edge into the region ([PPFM §4.1.3]) that uniform sampling needs many samples to produce.
        Regions without boundary elements (the free region, regions covering D) get uniform points.
        """
        dim = self.region_map.dim
        if pairs == 0:
            return np.empty((0, dim))
        has = np.zeros(self.num_regions, dtype=bool)
        has[np.unique(self.element_region)] = True
        w = np.where(has, weights, 0.0)
        if w.sum() <= 0:
            return self.uniform(2 * pairs, rng)
        per_region = np.bincount(self.element_region, weights=self.element_measure,
                                 minlength=self.num_regions)
        p_element = w[self.element_region] * self.element_measure / per_region[self.element_region]
        pick = rng.choice(len(self.element_region), size=pairs, p=p_element / p_element.sum())
        u = rng.random((pairs, dim))
        base = self.element_origin[pick] + u * self.element_span[pick]
        segment = self.element_is_segment[pick]
        if segment.any():
            # A segment is origin + t · span with one parameter t, not one per coordinate.
            t = u[segment, :1]
            base[segment] = self.element_origin[pick[segment]] + t * self.element_span[pick[segment]]
        normal = self.element_normal[pick]
        out1 = _ball(pairs, dim, radius / 2, rng)
        out2 = _ball(pairs, dim, radius / 2, rng)
        side1 = np.sign(np.einsum("ij,ij->i", out1, normal))[:, None]
        side2 = np.sign(np.einsum("ij,ij->i", out2, normal))[:, None]
        side1[side1 == 0] = 1
        side2[side2 == 0] = 1
        first = base + side1 * out1
        second = base - side2 * out2
        bounds = np.asarray(self.region_map.bounds, dtype=float)
        return _reflect_into(np.concatenate([first, second]), bounds)

    def near(self, centres: np.ndarray, weights: np.ndarray, count: int, radius: float,
             rng: np.random.Generator) -> np.ndarray:
        """``count`` points uniform in the r-ball of a centre drawn with probability ∝ ``weights``,
        mirrored back into D."""
        dim = self.region_map.dim
        if count == 0 or len(centres) == 0 or weights.sum() <= 0:
            return self.uniform(count, rng) if count else np.empty((0, dim))
        pick = rng.choice(len(centres), size=count, p=weights / weights.sum())
        points = centres[pick] + _ball(count, dim, radius, rng)
        return _reflect_into(points, np.asarray(self.region_map.bounds, dtype=float))

    def toward(self, centres: np.ndarray, weights: np.ndarray, blocking: np.ndarray, count: int,
               radius: float, rng: np.random.Generator) -> np.ndarray:
        """``count`` steps from the reached roadmap towards target regions (RRT-style extension).

        A goal point g is drawn inside a region chosen with probability ∝ ``weights`` ((K + 1,)); the
        reached vertex c nearest to g takes a step of length ≤ r towards it, jittered by a ball of
        radius r/4. A step that ends in a ``blocking`` region is replaced by a point of the r-ball around
        c, so a wall in the way makes the sampler explore around c instead of piling samples into the wall.
        This is the biased sampling of STyLuS* (Kantaros and Zavlanos 2020) towards the region the next
        automaton state needs, from the closest node of the current roadmap.
        """
        dim = self.region_map.dim
        if count == 0:
            return np.empty((0, dim))
        if len(centres) == 0 or weights.sum() <= 0:
            return self.uniform(count, rng)
        goals = self.in_regions(weights, count, rng)
        _, nearest = cKDTree(centres).query(goals)
        start = centres[nearest]
        gap = goals - start
        length = np.linalg.norm(gap, axis=1, keepdims=True)
        step = radius * (0.5 + 0.5 * rng.random((count, 1)))
        scale = np.minimum(1.0, step / np.maximum(length, 1e-300))
        points = start + scale * gap + _ball(count, dim, radius / 4, rng)
        bounds = np.asarray(self.region_map.bounds, dtype=float)
        points = _reflect_into(points, bounds)
        stuck = blocking[self.region_map.region_index(points)]
        if stuck.any():
            points[stuck] = _reflect_into(start[stuck] + _ball(int(stuck.sum()), dim, radius, rng), bounds)
        return points

    def bridge(self, blocking: np.ndarray, count: int, radius: float, rng: np.random.Generator) -> np.ndarray:
        """``count`` bridge-test samples (Hsu et al. 2003): midpoints of segments whose ends both lie in
        ``blocking`` regions ((K + 1,) bool) while the midpoint does not.

        The first end is uniform over the blocking regions, the second a Gaussian step of deviation r/2
        from it, so the accepted midpoints lie in gaps narrower than about r between blocking regions:
        narrow passages. Rounds that find too few fall back to uniform points over D.
        """
        dim = self.region_map.dim
        if count == 0:
            return np.empty((0, dim))
        if not blocking.any() or blocking.all():
            return self.uniform(count, rng)
        weights = np.where(blocking, self.volumes, 0.0)
        if weights.sum() <= 0:
            return self.uniform(count, rng)
        bounds = np.asarray(self.region_map.bounds, dtype=float)
        found: list[np.ndarray] = []
        need = count
        for _ in range(_REJECTION_ROUNDS):
            if need <= 0:
                break
            trials = max(64 * need, 512)
            first = self.in_regions(weights, trials, rng)
            second = first + rng.standard_normal(first.shape) * (radius / 2)
            inside = np.all((second >= bounds[:, 0]) & (second <= bounds[:, 1]), axis=1)
            first, second = first[inside], second[inside]
            middle = (first + second) / 2
            idx = self.region_map.region_index(np.concatenate([second, middle]))
            ok = blocking[idx[: len(second)]] & ~blocking[idx[len(second):]]
            good = middle[ok][:need]
            found.append(good)
            need -= len(good)
        if need > 0:
            found.append(self.uniform(need, rng))
        return np.concatenate(found)


# --------------------------------------------------------------------------------------------------
# The automaton as a guide
# --------------------------------------------------------------------------------------------------


def _bfs_distance(adjacency: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Edge count of the shortest path from every state to a target state ((Q, Q) bool, (Q,) bool)."""
    distance = np.full(adjacency.shape[0], np.inf)
    distance[targets] = 0.0
    frontier = targets.copy()
    step = 0
    while frontier.any():
        step += 1
        predecessors = adjacency[:, frontier].any(axis=1) & np.isinf(distance)
        distance[predecessors] = step
        frontier = predecessors
    return distance


@dataclass(frozen=True, eq=False)
class AutomatonGuide:
    """Which regions move which automaton states towards acceptance ([PPFM §4.3]; Bhatia et al. 2010).

    Only transitions that some region of the map can enable count (a guard ``goal1 & goal2`` cannot
    hold on a map whose regions carry one goal each).

    Attributes
    ----------
    automaton
        The state-based Büchi automaton B of the formula ([spec §4]).
    region_table
        (K + 1, Q, Q) bool: reading the label of region k enables q → q2 (free region last).
    distance
        (Q,) BFS distance, in automaton transitions, to a *live* accepting state: one that lies on a
        cycle, so that it can be visited infinitely often. ``inf`` where none is reachable.
    progress_distance
        (Q,) length of the shortest path of at least one transition to a live accepting state (for an
        accepting state: back to acceptance again).
    progress_moves
        (Q, Q) bool: q → q2 is a first step of such a shortest path (a *progress transition*).
    progress
        (K + 1, Q) bool: region k enables a progress transition out of q.
    dead
        (K + 1, Q) bool: region k enables no transition out of q at all (entering it ends every run).
    """

    automaton: BuchiAutomaton
    region_table: np.ndarray
    distance: np.ndarray
    progress_distance: np.ndarray
    progress_moves: np.ndarray
    progress: np.ndarray
    dead: np.ndarray

    @classmethod
    def build(cls, automaton: BuchiAutomaton, region_labels: Sequence[frozenset[str]]) -> AutomatonGuide:
        """Analyse ``automaton`` against the label sets of the map's regions (free region last)."""
        table = automaton.transitions_for(list(region_labels))
        nq = automaton.num_states
        if nq == 0:
            empty = np.zeros((len(region_labels), 0), dtype=bool)
            return cls(automaton, table, np.zeros(0), np.zeros(0), np.zeros((0, 0), dtype=bool), empty, empty)
        graph = table.any(axis=0)
        _, comp = csgraph.connected_components(sp.csr_matrix(graph), directed=True, connection="strong")
        comp_size = np.bincount(comp, minlength=nq)
        on_cycle = (comp_size[comp] > 1) | np.diag(graph)
        live = automaton.accepting & on_cycle
        distance = _bfs_distance(graph, live)
        with np.errstate(invalid="ignore"):
            through = np.where(graph, 1.0 + distance[None, :], np.inf)
        progress_distance = through.min(axis=1)
        best = graph & (through == progress_distance[:, None]) & np.isfinite(progress_distance)[:, None]
        progress = (table & best[None]).any(axis=2)
        dead = ~table.any(axis=2)
        return cls(automaton, table, distance, progress_distance, best, progress, dead)

    def lead(self, reached_states: np.ndarray) -> np.ndarray:
        """(Q,) bool: the automaton states that progress transitions lead to from ``reached_states``.

        This is the *lead* of Bhatia, Kavraki and Vardi (2010) read off the automaton alone: every state of
        a shortest way from what the roadmap reaches now to an accepting cycle, and around that cycle.
        """
        lead = reached_states & np.isfinite(self.progress_distance)
        frontier = lead.copy()
        while frontier.any():
            frontier = self.progress_moves[frontier].any(axis=0) & ~lead
            lead |= frontier
        return lead


@dataclass(frozen=True, eq=False)
class ProductReach:
    """Reachability in the product T × B from its initial states, without any search ([PPFM §4.3]).

    Attributes
    ----------
    reached
        (N, Q) bool: product state (vertex, automaton state) is reachable.
    found
        Whether an accepting lasso exists: some reachable accepting product state lies on a cycle
        (a strongly connected component with an edge; T has no self-loops, so of two or more states).
    """

    reached: np.ndarray
    found: bool

    @property
    def reached_vertices(self) -> np.ndarray:
        """(N,) bool: vertices reached in at least one automaton state."""
        return self.reached.any(axis=1)

    @property
    def reached_states(self) -> np.ndarray:
        """(Q,) bool: automaton states reached at some vertex."""
        return self.reached.any(axis=0)


def _label_tables(ts: TransitionSystem, automaton: BuchiAutomaton,
                  cache: dict[frozenset[str], np.ndarray] | None) -> np.ndarray:
    """(L, Q, Q) transition table for the label sets of ``ts``, reusing ``cache`` across batches."""
    if cache is None:
        return automaton.transitions_for(list(ts.label_sets))
    missing = [s for s in ts.label_sets if s not in cache]
    if missing:
        for labels, rows in zip(missing, automaton.transitions_for(missing), strict=True):
            cache[labels] = rows
    nq = automaton.num_states
    if not ts.label_sets:
        return np.zeros((0, nq, nq), dtype=bool)
    return np.stack([cache[s] for s in ts.label_sets])


def _product_graph(edges: np.ndarray, label_index: np.ndarray, tables: np.ndarray, n: int,
                   initial: np.ndarray, entry_cost: np.ndarray | None = None) -> sp.csr_matrix:
    """Sparse graph of the product of the lattice abstraction with an automaton ([spec §4]).

    Unlike :func:`~ltlplan.planning.product.product_arrays` (the roadmap's product, symmetric edge
    lengths, reachable part only), edges here cost the *entry* cost of their target cell and a virtual
    root joins all starts.

    State (v, q) has index ``v * Q + q``; (u, q) → (v, q2) for every edge {u, v} in either direction and
    every q → q2 enabled by the label of v (``tables[label_index[v], q, q2]``). One extra state, index
    n · Q, is a virtual root with an edge to every index in ``initial``, so one search covers them all.
    Vectorized over edges: every directed edge is repeated once per automaton move its target allows.
    With ``entry_cost`` ((n,) float) an edge into (v, ·) weighs ``entry_cost[v]``, else every edge is 1.
    """
    nq = tables.shape[1]
    size = n * nq
    edges = edges.reshape(-1, 2)
    src = np.concatenate([edges[:, 0], edges[:, 1]])
    dst = np.concatenate([edges[:, 1], edges[:, 0]])
    pairs = [np.argwhere(t) for t in tables]
    counts = np.array([len(p) for p in pairs], dtype=np.int64)
    all_pairs = np.concatenate(pairs) if counts.sum() else np.zeros((0, 2), dtype=np.int64)
    pair_start = np.cumsum(counts) - counts
    reps = counts[label_index[dst]]
    edge_of = np.repeat(np.arange(len(src)), reps)
    within = np.arange(int(reps.sum())) - np.repeat(np.cumsum(reps) - reps, reps)
    moves = all_pairs[pair_start[label_index[dst[edge_of]]] + within]
    p_src = src[edge_of] * nq + moves[:, 0]
    p_dst = dst[edge_of] * nq + moves[:, 1]
    root = np.full(len(initial), size)
    if entry_cost is None:
        data = np.ones(len(p_src) + len(initial), dtype=np.int8)
    else:
        data = np.concatenate([entry_cost[dst[edge_of]], np.ones(len(initial))])
    return sp.csr_matrix(
        (data,
         (np.concatenate([p_src, root]), np.concatenate([p_dst, initial]))),
        shape=(size + 1, size + 1),
    )


def product_reachability(ts: TransitionSystem, automaton: BuchiAutomaton, *,
                         cache: dict[frozenset[str], np.ndarray] | None = None) -> ProductReach:
    """Return which product states of T × B are reachable and whether an accepting lasso exists.

    The product ([spec §4]) has states (x, q); its initial states are (x0, q) for q ∈ δ(q_init, J(x0));
    (u, q) → (v, q2) whenever u → v is an edge of T and q → q2 is enabled by J(v). This is the cheap
    found-ness check of the anytime planner: one breadth-first search and one strongly-connected-component
    pass, vectorized over edges ([PPFM §4.3]).

    Parameters
    ----------
    ts
        The transition system (roadmap).
    automaton
        State-based Büchi automaton of the formula.
    cache
        Optional dict from label set to its (Q, Q) transition table, kept across calls so Spot is asked
        about each label set once.
    """
    n, nq = ts.num_states, automaton.num_states
    if nq == 0 or n == 0:
        return ProductReach(np.zeros((n, nq), dtype=bool), False)
    product = product_arrays(n, ts.edges, ts.edge_lengths, ts.label_index,
                             _label_tables(ts, automaton, cache), automaton.initial, automaton.accepting)
    reached = np.zeros(n * nq, dtype=bool)
    reached[product.states] = True
    found = False
    if product.accepting.any():
        _, comp = csgraph.connected_components(product.graph, directed=True, connection="strong")
        found = bool(np.any(np.bincount(comp)[comp[product.accepting]] > 1))
    return ProductReach(reached.reshape(n, nq), found)


# --------------------------------------------------------------------------------------------------
# A coarse lattice abstraction and its lead
# --------------------------------------------------------------------------------------------------

# Most lattice cells an abstraction may have; the lattice is refined (halving its spacing) until the
# abstract product has an accepting lasso or this size is reached.
_LATTICE_MAX_CELLS = 4096
# Candidate accepting states whose shortest cycle is measured when choosing the abstract lasso.
_LEAD_CANDIDATES = 8


def _shortest(graph: sp.csr_matrix, source: int) -> tuple[np.ndarray, np.ndarray]:
    dist, pred = csgraph.shortest_path(graph, method="D", indices=source, return_predecessors=True)
    return dist, pred


def _walk_back(pred: np.ndarray, source: int, target: int) -> list[int]:
    path = [target]
    while path[-1] != source:
        path.append(int(pred[path[-1]]))
    return path[::-1]


@dataclass(frozen=True, eq=False)
class LatticeLead:
    """The *lead* of Bhatia, Kavraki and Vardi (2010) on a lattice abstraction of the map ([PPFM §4.3]).

    D is cut into a regular grid of cells; the cell centres form a lattice roadmap whose edges join
    axis neighbours whose connecting segment is a simple edge ([PPFM §4.1.3]), each centre labelled like
    the map labels it. The product of this lattice with the Büchi automaton is small, and its cheapest
    accepting lasso (each step costing more next to walls) is a sequence of (cell, automaton state)
    pairs that the real roadmap can follow: the lead. The guided sampler puts samples in the cells where
    the reached part of the real product stops following the lead. The lattice only guides: a coarse
    lattice may miss a narrow passage (it is then refined) or find no lasso at all (then :meth:`build`
    returns None).

    Attributes
    ----------
    low, cell, shape
        Lower corner of D, the cell size per axis and the number of cells per axis.
    cells, states
        (S,) the lead: its cells (flat C-order index) and automaton states, the prefix first, then the
        cycle; the cycle closes from the last entry back to entry ``cycle_start``.
    cycle_start
        Index into the lead where its cycle begins.
    """

    low: np.ndarray
    cell: np.ndarray
    shape: np.ndarray
    cells: np.ndarray
    states: np.ndarray
    cycle_start: int

    @classmethod
    def build(cls, region_map: RegionMap, guide: AutomatonGuide, radius: float, *,
              max_cells: int = _LATTICE_MAX_CELLS) -> LatticeLead | None:
        """Build the lattice with spacing about r/2, refined until its product has an accepting lasso."""
        nq = guide.automaton.num_states
        if nq == 0:
            return None
        bounds = np.asarray(region_map.bounds, dtype=float)
        extent = bounds[:, 1] - bounds[:, 0]
        spacing = radius / 2
        previous = None
        while True:
            shape = np.maximum(2, np.ceil(extent / spacing - 1e-9)).astype(np.int64)
            if previous is not None and np.prod(shape) > max_cells:
                return None
            if previous is None and np.prod(shape) > max_cells:
                # Even the first lattice is too fine: coarsen it to the size limit.
                shape = np.maximum(2, np.floor(shape * (max_cells / np.prod(shape)) ** (1 / len(shape))))
                shape = shape.astype(np.int64)
            if previous is not None and np.array_equal(shape, previous):
                return None
            lead = cls._lead_on(region_map, guide, bounds, shape)
            if lead is not None:
                return lead
            previous = shape
            spacing /= 2

    @classmethod
    def _lead_on(cls, region_map: RegionMap, guide: AutomatonGuide, bounds: np.ndarray,
                 shape: np.ndarray) -> LatticeLead | None:
        nq = guide.automaton.num_states
        dim = len(shape)
        low = bounds[:, 0]
        cell = (bounds[:, 1] - low) / shape
        index = np.indices(tuple(shape)).reshape(dim, -1).T  # C order, like np.ravel_multi_index
        centres = low + (index + 0.5) * cell
        n = len(centres)
        region = np.asarray(region_map.region_index(centres), dtype=np.int64)
        strides = np.array([int(np.prod(shape[a + 1:])) for a in range(dim)], dtype=np.int64)
        pairs = [np.stack([np.flatnonzero(index[:, a] < shape[a] - 1),
                           np.flatnonzero(index[:, a] < shape[a] - 1) + strides[a]], axis=1)
                 for a in range(dim)]
        edges = np.concatenate(pairs)
        ok = np.asarray(region_map.simple_edges(centres[edges[:, 0]], centres[edges[:, 1]]), dtype=bool)
        edges = edges[ok]
        # Entering a cell costs 1 plus 2 per missing lattice neighbour (a wall, a region boundary that
        # cannot be crossed, the boundary of D): the lead keeps off walls, where half of every sample
        # around it would be wasted.
        degree = np.bincount(edges.ravel(), minlength=n)
        entry_cost = 1.0 + 2.0 * (2 * dim - degree)
        x0 = np.asarray(region_map.initial, dtype=float).reshape(1, -1)
        start_cell = int(cls._cell_index(x0, low, cell, shape)[0])
        k0 = int(region_map.region_index(x0)[0])
        start_q = np.flatnonzero(guide.region_table[k0, guide.automaton.initial])
        graph = _product_graph(edges, region, guide.region_table, n, start_cell * nq + start_q, entry_cost)
        size = n * nq
        dist, pred = _shortest(graph, size)
        _, comp = csgraph.connected_components(graph[:size, :size], directed=True, connection="strong")
        live = np.tile(guide.automaton.accepting, n) & (np.bincount(comp)[comp] > 1)
        live &= np.isfinite(dist[:size])
        candidates = np.flatnonzero(live)
        if len(candidates) == 0:
            return None
        candidates = candidates[np.argsort(dist[candidates], kind="stable")[:_LEAD_CANDIDATES]]
        inbound = graph[:size, :size].T.tocsr()
        best = None
        for e in candidates:
            cycle_dist, cycle_pred = _shortest(graph[:size, :size], int(e))
            into = inbound.indices[inbound.indptr[e]:inbound.indptr[e + 1]]
            into = into[np.isfinite(cycle_dist[into])]
            if len(into) == 0:
                continue
            closing = cycle_dist[into] + entry_cost[e // nq]
            last = int(into[np.argmin(closing)])
            total = dist[e] + closing.min()
            if best is None or total < best[0]:
                best = (total, int(e), last, cycle_pred)
        if best is None:
            return None
        _, e, last, cycle_pred = best
        prefix = _walk_back(pred, size, e)[1:]  # drop the virtual root
        cycle = _walk_back(cycle_pred, e, last)
        lead = np.array(prefix + cycle[1:], dtype=np.int64)
        return cls(low=low, cell=cell, shape=shape, cells=lead // nq, states=lead % nq,
                   cycle_start=len(prefix) - 1)

    @staticmethod
    def _cell_index(points: np.ndarray, low: np.ndarray, cell: np.ndarray, shape: np.ndarray) -> np.ndarray:
        idx = np.clip(np.floor((points - low) / cell).astype(np.int64), 0, shape - 1)
        return np.ravel_multi_index(tuple(idx.T), tuple(shape))

    def cell_of(self, points: np.ndarray) -> np.ndarray:
        """(N,) flat index of the cell holding each point (upper faces go to the last cell)."""
        return self._cell_index(np.atleast_2d(points), self.low, self.cell, self.shape)

    def centres(self, cells: np.ndarray) -> np.ndarray:
        """(M, n) centres of the given flat cell indices."""
        idx = np.stack(np.unravel_index(np.asarray(cells, dtype=np.int64), tuple(self.shape)), axis=1)
        return self.low + (idx + 0.5) * self.cell

    def gaps(self, points: np.ndarray, reached: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
        """Cells where the reached product stops following the lead, with sampling weights.

        Entry i of the lead is *covered* when some vertex in its cell is reached in its automaton state
        (``reached``: (N, Q) from :class:`ProductReach`). A gap starts at every uncovered entry whose
        predecessor is covered; the predecessor and the ``window`` entries from the gap on are returned,
        weighted ∝ 1 / (1 + j / 8) at j entries past the gap, so more samples go where the reached
        roadmap ends than further ahead. A fully covered lead (whose cycle the roadmap has not
        closed) returns all its cells, equally weighted.

        Returns
        -------
        cells, weights
            (M,) flat cell indices (possibly repeated) and (M,) positive weights.
        """
        nq = reached.shape[1]
        v, q = np.nonzero(reached)
        covered_ids = np.unique(self.cell_of(points[v]) * nq + q)
        covered = np.isin(self.cells * nq + self.states, covered_ids)
        if covered.all():
            return self.cells.copy(), np.ones(len(self.cells))
        previous = np.concatenate([[True], covered[:-1]])
        starts = np.flatnonzero(~covered & previous)
        offsets = np.arange(-1, max(window, 1))
        ahead = np.clip(starts[:, None] + offsets[None, :], 0, len(self.cells) - 1).ravel()
        weights = np.tile(1.0 / (1.0 + np.maximum(offsets, 0) / 8.0), len(starts))
        return self.cells[ahead], weights

# --------------------------------------------------------------------------------------------------
# The guided sampler
# --------------------------------------------------------------------------------------------------


_COMPONENTS = ("uniform", "lead", "region", "boundary", "frontier", "bridge")


@dataclass(eq=False)
class GuidedSampler:
    """Batch sampler biased by the product T × B read after the previous batch ([PPFM §4.1.1, §4.3]).

    A :data:`ltlplan.roadmap.prm.BatchSampler`: ``sampler(rng, count)`` returns a (count, n) array of points
    of D. Call :meth:`observe` with the current roadmap before each batch; until the first call the
    roadmap is taken to be x0 alone. Each batch is a mixture (see :class:`GuidanceShares`) of uniform
    samples over D; steps from the reached roadmap towards the *target regions* (those whose labels
    enable a progress transition of the lead, :meth:`AutomatonGuide.lead`); samples inside and on the
    boundary of the target regions; samples near the reached frontier of the roadmap; and bridge-test
    samples in narrow passages between regions that no reached automaton state may enter. The uniform
    share keeps the support of every batch equal to D, so probabilistic completeness ([PPFM §4.3]) is
    kept. All randomness comes from the ``rng`` of each call: the same seed gives the same samples.

    Parameters
    ----------
    region_map
        The environment ([PPFM §3]).
    automaton
        Büchi automaton of the specification.
    radius
        The PRM connection radius r ([PPFM §4.1.2]); steps, boundary pairs and frontier samples stay
        within it.
    shares
        Mixture weights before adaptation; ``shares.uniform`` is also the floor of the uniform share.
    adaptive
        Adapt the shares to what each component achieved in the previous batches (see :meth:`rates`).

    Attributes
    ----------
    counts
        (6,) samples drawn so far by each component, in the order of :data:`COMPONENTS`.
    hits, draws
        (6,) exponentially decayed counts of useful samples and of all samples per component.
    """

    region_map: RegionMap
    automaton: BuchiAutomaton
    radius: float
    shares: GuidanceShares = field(default_factory=GuidanceShares)
    adaptive: bool = True
    geometry: RegionGeometry = field(init=False, repr=False)
    guide: AutomatonGuide = field(init=False, repr=False)
    lattice: LatticeLead | None = field(init=False, repr=False)
    counts: np.ndarray = field(init=False, repr=False)
    hits: np.ndarray = field(init=False, repr=False)
    draws: np.ndarray = field(init=False, repr=False)
    _cache: dict = field(init=False, default_factory=dict, repr=False)
    _reach: ProductReach | None = field(init=False, default=None, repr=False)
    _ts: TransitionSystem | None = field(init=False, default=None, repr=False)
    _pending: tuple[int, np.ndarray, np.ndarray] | None = field(init=False, default=None, repr=False)

    def __post_init__(self) -> None:
        if isinstance(self.radius, bool) or not (self.radius > 0 and math.isfinite(self.radius)):
            raise InputError(f"must be a positive number, got {self.radius!r}", source="radius")
        self.__name__ = "guided"  # the name the roadmap's stats record for this sampler
        self.geometry = RegionGeometry.from_region_map(self.region_map)
        self.guide = AutomatonGuide.build(self.automaton, self.region_map.region_labels)
        self.lattice = LatticeLead.build(self.region_map, self.guide, self.radius)
        self.counts = np.zeros(len(_COMPONENTS), dtype=np.int64)
        self.hits = np.zeros(len(_COMPONENTS))
        self.draws = np.zeros(len(_COMPONENTS))

    def observe(self, ts: TransitionSystem) -> ProductReach:
        """Read the product of the current roadmap ``ts`` with the automaton; return its reachability.

        Also scores the previous batch, if ``ts`` holds it: a sample was *useful* if it is reached in the
        product and either lies more than r/2 from every vertex reached before (it extends the reached
        part of the roadmap) or is reached in an automaton state not reached before (progress).
        """
        before_states, before_points, _ = self._state()
        reach = product_reachability(ts, self.automaton, cache=self._cache)
        if self._pending is not None:
            start, points, component = self._pending
            self._pending = None
            end = start + len(points)
            if ts.num_states >= end and np.array_equal(np.asarray(ts.points)[start:end], points):
                reached = reach.reached[start:end]
                useful = (reached & ~before_states[None, :]).any(axis=1) if before_states.size else \
                    np.zeros(len(points), dtype=bool)
                candidates = np.flatnonzero(reached.any(axis=1) & ~useful)
                if len(candidates):
                    distance, _ = cKDTree(before_points).query(points[candidates])
                    useful[candidates[distance > self.radius / 2]] = True
                # Halve the past per batch: batches grow geometrically, so recent ones dominate anyway.
                self.hits = 0.5 * self.hits + np.bincount(component, weights=useful, minlength=len(self.hits))
                self.draws = 0.5 * self.draws + np.bincount(component, minlength=len(self.draws))
        self._ts = ts
        self._reach = reach
        return reach

    def rates(self) -> np.ndarray:
        """(6,) estimated fraction of useful samples per component, shrunk towards the pooled rate of all
        components by two pseudo-samples (so an untried component starts at the pooled rate).

        With ``adaptive`` the shares are the base shares times these rates, renormalised, with the uniform
        share never below its base value: a cost-sensitive adaptive hybrid of samplers in the spirit of
        Hsu, Sánchez-Ante and Sun (2005), rewarding what extends the reached product.
        """
        pooled = (self.hits.sum() + 1.0) / (self.draws.sum() + 2.0)
        return (self.hits + 2.0 * pooled) / (self.draws + 2.0)

    def target_weights(self, reached_states: np.ndarray) -> np.ndarray:
        """(K + 1,) weight of every region: each state of the lead counts once, split evenly between the
        regions that enable its progress transitions."""
        if reached_states.size == 0:
            return np.zeros(self.geometry.num_regions)
        lead = self.guide.lead(reached_states).astype(float)
        progress = self.guide.progress.astype(float)  # (K + 1, Q)
        per_state = progress.sum(axis=0)
        share = np.divide(lead, per_state, out=np.zeros_like(lead), where=per_state > 0)
        return progress @ share

    def blocking_regions(self, reached_states: np.ndarray) -> np.ndarray:
        """(K + 1,) bool: regions whose label ends the run of every reached automaton state."""
        if not reached_states.any():
            return np.zeros(self.geometry.num_regions, dtype=bool)
        return self.guide.dead[:, reached_states].all(axis=1)

    def _state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reached automaton states, the reached vertices, and the vertices' frontier weights."""
        if self._reach is None or self._ts is None:
            # Before any roadmap: only x0 exists, in the automaton states that reading J(x0) leads to.
            x0 = np.asarray(self.region_map.initial, dtype=float).reshape(1, -1)
            if self.automaton.num_states == 0:
                return np.zeros(0, dtype=bool), x0, np.zeros(1)
            k0 = int(self.region_map.region_index(x0)[0])
            states = self.guide.region_table[k0, self.automaton.initial]
            return states, x0, np.full(1, float(states.any()))
        reach, ts = self._reach, self._ts
        reached = reach.reached_vertices
        degree = np.bincount(np.asarray(ts.edges, dtype=np.int64).ravel(), minlength=ts.num_states)
        # Few edges mark the edge of the explored space (expansive-space sampling): a vertex at the mouth
        # of a passage, next to a region boundary or out on its own has few simple edges.
        weight = 1.0 / (1.0 + degree[reached]) ** 2
        return reach.reached_states, np.asarray(ts.points)[reached], weight

    def plan_counts(self, count: int) -> np.ndarray:
        """Split ``count`` samples between the components (see :data:`COMPONENTS`), given the last
        observation; components with nothing to aim at hand their share to the uniform one."""
        states, _, centre_weights = self._state()
        return self._split(count, self.target_weights(states), self.blocking_regions(states), centre_weights)

    def _split(self, count: int, targets: np.ndarray, blocking: np.ndarray,
               centre_weights: np.ndarray) -> np.ndarray:
        shares = self.shares.as_array().copy()
        has_boundary = np.zeros(self.geometry.num_regions, dtype=bool)
        has_boundary[np.unique(self.geometry.element_region)] = True
        idle = [
            targets.sum() <= 0 or centre_weights.sum() <= 0,
            targets.sum() <= 0,
            (targets * has_boundary).sum() <= 0,
            centre_weights.sum() <= 0,
            not blocking.any() or bool(blocking.all()),
        ]
        for component, is_idle in enumerate(idle, start=1):
            if is_idle:
                shares[0] += shares[component]
                shares[component] = 0.0
        if self.adaptive:
            shares = shares * self.rates()
            shares /= shares.sum()
            floor = self.shares.uniform
            if shares[0] < floor:
                shares[1:] *= (1.0 - floor) / max(shares[1:].sum(), 1e-300)
                shares[0] = floor
        split = _split_count(count, shares)
        if split[3] % 2:  # boundary samples come in pairs
            split[3] -= 1
            split[2 if shares[2] > 0 else 0] += 1
        if count > 0 and split[0] == 0:
            # A batch of one to three samples rounds the uniform share down to nothing; every batch keeps
            # at least one uniform sample, so the uniform samples grow without bound ([PPFM §4.3]).
            split[int(np.argmax(split))] -= 1
            split[0] = 1
        return split

    def _lead_samples(self, centres: np.ndarray, targets: np.ndarray, blocking: np.ndarray, count: int,
                      rng: np.random.Generator) -> np.ndarray:
        """Samples where the reached product leaves the lattice lead; RRT-like steps without a lead."""
        dim = self.region_map.dim
        if count == 0:
            return np.empty((0, dim))
        lattice = self.lattice
        if lattice is None or self._reach is None or self._ts is None:
            if lattice is not None:  # before any roadmap: the lead starts at x0
                cells = lattice.cells[: int(np.ceil(self.radius / lattice.cell.min())) + 1]
                weights = np.ones(len(cells))
            else:
                return self.geometry.toward(centres, targets, blocking, count, self.radius, rng)
        else:
            # Look ahead far enough that the batch lays about one sample in every cell of its stretch of
            # the lead (cells are r/2 apart, so consecutive samples are within r), never less than r.
            window = max(int(np.ceil(self.radius / lattice.cell.min())), count)
            cells, weights = lattice.gaps(np.asarray(self._ts.points), self._reach.reached, window)
        # Stratified, not i.i.d., over the lead's cells: every cell of the stretch gets its share, so the
        # samples form a chain along the lead instead of leaving holes that cut it (a chain one sample per
        # cell long reaches furthest per batch; two per cell were measured to need more samples).
        per_cell = _split_count(count, weights)
        pick = lattice.centres(np.repeat(cells, per_cell))
        points = pick + (rng.random((count, dim)) - 0.5) * lattice.cell
        return _reflect_into(points, np.asarray(self.region_map.bounds, dtype=float))

    def __call__(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """Return ``count`` samples, (count, n), drawn with ``rng`` under the last observation's guidance."""
        dim = self.region_map.dim
        if count <= 0:
            return np.empty((0, dim))
        states, centres, centre_weights = self._state()
        targets = self.target_weights(states)
        blocking = self.blocking_regions(states)
        n_uniform, n_lead, n_region, n_boundary, n_frontier, n_bridge = \
            self._split(count, targets, blocking, centre_weights)
        geometry = self.geometry
        parts = [
            geometry.uniform(n_uniform, rng),
            self._lead_samples(centres, targets, blocking, n_lead, rng),
            geometry.in_regions(targets, n_region, rng) if n_region else np.empty((0, dim)),
            geometry.straddling_pairs(targets, n_boundary // 2, self.radius, rng),
            geometry.near(centres, centre_weights, n_frontier, self.radius, rng),
            geometry.bridge(blocking, n_bridge, self.radius, rng),
        ]
        sizes = [len(p) for p in parts]
        self.counts += sizes
        points = np.concatenate(parts)
        start = self._ts.num_states if self._ts is not None else 1
        self._pending = (start, points, np.repeat(np.arange(len(parts)), sizes))
        return points


COMPONENTS = _COMPONENTS
"""Names of the guided sampler's mixture components, in the order of :class:`GuidanceShares`."""


def _automaton_for(region_map: RegionMap, formula: str | BuchiAutomaton) -> BuchiAutomaton:
    if isinstance(formula, BuchiAutomaton):
        return formula
    return buchi_automaton(formula, region_map.propositions)


def _check_sampler(sampler: str) -> str:
    if sampler not in SAMPLERS:
        raise InputError(f"unknown sampler {sampler!r}; known: {', '.join(SAMPLERS)}", source="sampler")
    return sampler


def _check_positive_int(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise InputError(f"must be a positive integer, got {value!r}", source=name)
    return int(value)


def guided_roadmap(region_map: RegionMap, formula: str | BuchiAutomaton, samples: int, radius: float, *,
                   seed: int = 0, shares: GuidanceShares | None = None, first: int = 10,
                   growth: float = 1.5) -> TransitionSystem:
    """Build the roadmap of [PPFM §4.1–4.2] with ``samples`` guided samples ([PPFM §4.1.1, §4.3]).

    The roadmap is grown in the batches of :func:`batch_schedule`; before each batch a
    :class:`GuidedSampler` reads the product of the roadmap so far with the Büchi automaton of
    ``formula`` and biases the next batch (``docs/guided_sampling.md``). Vertices and edges follow
    [spec §3] exactly (x0 is vertex 0; every simple pair within r is an edge); only the distribution
    of the samples differs from ``sampler="uniform"``, and a fixed share of every batch is uniform over D.

    Parameters
    ----------
    region_map
        The environment ([PPFM §3]).
    formula
        LTL formula over the map's propositions, or its Büchi automaton.
    samples
        m, the number of samples (x0 not counted).
    radius
        Connection radius r > 0.
    seed
        Non-negative integer; the same seed gives the same roadmap.
    shares
        Mixture weights of the guided sampler.
    first, growth
        Size of the first batch and growth factor of the following ones.

    Returns
    -------
    TransitionSystem
        Its ``stats`` carry ``sampler="guided"``, the batches and ``guided_components`` (samples drawn by
        each mixture component).

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> ts = guided_roadmap(fig1(), "G(!obstacle & F goal1 & F goal2 & F goal3)", 200, 0.2, seed=3)
    >>> ts.num_states
    201
    """
    from ltlplan.roadmap.prm import RoadmapBuilder  # OMPL is only needed once a roadmap is built

    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 0:
        raise InputError(f"must be a non-negative integer, got {samples!r}", source="samples")
    samples = int(samples)
    automaton = _automaton_for(region_map, formula)
    sampler = GuidedSampler(region_map, automaton, radius, shares or GuidanceShares())
    with RoadmapBuilder(region_map, radius, seed=seed, sampler=sampler) as builder:
        ts = builder.transition_system()
        for size in batch_schedule(samples, first=first, growth=growth):
            sampler.observe(ts)
            builder.add_samples(size)
            ts = builder.transition_system()
    ts.stats["guided_components"] = dict(zip(COMPONENTS, sampler.counts.tolist(), strict=True))
    return ts


def plan_until_found(region_map: RegionMap, formula: str, *, radius: float, seed: int = 0,
                     sampler: str = "uniform", max_samples: int = 10_000, batch: int = 50,
                     growth: float = 1.0, shares: GuidanceShares | None = None,
                     search_budget: float | None = None) -> Plan:
    """Grow the roadmap in batches until an accepting lasso exists or ``max_samples`` are spent.

    The anytime form of [PPFM §4] (Algorithm 1 then §4.3): after every batch the product T × B is checked
    cheaply for an accepting lasso (:func:`product_reachability`: one breadth-first search and one
    strongly-connected-component pass, no search for the cheapest lasso); the cheapest lasso ([spec §4])
    is searched once, on the final roadmap. Probabilistic completeness ([PPFM §4.3]) means that, for a
    satisfiable specification with some clearance, the loop stops with probability 1 as the budget grows.

    Parameters
    ----------
    region_map
        The environment ([PPFM §3]).
    formula
        LTL formula over the map's propositions.
    radius
        Connection radius r > 0.
    seed
        Non-negative integer; the same seed gives the same samples, roadmap and plan.
    sampler
        ``"uniform"`` (OMPL's uniform sampler, so the first k samples are those of
        ``plan(..., samples=k, seed=seed)``) or ``"guided"`` (:class:`GuidedSampler`).
    max_samples
        Sample budget m_max (x0 not counted).
    batch
        Samples added between two checks (the first batch); with ``growth`` > 1 batches grow
        geometrically, which bounds the number of checks by a logarithm of the budget.
    growth
        Growth factor of the batch size (1: constant batches).
    shares
        Mixture weights of the guided sampler.
    search_budget
        Seconds for the final cheapest-lasso search (see
        :func:`~ltlplan.planning.planner.plan_on_transition_system`).

    Returns
    -------
    Plan
        The cheapest lasso on the final roadmap, or ``found = False`` when the budget ran out. Its stats
        hold ``until_found``: the samples used, ``samples_needed`` (None when not found), the number of
        checks and their seconds.

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> plan = plan_until_found(fig1(), "G(!obstacle & F goal1 & F goal2 & F goal3)", radius=0.2,
    ...                         seed=1, sampler="guided", max_samples=2000)
    >>> plan.found, plan.verify().ok, plan.transition_system.stats["until_found"]["samples_needed"]
    (True, True, 100)
    """
    from ltlplan.planning.planner import plan_on_transition_system
    from ltlplan.roadmap.prm import RoadmapBuilder

    started = time.perf_counter()
    sampler = _check_sampler(sampler)
    max_samples = _check_positive_int(max_samples, "max_samples")
    batch = _check_positive_int(batch, "batch")
    if not (isinstance(growth, (int, float)) and math.isfinite(growth) and growth >= 1):
        raise InputError(f"must be a number >= 1, got {growth!r}", source="growth")
    automaton = _automaton_for(region_map, formula)
    guided = GuidedSampler(region_map, automaton, radius, shares or GuidanceShares()) \
        if sampler == "guided" else None
    checks, check_seconds = 0, 0.0
    cache: dict[frozenset[str], np.ndarray] = {}
    found = False
    with RoadmapBuilder(region_map, radius, seed=seed, sampler=guided or "uniform") as builder:
        ts = builder.transition_system()
        if guided is not None:
            guided.observe(ts)
        used, size = 0, float(batch)
        while used < max_samples and not found:
            count = min(max(1, int(round(size))), max_samples - used)
            builder.add_samples(count)
            used += count
            size *= growth
            ts = builder.transition_system()
            start = time.perf_counter()
            # The guided sampler's observation is the check itself: one product read per batch.
            reach = guided.observe(ts) if guided is not None else \
                product_reachability(ts, automaton, cache=cache)
            found = reach.found
            check_seconds += time.perf_counter() - start
            checks += 1
    if guided is not None:
        ts.stats["guided_components"] = dict(zip(COMPONENTS, guided.counts.tolist(), strict=True))
    ts.stats["until_found"] = {"max_samples": max_samples, "samples": used,
                               "samples_needed": used if found else None, "batch": batch, "growth": growth,
                               "checks": checks, "check_seconds": check_seconds}
    return plan_on_transition_system(ts, automaton.formula, search_budget=search_budget, automaton=automaton,
                                     roadmap_seconds=time.perf_counter() - started)


def batch_schedule(samples: int, *, first: int = 10, growth: float = 1.5, rounds: int = 12) -> list[int]:
    """Split ``samples`` into batches that grow geometrically by ``growth``, the first about ``first``.

    Early batches are small so the guidance is read while the roadmap is still cheap to grow; geometric
    growth keeps the total work of the per-batch product reads within ``growth / (growth − 1)`` times
    that of the last one. At most ``rounds`` batches; their sizes sum to ``samples``.
    """
    if samples <= 0:
        return []
    if growth <= 1:
        raise ValueError("growth must exceed 1")
    # The number of batches k makes first · (growth^k − 1) / (growth − 1) about ``samples``.
    k = math.log(1 + samples * (growth - 1) / max(first, 1)) / math.log(growth)
    count = max(1, min(rounds, int(round(k))))
    raw = samples * growth ** np.arange(count) * (growth - 1) / (growth**count - 1)
    sizes = np.floor(raw).astype(np.int64)
    sizes[-1] += samples - int(sizes.sum())
    return [int(s) for s in sizes if s > 0]
