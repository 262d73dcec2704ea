"""The one adapter to OMPL ([spec §3, §9]): state spaces, validity and motion checks, the sampler behind
PRM, PRM itself, and OMPL's own distance and interpolation.

This is the only module that imports OMPL, and OMPL objects never leave it: the roadmap builder
(:mod:`ltlplan.roadmap.prm`) drives an :class:`OmplPrm` with numpy arrays in and out, the car models
(:mod:`ltlplan.motion.curves`) ask :func:`ompl_interpolate` to settle near-ties between path types, and
:meth:`Plan.verify <ltlplan.planning.plan.Plan.verify>` re-checks car plans with :func:`ompl_path_lengths`
and :func:`ompl_interpolate`, which share no code with ltlplan's own closed-form paths. It imports nothing
of ltlplan at run time (a motion model is read through its methods), so any layer may use it.

Who does what
-------------
OMPL (``ompl.geometric.PRM`` over a ``RealVectorStateSpace(n)`` with the bounds of D, or over
``DubinsStateSpace(ρ, isSymmetric=False)`` / ``ReedsSheppStateSpace(ρ)`` for cars) draws and keeps the
vertices: its ``ValidStateSampler`` (:class:`_FeedSampler`, installed with
``SpaceInformation.setValidStateSamplerAllocator``) draws i.i.d. uniform samples with OMPL's own ``RNG``
([PPFM §4.1.1]), or hands PRM points that a batch sampler proposed; every vertex passes the
``StateValidityChecker`` (inside the closed box D); PRM adds each one as a milestone. The
``MotionValidator`` accepts exactly the model's edges ([spec §2, §9]) of length at most r, so every motion
OMPL checks gets the specification's answer; the builder's exact edge pass makes PRM's own connections
unnecessary (see :mod:`ltlplan.roadmap.prm`).

Determinism: OMPL's process-wide ``RNG.setSeed`` is not used. It refuses 0, only affects RNGs created after
it, and complains once any RNG exists; instead the sampler owns an ``ou.RNG`` with a local seed, so a
roadmap depends on its seed alone, not on what else the process did with OMPL.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

if TYPE_CHECKING:
    from ltlplan.motion.base import MotionModel, SpaceSpec
    from ltlplan.world.regions import RegionMap

# Milestones after which PRM's roadmap is cleared on a space that is not a metric (see OmplPrm).
_NON_METRIC_BATCH = 50


def _reader(kind: str, dim: int) -> Callable[[ob.State], list[float]]:
    """How to read an OMPL state of this kind as a list of floats (a point, or x, y, θ)."""
    if kind == "real_vector":
        return lambda state: list(state[0:dim])
    return lambda state: [state.getX(), state.getY(), state.getYaw()]


def _writer(kind: str, dim: int) -> Callable[[ob.State, list[float]], None]:
    """How to write a list of floats into an OMPL state of this kind."""
    if kind == "real_vector":
        if dim == 2:  # the common case, once per sample: item assignment is cheaper than a slice
            def write_2d(state: ob.State, x: list[float]) -> None:
                state[0] = x[0]
                state[1] = x[1]
            return write_2d

        def write(state: ob.State, x: list[float]) -> None:
            state[0:dim] = x
        return write

    def write_pose(state: ob.State, x: list[float]) -> None:
        state.setX(x[0])
        state.setY(x[1])
        state.setYaw(x[2])
    return write_pose


def _space(kind: str, bounds: np.ndarray, turning_radius: float | None) -> ob.StateSpace:
    """Build the OMPL state space of a model's :class:`~ltlplan.motion.base.SpaceSpec` ([spec §3, §9])."""
    dim = int(bounds.shape[0])
    if kind == "real_vector":
        space = ob.RealVectorStateSpace(dim)
    elif kind == "dubins":
        space = ob.DubinsStateSpace(float(turning_radius or 0.0), False)  # isSymmetric=False: directed
    elif kind == "reeds_shepp":
        space = ob.ReedsSheppStateSpace(float(turning_radius or 0.0))
    else:
        raise ValueError(f"unknown state space kind {kind!r}")
    rv_bounds = ob.RealVectorBounds(dim)
    for d in range(dim):
        rv_bounds.setLow(d, float(bounds[d, 0]))
        rv_bounds.setHigh(d, float(bounds[d, 1]))
    space.setBounds(rv_bounds)
    return space


class _InsideBox(ob.StateValidityChecker):
    """OMPL validity checker: a state is valid iff its position lies in the closed box D ([spec §1, §3])."""

    def __init__(self, si: ob.SpaceInformation, bounds: np.ndarray, read: Callable) -> None:
        super().__init__(si)
        self._dim = int(bounds.shape[0])
        self._low = bounds[:, 0].tolist()
        self._high = bounds[:, 1].tolist()
        self._read = read

    def valid_values(self, x: list[float]) -> bool:
        # A plain loop, not all() over a generator: called once per sample, it costs less. x may carry a
        # heading after the position (strict=False stops at the position).
        for lo, v, hi in zip(self._low, x, self._high, strict=False):  # noqa: SIM110
            if not lo <= v <= hi:
                return False
        return True

    def isValid(self, state: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        # OMPL's C++ side needs a real Python bool (a numpy bool raises std::bad_cast).
        return bool(self.valid_values(self._read(state)))


class _SimpleEdgeValidator(ob.MotionValidator):
    """OMPL motion validator: accept exactly the edges of the model ([spec §2, §9]) of length at most r."""

    def __init__(self, si: ob.SpaceInformation, region_map: RegionMap, radius: float, robot: MotionModel,
                 read: Callable) -> None:
        super().__init__(si)
        self._map = region_map
        self._radius = radius
        self._robot = robot
        self._read = read

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL's name)
        p = np.array([self._read(s1)])
        q = np.array([self._read(s2)])
        return bool(self._robot.edge_mask(self._map, p, q, self._radius)[0])


class _FeedSampler(ob.ValidStateSampler):
    """OMPL valid-state sampler behind PRM: hands out queued points, else draws uniformly with OMPL's RNG.

    Every state it returns is valid (queued points pass the validity checker; uniform draws are checked
    too unless rounding keeps every draw inside D, see below) and is recorded in ``drawn``, in the order
    PRM receives them, so the builder knows its vertices without asking PRM.

    Speed: :meth:`sample` is the one Python call PRM makes per sample, about 10⁶ of them for a large
    roadmap, so its body is a closure over local variables (no attribute look-ups on this nanobind object)
    and PRM's termination condition is evaluated in C++: a condition that never fires by itself
    (``plannerNonTerminatingCondition``), terminated from here once the batch is complete.
    """

    def __init__(self, si: ob.SpaceInformation, checker: _InsideBox, spec: SpaceSpec, seed: int,
                 write: Callable) -> None:
        super().__init__(si)
        self.setName("ltlplan")
        dim = spec.state_dim
        self._dim = dim
        # A pose's heading is drawn uniformly in [−π, π) like the coordinates ([spec §9]).
        bounds = [(float(lo), float(hi)) for lo, hi in spec.bounds]
        if spec.kind != "real_vector":
            bounds.append((-math.pi, math.pi))
        self._rng = ou.RNG(seed)  # a local seed: deterministic whatever else in the process uses OMPL
        uniform = self._rng.uniformReal
        valid = checker.valid_values
        # OMPL draws (hi − lo)·u + lo with 0 <= u <= 1 (std::uniform_real_distribution, which can round
        # to 1). Rounding is monotone, so a draw lies in [lo, fl(fl(hi − lo) + lo)], fused multiply-add or
        # not; where that end is at most hi on every position axis, every uniform draw is inside D and needs
        # no check (about a microsecond per sample at a million samples). Queued points are always checked.
        draws_inside = all((hi - lo) + lo <= hi for lo, hi in bounds[:len(spec.bounds)])
        # The batch in progress: queue (popped from the end), the drawn points' coordinates one after the
        # other, [attempts, target coordinates, limit], stop. Flat floats, not a list per point: a million
        # small lists are a million objects for Python's cycle collector, whose passes over them cost up
        # to a second at a million samples; floats are not tracked.
        queue: list[list[float]] = []
        drawn: list[float] = []
        counters = [0, 0, 0]
        stop: list[ob.PlannerTerminationCondition] = []
        fix_heading = spec.kind != "real_vector"  # a pose's third entry; a 3-D point's z is left alone

        def sample(state: ob.State) -> bool:
            counters[0] += 1
            if counters[0] > counters[2]:
                stop[0].terminate()
            queued = bool(queue)
            x = queue.pop() if queued else [uniform(lo, hi) for lo, hi in bounds]
            if fix_heading and x[2] >= math.pi:
                x[2] = -math.pi  # uniformReal may return the upper end; headings live in [−π, π)
            write(state, x)
            if (queued or not draws_inside) and not valid(x):
                return False
            drawn.extend(x)
            if len(drawn) >= counters[1]:
                stop[0].terminate()
            return True

        # The common case in full: uniform draws of a 2-D point robot, all inside D. Every draw is a
        # sample, so there are no attempts to count and no limit to watch; the state is written in place.
        # This body costs about two thirds of the general one above in Python per sample.
        uniform_2d = None
        if spec.kind == "real_vector" and dim == 2 and draws_inside:
            (l0, h0), (l1, h1) = bounds
            keep = drawn.append

            def uniform_2d(state: ob.State) -> bool:
                x = uniform(l0, h0)
                y = uniform(l1, h1)
                state[0] = x
                state[1] = y
                keep(x)
                keep(y)
                if len(drawn) >= counters[1]:
                    stop[0].terminate()
                return True

        self._general, self._uniform_2d = sample, uniform_2d
        # The same draws without PRM (:meth:`draw`): a point robot's uniform samples, all inside D.
        self._draw_box = bounds if spec.kind == "real_vector" and draws_inside else None
        self._sample = sample
        self._queue, self._drawn, self._counters, self._stop = queue, drawn, counters, stop

    def start(self, points: np.ndarray | None, target: int, limit: int,
              stop: ob.PlannerTerminationCondition) -> None:
        """Begin a batch: ``stop.terminate()`` after ``target`` samples or more than ``limit`` attempts."""
        self._queue[:] = [] if points is None else points.tolist()[::-1]  # popped from the end
        self._drawn.clear()
        self._counters[:] = [0, target * self._dim, limit]
        self._stop[:] = [stop]
        self._sample = self._uniform_2d if points is None and self._uniform_2d is not None else self._general
        if target <= 0:
            stop.terminate()

    def finish(self) -> None:
        self._stop.clear()  # the condition belongs to one growRoadmap call
        if self._sample is self._uniform_2d:
            self._counters[0] = self.count  # one attempt per sample on that path

    @property
    def count(self) -> int:
        return len(self._drawn) // self._dim

    @property
    def attempts(self) -> int:
        return self._counters[0]

    @property
    def can_draw(self) -> bool:
        """Whether :meth:`draw` gives what PRM would get: uniform draws of a point, every one inside D."""
        return self._draw_box is not None

    def draw(self, count: int) -> np.ndarray:
        """``count`` uniform samples, (count, dim): the calls of ``uniformReal`` that :meth:`sample` makes
        for them, in the same order, so the same numbers; without PRM around each one."""
        box = self._draw_box
        assert box is not None
        uniform = self._rng.uniformReal
        out: list[float] = []
        keep = out.append
        for _ in range(count):
            for lo, hi in box:
                keep(uniform(lo, hi))
        self._counters[0] = count  # one attempt per sample, as on PRM's uniform path
        return np.array(out, dtype=float).reshape(count, self._dim)

    def take(self) -> np.ndarray:
        out = np.array(self._drawn, dtype=float).reshape(-1, self._dim)
        self._drawn.clear()
        return out

    def sample(self, state: ob.State) -> bool:
        return self._sample(state)

    def sampleNear(self, state: ob.State, near: ob.State, distance: float) -> bool:  # noqa: N802
        # Only PRM's expandRoadmap asks for this; the builder never expands (bounce walks are not i.i.d.).
        return False


class OmplPrm:
    """The OMPL objects of one roadmap, kept together so that they can be released at once.

    No OMPL object holds a Python reference back to this one, so dropping it frees everything.
    """

    def __init__(self, region_map: RegionMap, radius: float, seed: int, prm_neighbors: int,
                 robot: MotionModel) -> None:
        spec = robot.space(region_map)
        dim = spec.state_dim
        read, write = _reader(spec.kind, dim), _writer(spec.kind, dim)
        space = _space(spec.kind, spec.bounds, spec.turning_radius)
        si = ob.SpaceInformation(space)
        checker = _InsideBox(si, spec.bounds, read)
        si.setStateValidityChecker(checker)
        validator = _SimpleEdgeValidator(si, region_map, radius, robot, read)
        si.setMotionValidator(validator)
        sampler = _FeedSampler(si, checker, spec, seed, write)
        si.setValidStateSamplerAllocator(lambda _si: sampler)
        si.setup()
        prm = og.PRM(si)
        # Without a problem definition PRM defers its setup and prints an "Info:" line.
        prm.setProblemDefinition(ob.ProblemDefinition(si))
        prm.setMaxNearestNeighbors(prm_neighbors)
        prm.setup()
        self.dim = dim
        self.read, self.write = read, write
        self.space, self.si, self.prm = space, si, prm
        self.checker, self.validator, self.sampler = checker, validator, sampler
        # On a space that is not a metric (OMPL's asymmetric Dubins space) PRM keeps its milestones in a
        # linear nearest-neighbour list, and its connection strategy copies and scans that whole list for
        # every new milestone even when it connects nothing: sampling grows with the square of m (4,000
        # Dubins samples took 4.9 s, 20,000 about two minutes). When PRM connects nothing itself, its
        # roadmap is only where the vertices pass through (the builder keeps its own copy of every one),
        # so it is cleared every few dozen milestones: the same draws in the same order, in linear time
        # (20,000 Dubins samples in 0.35 s).
        self.clear_every = _NON_METRIC_BATCH if prm_neighbors == 0 and not space.isMetricSpace() else None
        self.connects = prm_neighbors > 0

    def grow(self, count: int, queue: np.ndarray | None) -> np.ndarray:
        """Let PRM add ``count`` milestones (the queued points first); return them in PRM's order.

        When PRM connects nothing (``prm_neighbors`` 0) and the batch is a point robot's uniform draws,
        PRM would only store the sampler's draws, which the builder keeps itself: the sampler then draws
        them directly (:meth:`_FeedSampler.draw`), the same numbers in the same order, without a PRM step
        and a Python callback per sample (4.7 s of an 8.5 s roadmap at a million samples before, 0.35 s).
        """
        if queue is None and not self.connects and self.sampler.can_draw:
            return self.sampler.draw(count)
        if self.clear_every is None or count == 0:
            return self._grow(count, queue)
        parts = []
        for first in range(0, count, self.clear_every):
            part = min(self.clear_every, count - first)
            parts.append(self._grow(part, None if queue is None else queue[first:first + part]))
            self.prm.clear()
        return np.concatenate(parts)

    def _grow(self, count: int, queue: np.ndarray | None) -> np.ndarray:
        sampler = self.sampler
        ptc = ob.plannerNonTerminatingCondition()
        sampler.start(queue, count, 100 * count + 1000, ptc)
        self.prm.growRoadmapPtc(ptc)
        sampler.finish()
        if sampler.count != count:
            raise RuntimeError(f"OMPL's PRM added {sampler.count} of {count} milestones")
        return sampler.take()

    def check_motion(self, p: np.ndarray, q: np.ndarray) -> bool:
        # The Python wrappers own states from allocState (freeState on them would free twice).
        s1, s2 = self.si.allocState(), self.si.allocState()
        self.write(s1, [float(v) for v in p])
        self.write(s2, [float(v) for v in q])
        return bool(self.si.checkMotion(s1, s2))

    def planner_graph(self) -> tuple[np.ndarray, list[list[int]]]:
        """PRM's own roadmap: its milestones and, per milestone, the milestones it connected it to."""
        data = ob.PlannerData(self.si)
        self.prm.getPlannerData(data)
        n = data.numVertices()
        points = np.array([self.read(data.getVertex(v).getState()) for v in range(n)], dtype=float)
        return points.reshape(n, self.dim), [list(data.getEdges(v)) for v in range(n)]

    def close(self) -> None:
        # Planner first: it holds the space information, which holds checker, validator and sampler.
        for name in ("prm", "si", "sampler", "validator", "checker", "space"):
            self.__dict__.pop(name, None)


def _path_space(kind: str, turning_radius: float) -> tuple[ob.StateSpace, Callable]:
    if kind not in ("dubins", "reeds_shepp"):
        raise ValueError(f"not a car-like state space: {kind!r}")
    space = _space(kind, np.array([[-1.0, 1.0], [-1.0, 1.0]]), turning_radius)
    return space, _writer(kind, 3)


def ompl_path_lengths(kind: str, turning_radius: float, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """OMPL's own ``distance`` between poses on a ``"dubins"`` or ``"reeds_shepp"`` space (one call per row).

    For tests and plan verification: the roadmap uses the vectorized paths of :mod:`ltlplan.motion`.

    Examples
    --------
    >>> ompl_path_lengths("dubins", 0.1, np.array([[0.0, 0.0, 0.0]]), np.array([[0.5, 0.0, 0.0]])).round(12)
    array([0.5])
    """
    space, write = _path_space(kind, turning_radius)
    # States from allocState are owned by their Python wrappers: never freeState them.
    a, b = space.allocState(), space.allocState()
    out = np.empty(len(starts))
    for k, (p, q) in enumerate(zip(np.asarray(starts, float).tolist(), np.asarray(ends, float).tolist(),
                                   strict=True)):
        write(a, p)
        write(b, q)
        out[k] = space.distance(a, b)
    return out


def ompl_interpolate(kind: str, turning_radius: float, start: np.ndarray, end: np.ndarray,
                     fractions: np.ndarray) -> np.ndarray:
    """Poses along OMPL's own path from ``start`` to ``end`` at the given fractions of its length."""
    space, write = _path_space(kind, turning_radius)
    a, b, c = space.allocState(), space.allocState(), space.allocState()
    write(a, [float(v) for v in start])
    write(b, [float(v) for v in end])
    out = np.empty((len(fractions), 3))
    for k, t in enumerate(np.asarray(fractions, float).tolist()):
        space.interpolate(a, b, t, c)
        out[k] = (c.getX(), c.getY(), c.getYaw())
    return out
