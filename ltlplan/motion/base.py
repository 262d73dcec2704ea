"""The motion-model interface that the roadmap builder programs against ([spec §3, §9]).

A :class:`MotionModel` describes one kind of robot: its states, its steering (the path between two
states), the length of that path, and which paths are edges of the roadmap under the simple-edge rule of
[spec §2]. The builder in :mod:`ltlplan.roadmap.prm` only calls the methods below, in batches of numpy
arrays; it builds the OMPL state space from :meth:`MotionModel.space`, plain data, so that OMPL objects
never leave that module.

Candidate pairs
---------------
Algorithm 1 connects every pair within distance r ([PPFM §4.1]). Checking all pairs is quadratic, so the
builder asks the model for a *superset* of the pairs within r and then applies the exact test
:meth:`MotionModel.edge_mask`, which compares the model's own distance with r. The default
(:meth:`MotionModel.candidate_pairs`) is the Euclidean ball of radius r over the position coordinates, from
a grid of cells (:func:`euclidean_pairs`): for the point robot it is the pairs within r themselves (with a
relative slack of 1e-9 so that the exact test decides borderline pairs); for a car-like robot the path
between two poses is at least as long as the straight segment between their positions (a curve joining
two points is never shorter than the segment), so the Euclidean ball of radius r over (x, y) contains every
pair whose path is at most r long. A directed model gets both orientations of each pair.
"""

from __future__ import annotations

import itertools
import math
from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ltlplan.errors import InputError
from ltlplan.world.inputs import real_parameter
from ltlplan.world.regions import RegionMap
from ltlplan.world.travel import TravelCost

ROBOTS: tuple[str, ...] = ("point", "dubins", "reeds-shepp")
"""Names accepted by :func:`motion_model` (and by ``robot=`` of ``build_roadmap`` and ``plan``)."""

# Relative slack on the neighbour search's radius; the exact test then decides with the model's own
# arithmetic.
RADIUS_SLACK = 1e-9


@dataclass(frozen=True)
class SpaceSpec:
    """The state space of a model, in plain data; :mod:`ltlplan.roadmap.prm` builds the OMPL space.

    Attributes
    ----------
    kind
        ``"real_vector"`` (OMPL ``RealVectorStateSpace(n)``), ``"dubins"`` (``DubinsStateSpace(ρ, False)``)
        or ``"reeds_shepp"`` (``ReedsSheppStateSpace(ρ)``).
    bounds
        (n, 2) bounds of the position coordinates (the box D).
    turning_radius
        ρ for the car-like kinds, None otherwise.
    """

    kind: str
    bounds: np.ndarray
    turning_radius: float | None = None

    @property
    def state_dim(self) -> int:
        """Coordinates of one state: n for a point, 3 (x, y, θ) for a car."""
        return int(self.bounds.shape[0]) + (0 if self.kind == "real_vector" else 1)


class MotionModel(ABC):
    """A robot model as the roadmap builder sees it (see the module docstring).

    Attributes
    ----------
    name
        ``"point"``, ``"dubins"`` or ``"reeds-shepp"``.
    directed
        Whether the path from u to v may differ from the path from v to u (then the roadmap's edges are
        ordered pairs).
    turning_radius
        A car's ρ; None for the point robot.
    has_heading
        Whether states are poses (x, y, θ) rather than points of D (a car, [spec §9]).
    """

    name: str = ""
    directed: bool = False
    turning_radius: float | None = None
    has_heading: bool = False

    @abstractmethod
    def space(self, region_map: RegionMap) -> SpaceSpec:
        """Return the state space on the map's box D, refusing maps the model cannot handle."""

    def state_dim(self, region_map: RegionMap) -> int:
        """Number of coordinates of a state on this map."""
        return self.space(region_map).state_dim

    @abstractmethod
    def initial_state(self, region_map: RegionMap) -> np.ndarray:
        """Return x0 as a state (a car's heading defaults to 0 when the scenario gives none)."""

    def positions(self, states: np.ndarray, region_map: RegionMap) -> np.ndarray:
        """Return the map coordinates of states: the first ``region_map.dim`` columns."""
        return np.asarray(states, dtype=float)[:, :region_map.dim]

    @abstractmethod
    def distance(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Return, per row, the length of the model's path from ``starts[k]`` to ``ends[k]`` (edge cost)."""

    @abstractmethod
    def edge_mask(self, region_map: RegionMap, starts: np.ndarray, ends: np.ndarray,
                  radius: float) -> np.ndarray:
        """Return, per row, whether the path from start to end is an edge: length ≤ r, simple ([spec §2])."""

    def check_edges(self, region_map: RegionMap, starts: np.ndarray, ends: np.ndarray,
                    radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Return (:meth:`edge_mask`, :meth:`distance`) per row: the builder keeps the lengths of the edges
        as their costs. Models that compute both at once override it."""
        return self.edge_mask(region_map, starts, ends, radius), self.distance(starts, ends)

    def check_clear_edges(self, starts: np.ndarray, ends: np.ndarray,
                          radius: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`check_edges` for pairs whose path cannot meet a boundary: (edge or not, length) per row.

        The builder calls it for the pairs with an end that
        :meth:`~ltlplan.world.regions.RegionMap.clear_of_boundaries` clears for the radius: a path at most
        r long stays within r of both its ends, so it lies in one region's interior and is simple, and
        only the length rule and whatever the model rejects on its own are left. The default is the
        length rule on :meth:`distance`; a model with rules of its own beyond the map overrides it.
        """
        lengths = self.distance(starts, ends)
        return lengths <= radius, lengths

    def edge_costs(self, starts: np.ndarray, ends: np.ndarray, cost: TravelCost) -> np.ndarray:
        """Return, per row, the cost of the path from ``starts[k]`` to ``ends[k]`` under ``cost``
        ([spec §4, §8]): its length, or its travel time.

        The default is a straight segment: its Euclidean length (:func:`euclidean_lengths`, the arithmetic
        of the roadmap's edge lengths), times the exact mean slowness along it
        (:meth:`~ltlplan.world.travel.SpeedField.slowness`) for travel time. A reverse penalty applies to a
        Reeds–Shepp car only (:func:`check_cost` refuses it for other robots).
        """
        P = np.atleast_2d(np.asarray(starts, dtype=float))
        Q = np.atleast_2d(np.asarray(ends, dtype=float))
        lengths = euclidean_lengths(zip(P.T, Q.T, strict=True), len(P))
        if cost.metric == "time":
            assert cost.speed is not None
            return lengths * cost.speed.slowness(P, Q)
        return lengths

    def check_cost(self, cost: TravelCost) -> None:
        """Refuse a cost this robot cannot drive: a reverse penalty on a robot that never reverses."""
        if cost.reverse_penalty != 1.0:
            raise InputError(f"applies only to robot 'reeds-shepp' (a reverse metre costs K); the "
                             f"{self.name} robot never drives in reverse", source="reverse_penalty")

    @abstractmethod
    def sample_paths(self, starts: np.ndarray, ends: np.ndarray, spacing: float) -> list[np.ndarray]:
        """Return, per row, the path as a dense polyline of states at spacing ≤ ``spacing``; its first and
        last rows are exactly the given start and end."""

    def sample_reverse(self, starts: np.ndarray, ends: np.ndarray, spacing: float) -> list[np.ndarray]:
        """Return, per row, one flag per row of :meth:`sample_paths`: whether the robot leaves that state
        driving in reverse (the last state: whether it arrives so). Only a Reeds–Shepp car ever does."""
        return [np.zeros(len(line), dtype=bool) for line in self.sample_paths(starts, ends, spacing)]

    def lift(self, points: np.ndarray, rng: np.random.Generator,
             targets: np.ndarray | None = None) -> np.ndarray:
        """Turn sampled positions into states (identity for a point robot).

        Parameters
        ----------
        points
            (k, n) positions in D.
        rng
            Generator for any random part (a car's heading).
        targets
            Optional (k, n) positions each state should be headed for (a guided sampler passes the centre
            of the region it samples for); None for no preference.
        """
        return np.asarray(points, dtype=float)

    def candidate_pairs(self, states: np.ndarray, start: int, radius: float,
                        region_map: RegionMap) -> tuple[np.ndarray, np.ndarray]:
        """Return (i, j): a superset of the pairs within distance r that involve a vertex ≥ ``start``.

        ``states[start:]`` are the new vertices; pairs among the older ones were checked before. Undirected
        models return each pair once with i < j; directed models return both orientations.
        """
        pos = self.positions(states, region_map)
        i, j = euclidean_pairs(pos, start, radius * (1.0 + RADIUS_SLACK))
        if self.directed:
            return np.concatenate([i, j]), np.concatenate([j, i])
        return i, j

    def describe(self) -> dict:
        """The model's parameters for ``stats`` and JSON: ``robot`` and, for cars, ``turning_radius``."""
        out: dict = {"robot": self.name}
        if self.turning_radius is not None:
            out["turning_radius"] = self.turning_radius
        return out


def euclidean_lengths(columns: Iterable[tuple[np.ndarray, np.ndarray]], count: int) -> np.ndarray:
    """Row-wise Euclidean lengths |b − a| from the coordinates taken one axis at a time: ``(a_k, b_k)``.

    sqrt(Σ_k (b_k − a_k)²), summed in coordinate order: for rows this short (fewer than 8 coordinates) the
    arithmetic of ``np.linalg.norm(b - a, axis=1)`` bit for bit, so "length ≤ r" means one thing for the
    edge test, the edge costs and ``Plan.verify()``; it is several times faster and, when the columns are
    gathered lazily, needs no (E, n) temporaries.

    Examples
    --------
    >>> a, b = np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[3.0, 4.0], [1.0, 2.0]])
    >>> euclidean_lengths(zip(a.T, b.T), 2).tolist()
    [5.0, 1.0]
    """
    total = np.zeros(count)
    for a, b in columns:
        d = b - a
        d *= d
        total += d
    return np.sqrt(total)


def euclidean_pairs(points: np.ndarray, start: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs (i, j), i < j, j ≥ ``start``, at Euclidean distance ≤ ``radius`` (in no particular order).

    A grid of cells of side s ≥ r (compiled loop, :mod:`ltlplan.motion._kernels`): a point's partners lie
    in its own cell or the cells around it. The side is r unless a grid that fine would have far more cells
    than there are points (a tiny r); then it grows until the cells number at most about four per point.

    Examples
    --------
    >>> i, j = euclidean_pairs(np.array([[0.0, 0], [0.1, 0], [1, 1], [0.15, 0]]), 2, 0.2)
    >>> sorted(zip(i.tolist(), j.tolist()))
    [(0, 3), (1, 3)]
    """
    points = np.ascontiguousarray(points, dtype=float)
    n, dim = points.shape
    empty = np.zeros(0, dtype=np.intp)
    if start >= n:
        return empty, empty
    from ltlplan.motion import _kernels

    lo = points.min(axis=0)
    extent = points.max(axis=0) - lo
    side = float(radius)
    max_cells = 4.0 * n + 1024
    while True:
        with np.errstate(over="ignore"):
            per_axis = np.floor(extent / side) + 1.0
            total = float(np.prod(per_axis))
        if total <= max_cells:  # False for inf and nan too
            break
        side *= 1.25
    dims = per_axis.astype(np.int64)
    stencil = np.array(list(itertools.product((-1, 0, 1), repeat=dim)), dtype=np.int64).reshape(-1, dim)
    first_nonzero = stencil[np.arange(len(stencil)), np.argmax(stencil != 0, axis=1)]
    half = stencil[first_nonzero > 0]
    # Beyond D's diameter every pair is within reach: clamp before the powers, which would overflow.
    reach = min(float(radius), 2.0 * float(np.sqrt(np.sum(extent * extent))) + 1.0)
    # A first guess of the output: the expected pairs of n uniform points (the output grows beyond it).
    ball = math.pi ** (dim / 2) / math.gamma(dim / 2 + 1) * reach ** dim
    volume = float(np.prod(np.maximum(extent, reach)))
    new = n - start
    share = min(1.0, ball / volume) if volume > 0 else 1.0
    guess = 1.1 * new * (start + new / 2) * share
    # The loop's steps: one per point and cell, and the candidates, a few times the expected pairs.
    work = float(n) + float(np.prod(dims)) + 3.0 * (3 ** dim / 2 ** dim) * guess
    i, j = _kernels.pairs_within.run(work, points, lo, side, dims, half, int(start), reach * reach,
                                     int(min(guess, 2**40)) + 1024)
    return i, j


def check_turning_radius(value: object) -> float:
    """Return ρ as a float, or raise InputError unless it is a finite number > 0."""
    return real_parameter(value, "turning_radius", above=0.0)


def refuse_heading(region_map: RegionMap) -> None:
    """Raise InputError when the scenario gives x0 a heading: only car-like robots use one ([spec §9]).

    The scenario loader keeps a third ``initial`` entry as ``RegionMap.initial_heading``; a point robot
    would silently drop it, so the point model refuses it where the robot is resolved against the map.

    Examples
    --------
    >>> from ltlplan.world.scenario import load_scenario
    >>> m = load_scenario({"bounds": [[0, 1], [0, 1]], "initial": [0.5, 0.5, 0.5], "regions": []})
    >>> refuse_heading(m)
    Traceback (most recent call last):
    ...
    ltlplan.errors.InputError: robot: initial has a heading (3rd entry)... which only car-like robots use; ...
    """
    heading = getattr(region_map, "initial_heading", None)
    if heading is not None or np.asarray(region_map.initial).size > region_map.dim:
        where = f" (in {region_map.source})" if region_map.source else ""
        raise InputError(f"initial has a heading (3rd entry){where}, which only car-like robots use; "
                         "give robot='dubins' or 'reeds-shepp', or drop it", source="robot")


def motion_model(robot: str | MotionModel | None = "point",
                 turning_radius: float | None = None) -> MotionModel:
    """Return the motion model named ``robot`` (``"point"``, ``"dubins"``, ``"reeds-shepp"``), or ``robot``.

    Parameters
    ----------
    robot
        A name of :data:`ROBOTS`, a :class:`MotionModel` (returned as is), or None for the point robot.
    turning_radius
        ρ > 0, required for the car-like robots; refused for the point robot.

    Examples
    --------
    >>> motion_model("dubins", turning_radius=0.05).directed
    True
    >>> motion_model("point").name
    'point'
    """
    if isinstance(robot, MotionModel):
        if turning_radius is not None and robot.turning_radius != turning_radius:
            raise InputError("give the turning radius to the model, not both", source="turning_radius")
        return robot
    name = "point" if robot is None else robot
    if name == "point":
        if turning_radius is not None:
            raise InputError("the point robot has no turning radius; use robot='dubins' or 'reeds-shepp'",
                             source="turning_radius")
        from ltlplan.motion.point import PointRobot

        return PointRobot()
    if name in ("dubins", "reeds-shepp"):
        if turning_radius is None:
            raise InputError(f"robot {name!r} needs a turning radius", source="turning_radius")
        from ltlplan.motion.car import DubinsCar, ReedsSheppCar

        cls = DubinsCar if name == "dubins" else ReedsSheppCar
        return cls(check_turning_radius(turning_radius))
    raise InputError(f"unknown robot {robot!r}; known: {', '.join(ROBOTS)}", source="robot")
