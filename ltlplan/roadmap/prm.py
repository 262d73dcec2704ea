"""The modified PRM of [PPFM §4.1] (Algorithm 1) on OMPL, with an exact, vectorized edge pass ([spec §3]).

Who does what
-------------
OMPL's PRM draws and keeps the vertices, through the adapter :mod:`ltlplan.motion.ompl_adapter` (the only
module that imports OMPL): its sampler draws i.i.d. uniform samples with OMPL's own ``RNG``
([PPFM §4.1.1]), or hands PRM points that a batch sampler proposed, and every vertex passes the validity
checker (inside the closed box D). The builder here keeps its own copy of every vertex and makes the
edges. When PRM connects nothing (the default, below) a point robot's uniform batch is drawn by the same
sampler with the same ``RNG`` calls in the same order, without PRM around each draw: the same vertices,
in about a tenth of the time (PRM's step and a Python callback per sample were over half of a roadmap at
a million samples).

OMPL's PRM connects a new milestone only to its k nearest neighbours (k = 10 by default), so it misses pairs
within r (on fig1 with 5,000 samples and ~17 neighbours per vertex it finds 81 % of the edges), and each of
its checks is one Python callback into a one-segment ``simple_edges`` call, about 1 ms. So PRM's own
connection attempts are off by default (``prm_neighbors=0``) and the edge set comes from the exact pass,
which is what Algorithm 1 asks for: all pairs within distance r from a grid of cells
(:func:`ltlplan.motion.base.euclidean_pairs`; when the roadmap grows, only the pairs that involve a new
vertex), checked in bulk by the vectorized ``RegionMap.simple_edges``, except the pairs with an end so far
from every boundary that the map cannot reject them (:meth:`RoadmapBuilder._clear_pairs`). With
``prm_neighbors=k > 0`` PRM also makes its own connections through the motion validator; they are a subset
of the exact edges (see :meth:`RoadmapBuilder.prm_edges`) and never change the result.

Robots: the builder asks a motion model (:mod:`ltlplan.motion`) for the state space (plain data, which the
adapter turns into OMPL's space), for a superset of the pairs within r (the grid over positions), and for
the exact batch edge check; a car-like model's edges are ordered pairs ([spec §9]).

Radius: ``radius="auto"`` is PRM*'s radius for the sample count (:func:`prm_star_radius`: Karaman and
Frazzoli's bound times 1.1, with μ(X_free) from :func:`free_measure`; for a car, the same bound on the
pose space, d = 3 and μ = free area × 2π, a heuristic schedule in path length).

Size: before sampling, :func:`estimate_roadmap_bytes` estimates the edges (m²/2 · vol(B_r ∩ D)/vol(D),
twice that when directed) and the bytes they cost through the candidate arrays, the edge list and the
product, and :func:`ltlplan.sizing.check_memory` refuses a job that would not fit ([spec §10]).

Determinism: the sampler's OMPL ``RNG`` gets a local seed derived from ``seed``, and the numpy generator
of batch samplers another, so a roadmap depends on its seed alone.

The module is longer than 500 lines because the builder's state (vertices, the cell grid of positions,
the edge list, OMPL's planner) is grown in place by one class, and its size estimate and radius rules
read the same map measures; a third of its lines are docstrings.
"""

from __future__ import annotations

import math
import time
import warnings
import weakref
from collections.abc import Callable

import numpy as np

from ltlplan.errors import AbstractionWarning, InputError
from ltlplan.motion.base import MotionModel, motion_model
from ltlplan.motion.ompl_adapter import OmplPrm
from ltlplan.roadmap.sampling import check_sampler
from ltlplan.roadmap.transys import TransitionSystem
from ltlplan.sizing import check_memory
from ltlplan.world.inputs import integer_parameter, real_parameter
from ltlplan.world.regions import RegionMap

BatchSampler = Callable[[np.random.Generator, int], np.ndarray]
"""A biased sampler: ``sampler(rng, count)`` returns a (count, n) array of points inside D."""

Sampler = str | BatchSampler


Robot = str | MotionModel

# Segments per edge-check call: bounds the memory of the vectorized check.
_CHECK_CHUNK = 1 << 17
# Candidate pairs in one batch from which the pairs far from every boundary skip the geometric test.
_CLEAR_MIN_PAIRS = 1 << 16
# Bytes per expected edge, measured: the peak resident memory of roadmap + product + lasso search,
# whole process, divided by the edges (benchmarks/scale.py, the report's formula, 4–5 product edges per
# roadmap edge: 231 B at m = 10⁶ on fig1 and about 250 B on many_goals with the numpy product; 195 B and
# 214 B since the product and the search's group bound are compiled loops). The roadmap alone peaks at
# about 130 B per edge (the neighbour search's candidate pairs, the check's temporaries, the edge list
# and its sort keys). Kept at the older, larger figure: other formulas make larger products.
_BYTES_PER_EDGE = 260.0


def estimate_roadmap_bytes(region_map: RegionMap, vertices: int, radius: float, *, directed: bool = False,
                           state_dim: int | None = None) -> tuple[float, float]:
    """Return (expected edges, bytes) of a roadmap with ``vertices`` uniform vertices and radius r.

    A uniform pair lies within r with probability vol(B_r ∩ D)/vol(D) ≤ min(1, vol(B_r)/vol(D)), so the
    number of pairs within r is about m²/2 times that (twice as many ordered pairs when ``directed``).

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> edges, _ = estimate_roadmap_bytes(fig1(), 1000, 0.1)
    >>> round(edges)
    15708
    """
    n = region_map.dim
    with np.errstate(over="ignore", invalid="ignore"):
        extent = np.asarray(region_map.bounds[:, 1] - region_map.bounds[:, 0], dtype=float)
        volume = float(np.prod(extent))
        # Every pair of D lies within its diameter, so a larger r gives the same share (1): clamp before
        # the power, which overflows for huge r.
        reach = min(float(radius), float(np.sqrt(np.sum(extent * extent))))
    ball = math.pi ** (n / 2) / math.gamma(n / 2 + 1) * reach ** n
    share = 1.0 if not np.isfinite(volume) or volume <= 0 else min(1.0, ball / volume)
    try:
        m = float(vertices)
    except OverflowError:  # more vertices than a float can count (10**1000): too large by any measure
        m = math.inf
    # No pair within r (share 0) is no edge, also for m = inf (where 0 · inf would be nan, never too large).
    edges = m * m / 2.0 * share * (2.0 if directed else 1.0) if share > 0 else 0.0
    per_vertex = 8.0 * (state_dim or n) * 4 + 64.0  # the points, their copies, labels, OMPL's milestone
    return edges, edges * _BYTES_PER_EDGE + m * per_vertex


# PRM*'s radius (Karaman & Frazzoli, "Sampling-based algorithms for optimal motion planning", IJRR 30(7),
# 2011, Thm. 34): γ_PRM* > γ* = 2 (1 + 1/d)^(1/d) (μ(X_free)/ζ_d)^(1/d); we take 1.1 γ*.
PRM_STAR_FACTOR = 1.1
# Most cells the exact n-D free-volume count may visit (box maps; beyond it μ(D) is used, an upper bound).
_MAX_VOLUME_CELLS = 1 << 20


def free_measure(region_map: RegionMap) -> float:
    """μ(X_free): the volume of the points of D whose label lacks the obstacle label ([PPFM §3]; [spec §1]).

    A point takes the labels of the first region that contains it, so the obstacle part is the union of
    each obstacle region minus the regions before it. Exact in 2-D (shapely areas); for n-D box maps,
    exact by the cells between the boxes' breakpoints when there are at most about 10⁶ of them, else
    μ(D). Never below the true value, so a radius computed from it keeps PRM*'s bound.

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> 0.0 < free_measure(fig1()) < 1.0
    True
    """
    import shapely

    bounds = np.asarray(region_map.bounds, dtype=float)
    total = float(np.prod(bounds[:, 1] - bounds[:, 0]))
    # Keepout zones are space the robot could drive (a formula decides): counting them free keeps μ an
    # upper bound.
    obstacle = region_map.obstacle_label
    if not any(obstacle in region.labels for region in region_map.regions):
        return total
    if region_map.dim == 2:
        domain = shapely.box(bounds[0, 0], bounds[1, 0], bounds[0, 1], bounds[1, 1])
        covered = shapely.Polygon()
        blocked = shapely.Polygon()
        for region in region_map.regions:
            shape = shapely.intersection(region.geometry, domain)
            if obstacle in region.labels:
                blocked = shapely.union(blocked, shapely.difference(shape, covered))
            covered = shapely.union(covered, shape)
        return total - float(shapely.area(blocked))
    cuts = [np.unique(np.clip(np.concatenate([[lo, hi]] + [r.box[k] for r in region_map.regions
                                                               if r.box is not None]), lo, hi))
            for k, (lo, hi) in enumerate(bounds)]
    if math.prod(len(c) - 1 for c in cuts) > _MAX_VOLUME_CELLS:
        return total
    # Labels are constant on each open cell between breakpoints: test its centre, weigh by its volume.
    centres = np.meshgrid(*[(c[1:] + c[:-1]) / 2 for c in cuts], indexing="ij")
    widths = np.meshgrid(*[np.diff(c) for c in cuts], indexing="ij")
    points = np.stack([g.ravel() for g in centres], axis=1)
    volume = np.prod(np.stack([w.ravel() for w in widths], axis=1), axis=1)
    labels = region_map.region_labels
    blocked = np.array([obstacle in labels[k] for k in region_map.region_index(points).tolist()])
    return total - float(volume[blocked].sum())


def prm_star_radius(region_map: RegionMap, samples: int, *, factor: float = PRM_STAR_FACTOR,
                    poses: bool = False) -> float:
    """PRM*'s connection radius r(n) = γ (log n / n)^(1/d) for a roadmap of n = samples + 1 vertices.

    γ = ``factor`` · 2 (1 + 1/d)^(1/d) (μ(X_free)/ζ_d)^(1/d), ζ_d the volume of the unit d-ball and
    μ(X_free) from :func:`free_measure`: Karaman & Frazzoli's bound for asymptotic optimality of PRM*
    (γ_PRM* > 2 (1 + 1/d)^(1/d) (μ(X_free)/ζ_d)^(1/d); S. Karaman and E. Frazzoli, IJRR 30(7), 2011,
    Thm. 34), with a margin ``factor`` > 1
    (default 1.1). The expected number of neighbours is then ``factor``^d 2^d (1 + 1/d) μ(X_free)/μ(D)
    · log n, about 7.3 log n on a mostly free square.

    With ``poses`` (a car-like robot, [spec §9]) the same formula is read on the pose space SE(2) of a
    2-D map: d = 3 and μ(X_free) = free area × 2π (every heading), and r bounds the car's path length.
    Karaman and Frazzoli's guarantee is for holonomic systems, whose balls of radius r have volume
    ζ_d r^d; a car's reachable sets do not, so there the radius is a schedule that shrinks like PRM*'s,
    not a guarantee (docs/car_like.md).

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> r = prm_star_radius(fig1(), 10_000)
    >>> 0.02 < r < 0.05, prm_star_radius(fig1(), 100_000) < r
    (True, True)
    >>> 0.2 < prm_star_radius(fig1(), 10_000, poses=True) < 0.3
    True
    """
    samples = integer_parameter(samples, "samples")
    factor = real_parameter(factor, "factor", above=1.0)
    d = region_map.dim + 1 if poses else region_map.dim
    measure = free_measure(region_map) * (2.0 * math.pi if poses else 1.0)
    n = max(samples + 1, 2)
    zeta = math.pi ** (d / 2) / math.gamma(d / 2 + 1)
    gamma = factor * 2.0 * (1.0 + 1.0 / d) ** (1.0 / d) * (measure / zeta) ** (1.0 / d)
    # log(n) / n, also for a count beyond the floats (10**1000, which the size check then refuses).
    ratio = math.log(n) / n if n < 2**1000 else math.exp(math.log(math.log(n)) - math.log(n))
    return gamma * ratio ** (1.0 / d)


def check_radius(radius: object, *, allow_auto: bool = True) -> float | str:
    """Return r as a float (or ``"auto"``), or refuse anything but a finite number > 0 (or ``"auto"``).

    The one check of ``radius=``: the planner calls it before any other work, the builder again.
    """
    if isinstance(radius, str):
        if allow_auto and radius == "auto":
            return radius
        raise InputError(f"must be a positive number{' or ' + repr('auto') if allow_auto else ''}, "
                         f"got {radius!r}", source="radius")
    return real_parameter(radius, "radius", above=0.0)


def resolve_radius(radius: float | str, region_map: RegionMap, samples: int, robot: Robot = "point") -> float:
    """Return ``radius``, or PRM*'s radius (:func:`prm_star_radius`) for ``radius="auto"``.

    For a car-like ``robot`` ``"auto"`` is the radius in path length over the pose space
    (:func:`prm_star_radius` with ``poses=True``).
    """
    radius = check_radius(radius)
    if isinstance(radius, str):
        poses = robot.has_heading if isinstance(robot, MotionModel) else robot != "point"
        # The vertices alone must fit (edges come on top): a count beyond that (10**1000) is refused as
        # too large here, where PRM*'s radius for it would underflow to 0 and be refused as a bad radius.
        _, needed = estimate_roadmap_bytes(region_map, samples + 1, 0.0,
                                           state_dim=region_map.dim + 1 if poses else None)
        check_memory(f"a roadmap of {count_text(samples + 1)} vertices", needed, parameter="samples",
                     advice="lower samples")
        return prm_star_radius(region_map, samples, poses=poses)
    return radius


def count_text(n: int) -> str:
    """A count for a message: in full, or its order of magnitude beyond 18 digits (no float conversion).

    Examples
    --------
    >>> count_text(1001), count_text(10**1000)
    ('1001', 'about 10^1000')
    """
    return str(n) if n < 10**18 else f"about 10^{int(math.log10(n))}"


def _sampler_name(sampler: Sampler) -> str:
    if isinstance(sampler, str):
        return sampler
    return getattr(sampler, "__name__", type(sampler).__name__)


def _warn_start_in_obstacle(region_map: RegionMap) -> None:
    x0 = np.asarray(region_map.initial, dtype=float)[:region_map.dim].reshape(1, -1)
    avoided = sorted(region_map.label(x0)[0] & region_map.avoid_labels)
    if avoided:
        warnings.warn(f"x0 {x0[0].tolist()} lies in a region labelled {avoided[0]!r}: every plan starts "
                      "there", AbstractionWarning, stacklevel=3)


def _check_sampler(sampler: Sampler) -> Sampler:
    sampler = check_sampler(sampler, allow_callable=True)  # the one registry of sampler names
    if isinstance(sampler, str) and sampler != "uniform":
        # Any other named sampler reads the formula: it is a BatchSampler built by its own module.
        where = "guided_roadmap or plan()" if sampler == "guided" else "plan()"
        raise InputError(f"sampler {sampler!r} needs the formula: use {where}", source="sampler")
    return sampler


class RoadmapBuilder:
    """Grow the roadmap of [PPFM §4.1] (Algorithm 1) in batches, checking only the new candidate pairs.

    Vertex 0 is x0; every later vertex is a milestone of OMPL's PRM (see the module docstring for what
    OMPL does and what the exact pass does). After any sequence of :meth:`add_samples` / :meth:`add_points`
    calls, :meth:`transition_system` has exactly the edges of [spec §3] on the vertices so far: every pair
    u ≠ v at Euclidean distance at most ``radius`` (``np.linalg.norm``) whose segment is simple. With a
    car-like ``robot`` the vertices are poses and the edges the ordered pairs of [spec §9].

    Parameters
    ----------
    region_map
        The environment ([PPFM §3]).
    radius
        Connection radius r > 0 ([PPFM §4.1.2]).
    seed
        Non-negative integer. It seeds OMPL's RNG (a local seed of the sampler's ``ou.RNG``) and the numpy
        generator handed to batch samplers, through two children of ``np.random.SeedSequence(seed)``.
        Same seed, same calls: same roadmap.
    sampler
        Default sampler of :meth:`add_samples`: ``"uniform"`` or a :data:`BatchSampler`.
    prm_neighbors
        k of PRM's own k-nearest connection attempts through the motion validator; 0 (default) switches
        them off. They never change the edge set; they cost one Python callback per attempt.
    robot
        A :class:`~ltlplan.motion.base.MotionModel` or a name: ``"point"`` (default), ``"dubins"``,
        ``"reeds-shepp"`` ([spec §9]).
    turning_radius
        ρ of a car-like robot named by ``robot``.

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> builder = RoadmapBuilder(fig1(), radius=0.2, seed=1)
    >>> new = builder.add_samples(100)
    >>> ts = builder.transition_system()
    >>> ts.num_states, int(new[0])
    (101, 1)
    """

    def __init__(self, region_map: RegionMap, radius: float, *, seed: int = 0, sampler: Sampler = "uniform",
                 prm_neighbors: int = 0, robot: Robot = "point", turning_radius: float | None = None) -> None:
        radius = float(check_radius(radius, allow_auto=False))
        self._seed = integer_parameter(seed, "seed")
        self._prm_neighbors = integer_parameter(prm_neighbors, "prm_neighbors")
        self._sampler = _check_sampler(sampler)
        self.robot = motion_model(robot, turning_radius)
        """The motion model (:mod:`ltlplan.motion`)."""
        self.region_map = region_map
        self.radius = float(radius)
        self._state_dim = self.robot.state_dim(region_map)
        ompl_seq, numpy_seq = np.random.SeedSequence(self._seed).spawn(2)
        self.rng = np.random.default_rng(numpy_seq)
        """numpy generator for batch samplers (same seed, same draws)."""
        _warn_start_in_obstacle(region_map)
        try:
            local_seed = int(ompl_seq.generate_state(1)[0])
            self._ompl: OmplPrm | None = OmplPrm(region_map, self.radius, local_seed, self._prm_neighbors,
                                                   self.robot)
        except RuntimeError as exc:  # OMPL refuses the space (non-finite or huge bounds)
            raise InputError(f"OMPL cannot build the state space on D = {region_map.bounds.tolist()}: {exc}",
                             source=region_map.source or "bounds") from None
        # Release the OMPL objects before interpreter exit even if a caller keeps the builder in a global:
        # nanobind reports ("leaked ...") every OMPL object still alive when its module is torn down.
        self._finalizer = weakref.finalize(self, self._ompl.close)
        dim = self._state_dim
        self._points = np.empty((0, dim))
        self._regions = np.empty(0, dtype=np.intp)
        self._edge_blocks: list[np.ndarray] = []
        self._cost_blocks: list[np.ndarray] = []  # car-like robots: each edge's path length
        self._edges_cache: np.ndarray | None = None
        self._costs_cache: np.ndarray | None = None
        self._batches: list[dict] = []
        self._seconds = dict.fromkeys(("sampling", "neighbour_search", "edge_checks", "labels"), 0.0)
        self._candidates = 0
        self._add(self.robot.initial_state(region_map).reshape(1, dim), "initial", 1)

    # -- growing ---------------------------------------------------------------------------------------

    def add_samples(self, count: int, sampler: Sampler | None = None) -> np.ndarray:
        """Draw ``count`` new vertices and connect them ([PPFM §4.1.1], Algorithm 1); return their indices.

        Parameters
        ----------
        count
            Number of samples.
        sampler
            ``"uniform"`` (OMPL's RNG, one draw per sample inside PRM) or a :data:`BatchSampler`, called
            once as ``sampler(self.rng, count)``; its points are handed to PRM through the valid-state
            sampler. None: the builder's default.
        """
        count = integer_parameter(count, "samples")
        self.check_size(self.num_vertices + count)
        sampler = self._sampler if sampler is None else _check_sampler(sampler)
        if isinstance(sampler, str):
            return self._add(None, sampler, count)
        drawn = np.asarray(sampler(self.rng, count), dtype=float)
        if drawn.ndim == 2 and drawn.shape[1] == self.region_map.dim < self._state_dim:
            # Positions from a point sampler: give them headings, aimed where the sampler says if it can.
            aim = getattr(sampler, "heading_targets", None)
            drawn = self.robot.lift(drawn, self.rng, aim(drawn) if callable(aim) else None)
        points = self._check_points(drawn, f"sampler {_sampler_name(sampler)!r}")
        if len(points) != count:
            raise InputError(f"returned {len(points)} points, {count} were asked for",
                             source=f"sampler {_sampler_name(sampler)!r}")
        return self._add(points, _sampler_name(sampler), count)

    def add_points(self, points: np.ndarray) -> np.ndarray:
        """Add given points of D (poses for a car-like robot) as vertices (through PRM) and connect them;
        return their indices."""
        points = self._check_points(points, "points")
        self.check_size(self.num_vertices + len(points))
        return self._add(points, "points", len(points))

    def check_size(self, vertices: int, parameter: str = "samples") -> None:
        """Refuse (:class:`~ltlplan.errors.JobTooLargeError`) a roadmap of ``vertices`` vertices that would
        not fit in memory ([spec §10]); see :func:`estimate_roadmap_bytes`. ``parameter`` is the one the
        message tells the user to lower (``max_samples`` for a budget of samples)."""
        edges, needed = estimate_roadmap_bytes(self.region_map, vertices, self.radius,
                                               directed=self.robot.directed, state_dim=self._state_dim)
        check_memory(f"a roadmap of {count_text(vertices)} vertices and about {edges:.2g} edges", needed,
                     parameter=parameter, advice=f"lower {parameter} or radius")

    def _check_points(self, points: np.ndarray, source: str) -> np.ndarray:
        dim = self._state_dim
        n = self.region_map.dim
        arr = np.asarray(points, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != dim:
            raise InputError(f"expected an (N, {dim}) array of {'poses' if dim > n else 'points'}, got shape "
                             f"{arr.shape}", source=source)
        bounds = self.region_map.bounds
        pos = arr[:, :n]
        inside = np.all(np.isfinite(arr), axis=1) \
            & np.all((pos >= bounds[:, 0]) & (pos <= bounds[:, 1]), axis=1)
        if not inside.all():
            k = int(np.flatnonzero(~inside)[0])
            raise InputError(f"point {k} {arr[k].tolist()} is not in the bounds of D", source=source)
        if dim > n:
            heading = arr[:, n]
            bad = np.flatnonzero((heading < -np.pi) | (heading >= np.pi))
            if bad.size:
                k = int(bad[0])
                raise InputError(f"pose {k} {arr[k].tolist()} has a heading outside [-pi, pi)", source=source)
        return arr

    def _add(self, points: np.ndarray | None, sampler_name: str, count: int) -> np.ndarray:
        ompl = self._ompl
        if ompl is None:
            raise RuntimeError("RoadmapBuilder is closed")
        start = len(self._points)
        if count == 0:
            return np.arange(start, start)
        t0 = time.perf_counter()
        try:
            new = ompl.grow(count, points)
        except RuntimeError as exc:
            raise InputError(f"OMPL could not sample D = {self.region_map.bounds.tolist()}: {exc}",
                             source="samples") from None
        t1 = time.perf_counter()
        new_regions = np.asarray(self.region_map.region_index(self.robot.positions(new, self.region_map)),
                                 dtype=np.intp)
        t2 = time.perf_counter()
        self._points = np.concatenate([self._points, new])
        i, j = self.robot.candidate_pairs(self._points, start, self.radius, self.region_map)
        t3 = time.perf_counter()
        self._regions = np.concatenate([self._regions, new_regions])
        ok = np.zeros(len(i), dtype=bool)
        keep_costs = self.robot.has_heading  # the point robot's cost is the Euclidean length
        costs = np.zeros(len(i))
        clear = self._clear_pairs(i, j)
        for rows, full in ((np.flatnonzero(clear), False), (np.flatnonzero(~clear), True)):
            for lo in range(0, len(rows), _CHECK_CHUNK):
                sel = rows[lo:lo + _CHECK_CHUNK]
                # np.take: a row gather several times faster than fancy indexing of a 2-D array
                starts, ends = np.take(self._points, i[sel], axis=0), np.take(self._points, j[sel], axis=0)
                if not full:
                    ok[sel], costs[sel] = self.robot.check_clear_edges(starts, ends, self.radius)
                elif keep_costs:
                    ok[sel], costs[sel] = self.robot.check_edges(self.region_map, starts, ends, self.radius)
                else:
                    ok[sel] = self.robot.edge_mask(self.region_map, starts, ends, self.radius)
        t4 = time.perf_counter()
        self._edge_blocks.append(np.stack([i[ok], j[ok]], axis=1))
        self._cost_blocks.append(costs[ok])
        self._edges_cache = None
        self._candidates += len(i)
        for key, dt in zip(self._seconds, (t1 - t0, t3 - t2, t4 - t3, t2 - t1), strict=True):
            self._seconds[key] += dt
        self._batches.append({"sampler": sampler_name, "points": count})
        return np.arange(start, start + count)

    def _clear_pairs(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Which candidate pairs have an end with nothing but one region's interior within r of it.

        Such a pair's path, if it is an edge at all (at most r long), stays within r of that end, so the
        map cannot reject it (:meth:`RegionMap.clear_of_boundaries`): the model's own rules decide it
        (:meth:`MotionModel.check_clear_edges`). At large m that is almost every pair, and the geometric
        test runs on the few near boundaries. A small batch is checked in full: the raster behind the
        screen costs more to build than it saves there.
        """
        if len(i) < _CLEAR_MIN_PAIRS:
            return np.zeros(len(i), dtype=bool)
        # The relative slack covers the rounding of a length computed as at most r.
        reach = self.radius * (1.0 + 1e-9)
        positions = self.robot.positions(self._points, self.region_map)
        flags = self.region_map.clear_of_boundaries(positions, reach)
        return flags[i] | flags[j]

    # -- results ---------------------------------------------------------------------------------------

    @property
    def num_vertices(self) -> int:
        return int(self._points.shape[0])

    @property
    def points(self) -> np.ndarray:
        """(N, n) vertices so far (poses (N, 3) for a car-like robot), x0 first (a read-only view)."""
        view = self._points.view()
        view.flags.writeable = False
        return view

    @property
    def edges(self) -> np.ndarray:
        """(E, 2) edges so far, sorted lexicographically: i < j, each once (point robot), or every directed
        edge (u, v) once (car-like robot)."""
        if self._edges_cache is None:
            edges = np.concatenate(self._edge_blocks) if self._edge_blocks else np.empty((0, 2), np.intp)
            costs = np.concatenate(self._cost_blocks) if self._cost_blocks else np.empty(0)
            # One int64 key per edge, i * N + j, sorts like (i, j): a single-key sort instead of a lexsort.
            # (numpy's sort of the keys beats a counting sort into rows here: the edges come in spatial
            # order, so a counting sort's writes land all over memory.)
            key = edges[:, 0].astype(np.int64) * max(self.num_vertices, 1) + edges[:, 1]
            if not self.robot.has_heading:  # no costs to carry along: sort the keys themselves
                key.sort()
                pairs = np.divmod(key, max(self.num_vertices, 1))
                self._edges_cache = np.stack(pairs, axis=1).astype(np.intp)
                self._costs_cache = costs
            else:
                order = np.argsort(key)
                self._edges_cache, self._costs_cache = edges[order], costs[order]
            self._edge_blocks, self._cost_blocks = [self._edges_cache], [self._costs_cache]
        return self._edges_cache

    @property
    def stats(self) -> dict:
        """Parameters and per-stage seconds ([spec §7] ``stats``)."""
        seconds = dict(self._seconds)
        seconds["total"] = sum(seconds.values())
        return {
            "samples": self.num_vertices - 1,
            "radius": self.radius,
            "seed": self._seed,
            "sampler": _sampler_name(self._sampler),
            "dim": self.region_map.dim,
            **self.robot.describe(),
            "vertices": self.num_vertices,
            "edges": int(self.edges.shape[0]),
            "candidate_pairs": self._candidates,
            "prm_neighbors": self._prm_neighbors,
            "batches": [dict(b) for b in self._batches[1:]],  # batch 0 is x0
            "seconds": seconds,
        }

    def transition_system(self) -> TransitionSystem:
        """Return T = (V, x0, E, AP, J) of the roadmap so far ([PPFM §4.2])."""
        edges = self.edges.copy()
        costs = None
        if self.robot.has_heading:
            assert self._costs_cache is not None
            costs = self._costs_cache.copy()  # the path lengths the edge check computed
        return TransitionSystem.from_region_indices(self._points.copy(), edges, self.region_map,
                                                    self._regions, stats=self.stats, robot=self.robot,
                                                    edge_costs=costs)

    def check_motion(self, p: np.ndarray, q: np.ndarray) -> bool:
        """Ask OMPL (``SpaceInformation.checkMotion``: our motion validator) whether p → q is an edge."""
        if self._ompl is None:
            raise RuntimeError("RoadmapBuilder is closed")
        return self._ompl.check_motion(np.asarray(p, float), np.asarray(q, float))

    def prm_edges(self) -> np.ndarray:
        """Return the edges OMPL's PRM made itself (``prm_neighbors`` > 0), as sorted (E', 2) vertex pairs.

        Diagnostic (one Python step per milestone): these are always a subset of :attr:`edges`. PRM's own
        graph is undirected: for a car-like robot it validates one orientation of each pair, so every pair
        it returns (i < j) has (i, j) or (j, i) among the directed :attr:`edges`.
        """
        if self._ompl is None:
            raise RuntimeError("RoadmapBuilder is closed")
        prm_points, adjacency = self._ompl.planner_graph()
        index = {tuple(p): k for k, p in enumerate(self._points.tolist())}
        ours = np.array([index[tuple(p)] for p in prm_points.tolist()], dtype=np.intp)
        pairs = {(min(ours[a], ours[b]), max(ours[a], ours[b]))
                 for a, neighbours in enumerate(adjacency) for b in neighbours}
        return np.array(sorted(pairs), dtype=np.intp).reshape(-1, 2)

    def close(self) -> None:
        """Release the OMPL objects; the points, edges and :meth:`transition_system` stay available."""
        self._finalizer()
        self._ompl = None

    def __enter__(self) -> RoadmapBuilder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def build_roadmap(region_map: RegionMap, samples: int, radius: float | str, *, seed: int = 0,
                  sampler: Sampler = "uniform", robot: Robot = "point",
                  turning_radius: float | None = None) -> TransitionSystem:
    """Build the transition system of [PPFM §4.1–4.2] (Algorithm 1) with ``samples`` samples and radius r.

    V = {x0} ∪ {m samples}, x0 is vertex 0; E is every pair within distance r whose segment is simple
    ([spec §3]), each once with i < j. With a car-like ``robot`` the vertices are poses and E the ordered
    pairs whose Dubins / Reeds–Shepp path is at most r long and simple along the curve ([spec §9]). A thin
    wrapper over :class:`RoadmapBuilder`.

    Parameters
    ----------
    region_map
        The environment ([PPFM §3]).
    samples
        m, the number of samples (not counting x0).
    radius
        r > 0, or ``"auto"``: PRM*'s radius for m samples (:func:`prm_star_radius`; a car: its poses).
    seed
        Non-negative integer; the same seed gives the same roadmap.
    sampler
        ``"uniform"`` or a :data:`BatchSampler`.
    robot, turning_radius
        The motion model (``"point"``, ``"dubins"``, ``"reeds-shepp"`` or a
        :class:`~ltlplan.motion.base.MotionModel`) and ρ for a named car-like robot.

    Returns
    -------
    TransitionSystem
        With ``stats`` holding the parameters and the seconds of each stage.

    Raises
    ------
    InputError
        Bad parameters; :class:`~ltlplan.errors.JobTooLargeError` when the estimated roadmap would not fit
        in memory.

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> ts = build_roadmap(fig1(), samples=100, radius=0.2, seed=0)
    >>> ts.num_states
    101
    >>> bool((ts.edges[:, 0] < ts.edges[:, 1]).all())
    True
    >>> car = build_roadmap(fig1(), samples=100, radius=0.3, seed=0, robot="dubins", turning_radius=0.05)
    >>> car.points.shape, car.directed
    ((101, 3), True)
    """
    samples = integer_parameter(samples, "samples")
    radius = resolve_radius(radius, region_map, samples, robot)
    with RoadmapBuilder(region_map, radius, seed=seed, sampler=sampler, robot=robot,
                        turning_radius=turning_radius) as builder:
        builder.add_samples(samples)
        return builder.transition_system()
