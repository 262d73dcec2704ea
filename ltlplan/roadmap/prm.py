"""The modified PRM of [PPFM §4.1] (Algorithm 1) on OMPL, with an exact, vectorized edge pass ([spec §3]).

This is the only module that imports OMPL; OMPL objects never leave it.

Who does what
-------------
OMPL (``ompl.geometric.PRM`` over a ``RealVectorStateSpace(n)`` with the bounds of D) draws and keeps the
vertices: its ``ValidStateSampler`` (ours, installed with ``SpaceInformation.setValidStateSamplerAllocator``)
draws i.i.d. uniform samples with OMPL's own ``RNG`` ([PPFM §4.1.1]), or hands PRM points that a batch sampler
proposed; every vertex passes our ``StateValidityChecker`` (inside the closed box D); PRM adds each one as a
milestone to its roadmap and nearest-neighbour structure. Our ``MotionValidator`` accepts exactly the simple
edges ([spec §2]) of length at most r, so every motion OMPL checks gets the specification's answer.

OMPL's PRM connects a new milestone only to its k nearest neighbours (k = 10 by default), so it misses pairs
within r (on fig1 with 5,000 samples and ~17 neighbours per vertex it finds 81 % of the edges), and each of
its checks is one Python callback into a one-segment ``simple_edges`` call, about 1 ms: 70 s at 5,000
samples, tens of minutes at 10⁵, against seconds for the batch. So PRM's own connection attempts are off by
default (``prm_neighbors=0``) and the edge set comes from the exact pass, which is what Algorithm 1 asks
for: all pairs within distance r from a k-d tree (``scipy.spatial.cKDTree``; when the roadmap grows, only
the pairs that involve a new vertex), checked in bulk by the vectorized ``RegionMap.simple_edges``. With
``prm_neighbors=k > 0`` PRM also makes its own connections through the motion validator; they are a subset
of the exact edges (see :meth:`RoadmapBuilder.prm_edges`) and never change the result.

Determinism: OMPL's process-wide ``RNG.setSeed`` is not used. It refuses 0, only affects RNGs created after
it, and complains once any RNG exists; instead the sampler owns an ``ou.RNG`` with a local seed derived
from ``seed``, so a roadmap depends on its seed alone, not on what else the process did with OMPL.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from scipy.spatial import cKDTree

from ltlplan.errors import InputError
from ltlplan.roadmap.transys import TransitionSystem
from ltlplan.world.regions import RegionMap

BatchSampler = Callable[[np.random.Generator, int], np.ndarray]
"""A biased sampler: ``sampler(rng, count)`` returns a (count, n) array of points inside D."""

Sampler = str | BatchSampler

SAMPLERS: tuple[str, ...] = ("uniform",)
"""Names of the built-in samplers (``sampler="uniform"``: i.i.d. uniform over D, drawn by OMPL's RNG)."""

# Relative slack on the k-d tree's radius; the exact test below then decides with the same arithmetic as
# TransitionSystem.edge_lengths, so "distance <= r" means one thing everywhere.
_RADIUS_SLACK = 1e-9
# Segments per simple_edges call: bounds the memory of the vectorized check.
_CHECK_CHUNK = 1 << 17


class _InsideBox(ob.StateValidityChecker):
    """OMPL validity checker: a state is valid iff it lies in the closed box D ([spec §1, §3])."""

    def __init__(self, si: ob.SpaceInformation, bounds: np.ndarray) -> None:
        super().__init__(si)
        self._dim = int(bounds.shape[0])
        self._low = bounds[:, 0].tolist()
        self._high = bounds[:, 1].tolist()

    def isValid(self, state: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        x = state[0:self._dim]
        # OMPL's C++ side needs a real Python bool (a numpy bool raises std::bad_cast).
        return all(lo <= v <= hi for lo, v, hi in zip(self._low, x, self._high, strict=True))


class _SimpleEdgeValidator(ob.MotionValidator):
    """OMPL motion validator: accept exactly the simple edges ([spec §2]) of length at most r."""

    def __init__(self, si: ob.SpaceInformation, region_map: RegionMap, radius: float) -> None:
        super().__init__(si)
        self._map = region_map
        self._radius = radius
        self._dim = region_map.dim

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        p = np.array([s1[0:self._dim]])
        q = np.array([s2[0:self._dim]])
        return bool(_admissible(self._map, self._radius, p, q)[0])


class _FeedSampler(ob.ValidStateSampler):
    """OMPL valid-state sampler behind PRM: hands out queued points, else draws uniformly with OMPL's RNG.

    Every state it returns has passed the validity checker and is recorded in ``drawn``, in the order PRM
    receives them, so the builder knows its vertices without asking PRM.
    """

    def __init__(self, si: ob.SpaceInformation, checker: _InsideBox, bounds: np.ndarray, seed: int) -> None:
        super().__init__(si)
        self.setName("ltlplan")
        self._checker = checker
        self._dim = int(bounds.shape[0])
        self._bounds = [(float(lo), float(hi)) for lo, hi in bounds]
        self._rng = ou.RNG(seed)  # a local seed: deterministic whatever else in the process uses OMPL
        self._queue: list[list[float]] = []
        self._drawn: list[list[float]] = []
        self.attempts = 0

    def start(self, queue: np.ndarray | None) -> None:
        self._queue = [] if queue is None else queue.tolist()[::-1]  # popped from the end
        self._drawn = []
        self.attempts = 0

    @property
    def count(self) -> int:
        return len(self._drawn)

    def take(self) -> np.ndarray:
        out = np.array(self._drawn, dtype=float).reshape(-1, self._dim)
        self._drawn = []
        return out

    def sample(self, state: ob.State) -> bool:
        self.attempts += 1
        x = self._queue.pop() if self._queue else [self._rng.uniformReal(lo, hi) for lo, hi in self._bounds]
        state[0:self._dim] = x
        if not self._checker.isValid(state):
            return False
        self._drawn.append(x)
        return True

    def sampleNear(self, state: ob.State, near: ob.State, distance: float) -> bool:  # noqa: N802
        # Only PRM's expandRoadmap asks for this; the builder never expands (bounce walks are not i.i.d.).
        return False


class _OmplPrm:
    """The OMPL objects of one roadmap, kept together so that they can be released at once.

    No OMPL object holds a Python reference back to this one, so dropping it frees everything.
    """

    def __init__(self, region_map: RegionMap, radius: float, seed: int, prm_neighbors: int) -> None:
        bounds = region_map.bounds
        dim = region_map.dim
        space = ob.RealVectorStateSpace(dim)
        rv_bounds = ob.RealVectorBounds(dim)
        for d in range(dim):
            rv_bounds.setLow(d, float(bounds[d, 0]))
            rv_bounds.setHigh(d, float(bounds[d, 1]))
        space.setBounds(rv_bounds)
        si = ob.SpaceInformation(space)
        checker = _InsideBox(si, bounds)
        si.setStateValidityChecker(checker)
        validator = _SimpleEdgeValidator(si, region_map, radius)
        si.setMotionValidator(validator)
        sampler = _FeedSampler(si, checker, bounds, seed)
        si.setValidStateSamplerAllocator(lambda _si: sampler)
        si.setup()
        prm = og.PRM(si)
        # Without a problem definition PRM defers its setup and prints an "Info:" line.
        prm.setProblemDefinition(ob.ProblemDefinition(si))
        prm.setMaxNearestNeighbors(prm_neighbors)
        prm.setup()
        self.dim = dim
        self.space, self.si, self.prm = space, si, prm
        self.checker, self.validator, self.sampler = checker, validator, sampler

    def grow(self, count: int, queue: np.ndarray | None) -> np.ndarray:
        """Let PRM add ``count`` milestones (the queued points first); return them in PRM's order."""
        sampler = self.sampler
        sampler.start(queue)
        limit = 100 * count + 1000
        ptc = ob.PlannerTerminationCondition(lambda: sampler.count >= count or sampler.attempts > limit)
        self.prm.growRoadmapPtc(ptc)
        if sampler.count != count:
            raise RuntimeError(f"OMPL's PRM added {sampler.count} of {count} milestones")
        return sampler.take()

    def check_motion(self, p: np.ndarray, q: np.ndarray) -> bool:
        # The Python wrappers own states from allocState (freeState on them would free twice).
        s1, s2 = self.si.allocState(), self.si.allocState()
        s1[0:self.dim] = [float(v) for v in p]
        s2[0:self.dim] = [float(v) for v in q]
        return bool(self.si.checkMotion(s1, s2))

    def planner_graph(self) -> tuple[np.ndarray, list[list[int]]]:
        """PRM's own roadmap: its milestones and, per milestone, the milestones it connected it to."""
        data = ob.PlannerData(self.si)
        self.prm.getPlannerData(data)
        n = data.numVertices()
        points = np.array([data.getVertex(v).getState()[0:self.dim] for v in range(n)], dtype=float)
        return points.reshape(n, self.dim), [list(data.getEdges(v)) for v in range(n)]

    def close(self) -> None:
        # Planner first: it holds the space information, which holds checker, validator and sampler.
        for name in ("prm", "si", "sampler", "validator", "checker", "space"):
            self.__dict__.pop(name, None)


def _admissible(region_map: RegionMap, radius: float, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Return, per row, whether [start, end] is an edge of Algorithm 1: length at most r and simple."""
    ok = np.linalg.norm(ends - starts, axis=1) <= radius
    if ok.any():
        rows = np.flatnonzero(ok)
        ok[rows] = np.asarray(region_map.simple_edges(starts[rows], ends[rows]), dtype=bool)
    return ok


def _check_count(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise InputError(f"must be a non-negative integer, got {value!r}", source=name)
    return int(value)


def _sampler_name(sampler: Sampler) -> str:
    if isinstance(sampler, str):
        return sampler
    return getattr(sampler, "__name__", type(sampler).__name__)


def _check_sampler(sampler: Sampler) -> Sampler:
    if isinstance(sampler, str):
        if sampler not in SAMPLERS:
            raise InputError(f"unknown sampler {sampler!r}; known: {', '.join(SAMPLERS)}", source="sampler")
        return sampler
    if not callable(sampler):
        raise InputError(f"must be a sampler name or a callable, got {sampler!r}", source="sampler")
    return sampler


class RoadmapBuilder:
    """Grow the roadmap of [PPFM §4.1] (Algorithm 1) in batches, checking only the new candidate pairs.

    Vertex 0 is x0; every later vertex is a milestone of OMPL's PRM (see the module docstring for what
    OMPL does and what the exact pass does). After any sequence of :meth:`add_samples` / :meth:`add_points`
    calls, :meth:`transition_system` has exactly the edges of [spec §3] on the vertices so far: every pair
    u ≠ v at Euclidean distance at most ``radius`` (``np.linalg.norm``) whose segment is simple.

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
                 prm_neighbors: int = 0) -> None:
        if isinstance(radius, bool) or not isinstance(radius, (int, float, np.floating, np.integer)) \
                or not np.isfinite(radius) or radius <= 0:
            raise InputError(f"must be a positive number, got {radius!r}", source="radius")
        self._seed = _check_count(seed, "seed")
        self._prm_neighbors = _check_count(prm_neighbors, "prm_neighbors")
        self._sampler = _check_sampler(sampler)
        self.region_map = region_map
        self.radius = float(radius)
        ompl_seq, numpy_seq = np.random.SeedSequence(self._seed).spawn(2)
        self.rng = np.random.default_rng(numpy_seq)
        """numpy generator for batch samplers (same seed, same draws)."""
        self._ompl: _OmplPrm | None = _OmplPrm(region_map, self.radius,
                                               int(ompl_seq.generate_state(1)[0]), self._prm_neighbors)
        # Release the OMPL objects before interpreter exit even if a caller keeps the builder in a global:
        # nanobind reports ("leaked ...") every OMPL object still alive when its module is torn down.
        self._finalizer = weakref.finalize(self, self._ompl.close)
        dim = region_map.dim
        self._points = np.empty((0, dim))
        self._regions = np.empty(0, dtype=np.intp)
        self._edge_blocks: list[np.ndarray] = []
        self._edges_cache: np.ndarray | None = None
        self._batches: list[dict] = []
        self._seconds = dict.fromkeys(("sampling", "neighbour_search", "edge_checks", "labels"), 0.0)
        self._candidates = 0
        self._add(np.asarray(region_map.initial, dtype=float).reshape(1, dim), "initial", 1)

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
        count = _check_count(count, "samples")
        sampler = self._sampler if sampler is None else _check_sampler(sampler)
        if isinstance(sampler, str):
            return self._add(None, sampler, count)
        points = self._check_points(sampler(self.rng, count), f"sampler {_sampler_name(sampler)!r}")
        if len(points) != count:
            raise InputError(f"returned {len(points)} points, {count} were asked for",
                             source=f"sampler {_sampler_name(sampler)!r}")
        return self._add(points, _sampler_name(sampler), count)

    def add_points(self, points: np.ndarray) -> np.ndarray:
        """Add given points of D as vertices (through PRM) and connect them; return their indices."""
        points = self._check_points(points, "points")
        return self._add(points, "points", len(points))

    def _check_points(self, points: np.ndarray, source: str) -> np.ndarray:
        dim = self.region_map.dim
        arr = np.asarray(points, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != dim:
            raise InputError(f"expected an (N, {dim}) array of points, got shape {arr.shape}", source=source)
        bounds = self.region_map.bounds
        inside = np.all(np.isfinite(arr) & (arr >= bounds[:, 0]) & (arr <= bounds[:, 1]), axis=1)
        if not inside.all():
            k = int(np.flatnonzero(~inside)[0])
            raise InputError(f"point {k} {arr[k].tolist()} is not in the bounds of D", source=source)
        return arr

    def _add(self, points: np.ndarray | None, sampler_name: str, count: int) -> np.ndarray:
        ompl = self._ompl
        if ompl is None:
            raise RuntimeError("RoadmapBuilder is closed")
        start = len(self._points)
        if count == 0:
            return np.arange(start, start)
        t0 = time.perf_counter()
        new = ompl.grow(count, points)
        t1 = time.perf_counter()
        new_regions = np.asarray(self.region_map.region_index(new), dtype=np.intp)
        t2 = time.perf_counter()
        i, j = self._candidate_pairs(new, start)
        t3 = time.perf_counter()
        self._points = np.concatenate([self._points, new])
        self._regions = np.concatenate([self._regions, new_regions])
        ok = np.zeros(len(i), dtype=bool)
        for lo in range(0, len(i), _CHECK_CHUNK):
            hi = lo + _CHECK_CHUNK
            starts, ends = self._points[i[lo:hi]], self._points[j[lo:hi]]
            ok[lo:hi] = _admissible(self.region_map, self.radius, starts, ends)
        t4 = time.perf_counter()
        self._edge_blocks.append(np.stack([i[ok], j[ok]], axis=1))
        self._edges_cache = None
        self._candidates += len(i)
        for key, dt in zip(self._seconds, (t1 - t0, t3 - t2, t4 - t3, t2 - t1), strict=True):
            self._seconds[key] += dt
        self._batches.append({"sampler": sampler_name, "points": count})
        return np.arange(start, start + count)

    def _candidate_pairs(self, new: np.ndarray, start: int) -> tuple[np.ndarray, np.ndarray]:
        """All pairs (i, j), i < j, j a new vertex, that the k-d tree puts within r (with slack)."""
        r = self.radius * (1.0 + _RADIUS_SLACK)
        new_tree = cKDTree(new)
        inner = new_tree.query_pairs(r, output_type="ndarray").astype(np.intp) + start
        pairs = inner.reshape(-1, 2)
        if start > 0:
            # Old-new pairs; old-old pairs were checked in earlier batches. query_pairs gives i < j already.
            cross = cKDTree(self._points).sparse_distance_matrix(new_tree, r, output_type="ndarray")
            outer = np.stack([cross["i"].astype(np.intp), cross["j"].astype(np.intp) + start], axis=1)
            pairs = np.concatenate([outer, pairs])
        return pairs[:, 0], pairs[:, 1]

    # -- results ---------------------------------------------------------------------------------------

    @property
    def num_vertices(self) -> int:
        return int(self._points.shape[0])

    @property
    def points(self) -> np.ndarray:
        """(N, n) vertices so far, x0 first (a read-only view)."""
        view = self._points.view()
        view.flags.writeable = False
        return view

    @property
    def edges(self) -> np.ndarray:
        """(E, 2) edges so far, i < j, each once, sorted lexicographically."""
        if self._edges_cache is None:
            edges = np.concatenate(self._edge_blocks) if self._edge_blocks else np.empty((0, 2), np.intp)
            self._edges_cache = edges[np.lexsort((edges[:, 1], edges[:, 0]))]
            self._edge_blocks = [self._edges_cache]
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
            "vertices": self.num_vertices,
            "edges": int(self.edges.shape[0]),
            "candidate_pairs": self._candidates,
            "prm_neighbors": self._prm_neighbors,
            "batches": [dict(b) for b in self._batches[1:]],  # batch 0 is x0
            "seconds": seconds,
        }

    def transition_system(self) -> TransitionSystem:
        """Return T = (V, x0, E, AP, J) of the roadmap so far ([PPFM §4.2])."""
        return TransitionSystem.from_region_indices(self._points.copy(), self.edges.copy(), self.region_map,
                                                    self._regions, stats=self.stats)

    def check_motion(self, p: np.ndarray, q: np.ndarray) -> bool:
        """Ask OMPL (``SpaceInformation.checkMotion``: our motion validator) whether [p, q] is an edge."""
        if self._ompl is None:
            raise RuntimeError("RoadmapBuilder is closed")
        return self._ompl.check_motion(np.asarray(p, float), np.asarray(q, float))

    def prm_edges(self) -> np.ndarray:
        """Return the edges OMPL's PRM made itself (``prm_neighbors`` > 0), as sorted (E', 2) vertex pairs.

        Diagnostic (one Python step per milestone): these are always a subset of :attr:`edges`.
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


def build_roadmap(region_map: RegionMap, samples: int, radius: float, *, seed: int = 0,
                  sampler: Sampler = "uniform") -> TransitionSystem:
    """Build the transition system of [PPFM §4.1–4.2] (Algorithm 1) with ``samples`` samples and radius r.

    V = {x0} ∪ {m samples}, x0 is vertex 0; E is every pair within distance r whose segment is simple
    ([spec §3]), each once with i < j. A thin wrapper over :class:`RoadmapBuilder`.

    Parameters
    ----------
    region_map
        The environment ([PPFM §3]).
    samples
        m, the number of samples (not counting x0).
    radius
        r > 0.
    seed
        Non-negative integer; the same seed gives the same roadmap.
    sampler
        ``"uniform"`` or a :data:`BatchSampler`.

    Returns
    -------
    TransitionSystem
        With ``stats`` holding the parameters and the seconds of each stage.

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> ts = build_roadmap(fig1(), samples=100, radius=0.2, seed=0)
    >>> ts.num_states
    101
    >>> bool((ts.edges[:, 0] < ts.edges[:, 1]).all())
    True
    """
    with RoadmapBuilder(region_map, radius, seed=seed, sampler=sampler) as builder:
        builder.add_samples(samples)
        return builder.transition_system()
