"""The point robot of the report ([PPFM §4.1]; [spec §3]): states are points of D, paths straight segments.

Distance is Euclidean (``np.linalg.norm`` of the difference, the arithmetic
:attr:`~ltlplan.roadmap.transys.TransitionSystem.edge_lengths` uses, so "distance ≤ r" means one thing
everywhere); an edge is a pair within r whose segment is simple, decided by the map's exact batch test
:meth:`~ltlplan.world.regions.RegionMap.simple_edges`. Paths are symmetric, so the roadmap is undirected.
"""

from __future__ import annotations

import numpy as np

from ltlplan.motion.base import MotionModel, SpaceSpec, euclidean_lengths, refuse_heading
from ltlplan.world.regions import RegionMap


class PointRobot(MotionModel):
    """A point that moves along straight segments, in any dimension n ≥ 2 ([spec §3]).

    Examples
    --------
    >>> from ltlplan.world.builtins import fig1
    >>> robot = PointRobot()
    >>> robot.space(fig1()).kind, robot.directed
    ('real_vector', False)
    >>> robot.distance(np.array([[0.0, 0.0]]), np.array([[0.3, 0.4]])).tolist()
    [0.5]
    """

    name = "point"
    directed = False

    def space(self, region_map: RegionMap) -> SpaceSpec:
        refuse_heading(region_map)  # a heading is for car-like robots only ([spec §9])
        return SpaceSpec("real_vector", np.asarray(region_map.bounds, dtype=float))

    def initial_state(self, region_map: RegionMap) -> np.ndarray:
        return np.asarray(region_map.initial, dtype=float).reshape(region_map.dim)

    def distance(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        starts, ends = np.asarray(starts, float), np.asarray(ends, float)
        return euclidean_lengths(zip(starts.T, ends.T, strict=True), len(starts))

    def edge_mask(self, region_map: RegionMap, starts: np.ndarray, ends: np.ndarray,
                  radius: float) -> np.ndarray:
        ok = self.distance(starts, ends) <= radius
        if ok.any():
            rows = np.flatnonzero(ok)
            ok[rows] = np.asarray(region_map.simple_edges(starts[rows], ends[rows]), dtype=bool)
        return ok

    def sample_paths(self, starts: np.ndarray, ends: np.ndarray, spacing: float) -> list[np.ndarray]:
        starts, ends = np.asarray(starts, float), np.asarray(ends, float)
        counts = np.maximum(1, np.ceil(self.distance(starts, ends) / spacing).astype(int))
        out = []
        for p, q, k in zip(starts, ends, counts.tolist(), strict=True):
            t = np.linspace(0.0, 1.0, k + 1)[:, None]
            line = p + t * (q - p)
            line[0], line[-1] = p, q
            out.append(line)
        return out
