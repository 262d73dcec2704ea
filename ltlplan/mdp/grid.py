"""The grid MDP abstraction of a 2-D environment ([PPFM §5.1, §5.3]; [spec §5]).

The box D is cut into ``nx × ny`` equal cells; each cell is one state of the MDP. States are numbered
**``s = i * ny + j``** for cell ``(i, j)`` (``i`` along x, ``j`` along y), so a C-ordered ``(nx, ny)`` array
and an ``(S,)`` state array are reshapes of each other. Every cell has the four actions of
:attr:`GridMDP.actions` (``right``, ``up``, ``left``, ``down``), and all transitions are one CSR matrix of
shape ``(4 S, S)`` whose row ``4 s + a`` is the distribution of action ``a`` at state ``s``; this is the
"CSR rows + row groups" form the solvers of :mod:`ltlplan.mdp.reachability` take
(``row_start = 4 * arange(S + 1)``).

Before any array is built, :func:`grid_mdp` estimates the memory of the grid and its solution and refuses a
job that would not fit (:func:`check_grid_size`, [spec §10]); where the abstraction loses what the map says
(a region that labels no cell, a start cell labelled obstacle) it warns with
:class:`~ltlplan.errors.AbstractionWarning`. The module is about 620 lines because the cell
division, the labelling rule K and the noise model are the one abstraction of [spec §5] and share its
tolerances; the file exports live in :mod:`ltlplan.mdp.export`.
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import shapely

from ltlplan.errors import AbstractionWarning, InputError
from ltlplan.world.inputs import real_parameter, shown
from ltlplan.world.regions import Region, RegionMap

ACTIONS: tuple[str, ...] = ("right", "up", "left", "down")
# (dx, dy) of each action, in the order of ACTIONS.
ACTION_DIRECTIONS = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=np.int64)

_REL_TOL = 1e-9        # [spec §5]: cell division and area tolerances, relative
_PROB_TOL = 1e-12      # [spec §5]: p_intended + 2 p_side may exceed 1 by this much
_BYTES_PER_CELL = 64   # the labelling's per-cell arrays (keys, masks, the inverse of np.unique)


@dataclass(frozen=True, eq=False)
class GridMDP:
    """The MDP M = (Q, q0, A, P, AP, K) of [PPFM Def. 2.2] on a grid of cells ([PPFM §5.1]; [spec §5]).

    Attributes
    ----------
    shape
        ``(nx, ny)``: number of cells along x and y.
    cell_size
        ``(hx, hy)``.
    origin
        ``(lo_x, lo_y)``: lower-left corner of D; cell ``(i, j)`` is
        ``[lo_x + i hx, lo_x + (i+1) hx] × [lo_y + j hy, lo_y + (j+1) hy]``.
    label_sets
        The distinct cell label sets K(q) that occur, in order of first occurrence (by state index).
    label_index
        (S,) int: ``K(state s) == label_sets[label_index[s]]``.
    propositions
        AP, sorted (all propositions of the map, not only those that occur).
    initial
        State index of q0 ([spec §5] tie rules).
    transitions
        CSR matrix (4 S, S): row ``4 s + a`` is the distribution of action ``a`` at state ``s``.
    p_intended, p_side
        The noise model ([spec §5]).
    over_approximated
        Labels given to a cell on any overlap: by default the map's avoid labels (its obstacle label and
        keepout mask labels, :attr:`RegionMap.avoid_labels <ltlplan.world.regions.RegionMap.avoid_labels>`);
        empty for grids made from labels directly.
    region_map
        The map the grid was built on (None for grids made from labels directly).
    stats
        Build seconds per stage.
    offset, full_shape
        For a window of a larger grid (:func:`ltlplan.mdp.crop.crop_grid_mdp`): the larger grid's index of
        cell (0, 0) and that grid's shape; ``(0, 0)`` and None for a whole grid.
    actions
        Action names, the index of each being its row offset in a state's row group.
    """

    shape: tuple[int, int]
    cell_size: tuple[float, float]
    origin: tuple[float, float]
    label_sets: tuple[frozenset[str], ...]
    label_index: np.ndarray
    propositions: tuple[str, ...]
    initial: int
    transitions: sp.csr_matrix
    p_intended: float = 0.8
    p_side: float = 0.1
    over_approximated: tuple[str, ...] = ()
    region_map: RegionMap | None = None
    stats: dict = field(default_factory=dict)
    actions: tuple[str, ...] = ACTIONS
    offset: tuple[int, int] = (0, 0)
    full_shape: tuple[int, int] | None = None

    @property
    def num_states(self) -> int:
        return int(self.shape[0] * self.shape[1])

    @property
    def num_actions(self) -> int:
        return len(self.actions)

    @cached_property
    def row_start(self) -> np.ndarray:
        """(S + 1,) int: the row group of state ``s`` is rows ``4 s .. 4 s + 3``."""
        return np.arange(0, self.num_actions * self.num_states + 1, self.num_actions, dtype=np.int64)

    @property
    def initial_cell(self) -> tuple[int, int]:
        return self.cell_of(self.initial)

    def state_index(self, i, j):
        """Return the state index ``i * ny + j`` of cell ``(i, j)`` (scalars or arrays)."""
        if np.ndim(i) or np.ndim(j):
            return np.asarray(i) * self.shape[1] + np.asarray(j)
        return int(i) * self.shape[1] + int(j)

    def cell_of(self, s):
        """Return the cell ``(i, j)`` of state ``s`` (scalar → tuple of ints, array → two arrays)."""
        if np.ndim(s):
            s = np.asarray(s)
            return s // self.shape[1], s % self.shape[1]
        return int(s) // self.shape[1], int(s) % self.shape[1]

    @cached_property
    def cell_centers(self) -> np.ndarray:
        """(S, 2) float: the centre of every cell, in state order."""
        i, j = self.cell_of(np.arange(self.num_states))
        return np.column_stack([self.origin[0] + (i + 0.5) * self.cell_size[0],
                                self.origin[1] + (j + 0.5) * self.cell_size[1]])

    def has_label(self, proposition: str) -> np.ndarray:
        """Return (S,) bool: the cells whose label set contains ``proposition``."""
        per_set = np.array([proposition in ls for ls in self.label_sets], dtype=bool)
        return per_set[self.label_index]

    def labels_grid(self) -> list[list[list[str]]]:
        """Return ``labels[i][j]``: the sorted labels of cell (i, j) ([spec §7])."""
        names = [sorted(ls) for ls in self.label_sets]
        idx = self.label_index.reshape(self.shape)
        return [[names[k] for k in row] for row in idx.tolist()]

    def to_prism_explicit(self, prefix: str | os.PathLike) -> dict[str, str]:
        """Write ``prefix.tra``, ``prefix.lab``, ``prefix.sta`` in PRISM's explicit format, all or none.

        See :func:`ltlplan.mdp.export.to_prism_explicit` (formats, reserved labels, atomicity).
        """
        from ltlplan.mdp.export import to_prism_explicit

        return to_prism_explicit(self, prefix)

    def to_storm_explicit(self, prefix: str | os.PathLike) -> dict[str, str]:
        """Write ``prefix.tra`` and ``prefix.lab`` in Storm's explicit format, both or neither.

        See :func:`ltlplan.mdp.export.to_storm_explicit`; readable by ``stormpy.build_model_from_explicit``.
        """
        from ltlplan.mdp.export import to_storm_explicit

        return to_storm_explicit(self, prefix)


def _check_probabilities(p_intended: float, p_side: float) -> tuple[float, float]:
    p_intended = real_parameter(p_intended, "p_intended", minimum=0.0, maximum=1.0, noun="probability")
    p_side = real_parameter(p_side, "p_side", minimum=0.0, maximum=1.0, noun="probability")
    if p_intended + 2.0 * p_side > 1.0 + _PROB_TOL:
        raise InputError(f"p_intended + 2 p_side = {p_intended + 2.0 * p_side:.15g} exceeds 1 "
                         f"(p_intended={p_intended!r}, p_side={p_side!r})", source="p_side")
    return p_intended, p_side


def _check_cell(cell, bounds: np.ndarray, outcomes: int, resolution: float | None = None
                ) -> tuple[tuple[int, int], tuple[float, float]]:
    """Return (shape, cell size) of the grid; ``resolution``: the map's pixel size on a map scenario.

    An extent that is a whole multiple of the size gives that many cells ([spec §5]). On a map, a size that
    is a whole number of pixels but does not divide the extent gives ``ceil(extent / h)`` cells: the grid
    overhangs D at the top/right by less than one cell (:func:`grid_mdp`, [spec §8]).
    """
    if not isinstance(cell, list | tuple | np.ndarray) or (isinstance(cell, np.ndarray) and cell.ndim == 0):
        sizes = [cell, cell]
    else:
        sizes = list(cell)  # each entry is checked below (a nested list too, which np.ndim cannot shape)
        if len(sizes) != 2:
            raise InputError(f"give one cell size H or two (HX HY), got {len(sizes)} values", source="cell")
    hs, extents = [], []
    for axis, h in zip("xy", sizes, strict=True):
        h = real_parameter(h, "cell", above=0.0, entry=f"cell size along {axis}")
        lo, hi = (float(b) for b in bounds["xy".index(axis)])
        hs.append(h)
        extents.append((lo, hi, hi - lo))
    # Before any array exists (a count in floats: it may be astronomically large or infinite).
    check_grid_size((extents[0][2] / hs[0]) * (extents[1][2] / hs[1]), outcomes)
    shape = []
    for axis, h, (lo, hi, extent) in zip("xy", hs, extents, strict=True):
        n = round(extent / h)
        if n >= 1 and abs(n * h - extent) <= _REL_TOL * extent:
            shape.append(int(n))
            continue
        if resolution is None:
            raise InputError(f"cell size {h!r} does not divide the extent {extent!r} of D along {axis} "
                             f"([{lo!r}, {hi!r}])", source="cell")
        pixels, k = round(extent / resolution), round(h / resolution)
        if k < 1 or abs(k * resolution - h) > _REL_TOL * h:
            raise InputError(f"cell size {h!r} along {axis} is not a whole number of map pixels and does "
                             f"not divide the extent {extent:g} of D: on this map ({pixels} pixels of "
                             f"{resolution:g} along {axis}) use a multiple of {resolution:g} (such as "
                             f"{resolution:g}, {2 * resolution:g}, {5 * resolution:g}) or a divisor of "
                             f"{extent:g}", source="cell")
        shape.append(-(-int(pixels) // int(k)))
    return (shape[0], shape[1]), (hs[0], hs[1])


def _padding(region_map: RegionMap, shape: tuple[int, int], cell_size: tuple[float, float]
             ) -> tuple[Region, ...]:
    """The space a padded grid covers beyond D, as box regions labelled as the map's unknown space.

    Empty when the grid is D itself, or when the map counts unknown space as free (then the padding is
    free space, which no region describes).
    """
    raster = region_map.raster
    if raster is None or raster.unknown == "free":
        return ()
    (lx, hx), (ly, hy) = (tuple(float(v) for v in row) for row in np.asarray(region_map.bounds, dtype=float))
    top_x, top_y = lx + shape[0] * cell_size[0], ly + shape[1] * cell_size[1]
    labels = frozenset({region_map.obstacle_label})
    pads = []
    if top_x > hx * (1 + _REL_TOL) + _REL_TOL:
        pads.append(Region.from_box("padding (right)", labels, [[hx, top_x], [ly, max(top_y, hy)]]))
    if top_y > hy * (1 + _REL_TOL) + _REL_TOL:
        pads.append(Region.from_box("padding (top)", labels, [[lx, hx], [hy, top_y]]))
    return tuple(pads)


def _outcomes(p_intended: float, p_side: float) -> int:
    """Distinct outcomes per action with positive probability: intended, two slips, stay."""
    stay = 1.0 - p_intended - 2.0 * p_side
    return max(1, int(p_intended > 0) + 2 * int(p_side > 0) + int(stay >= _PROB_TOL))


def check_grid_size(cells: float, outcomes: int = 3, actions: int = 4) -> None:
    """Refuse a grid MDP whose build and solution would not fit in memory ([spec §10]).

    The estimate is ``cells × actions × outcomes`` transitions times the solver's measured bytes per
    transition (:data:`ltlplan.mdp.reachability.BYTES_PER_TRANSITION`: the CSR matrix, the labels and the
    solver's working set together), plus the per-cell label arrays.

    Parameters
    ----------
    cells
        Number of cells (a float: it may be too large for an array index).
    outcomes, actions
        Outcomes per action with positive probability, actions per cell.

    Raises
    ------
    JobTooLargeError
        Naming the parameter ``cell``.

    Examples
    --------
    >>> check_grid_size(100.0)         # 10 x 10 cells: fine
    >>> check_grid_size(1e12)
    Traceback (most recent call last):
    ...
    ltlplan.errors.JobTooLargeError: cell: a grid of about 1e+12 cells (1.2e+13 transitions) needs about ...
    """
    from ltlplan.mdp.reachability import BYTES_PER_TRANSITION
    from ltlplan.sizing import check_memory

    transitions = float(cells) * actions * outcomes
    what = (f"a grid of about {float(cells):.3g} cells ({transitions:.3g} transitions)"
            if math.isfinite(transitions) else "a grid with more cells than a float can count")
    check_memory(what,
                 transitions * BYTES_PER_TRANSITION + float(cells) * _BYTES_PER_CELL, parameter="cell",
                 advice="use a larger cell")


def _initial_index(x: float, lo: float, h: float, n: int) -> int:
    # On a shared cell edge (within the relative tolerance) the smaller index; on D's upper edge the last.
    t = (x - lo) / h
    return int(min(max(math.ceil(t - _REL_TOL * n) - 1, 0), n - 1))


def grid_transitions(shape: tuple[int, int], p_intended: float = 0.8, p_side: float = 0.1) -> sp.csr_matrix:
    """Return the (4 S, S) CSR transition matrix of the grid noise model ([spec §5]).

    Row ``4 s + a``: the intended neighbour with ``p_intended``, each diagonal neighbour at ±45° with
    ``p_side``, the rest stays; an outcome outside the grid bounces back to the cell itself.
    """
    nx, ny = shape
    S = nx * ny
    stay = 1.0 - p_intended - 2.0 * p_side
    stay = 0.0 if stay < _PROB_TOL else stay
    d = ACTION_DIRECTIONS                                    # (4, 2)
    perp = np.column_stack([-d[:, 1], d[:, 0]])              # +90°: the "left" side of the direction
    offsets = np.stack([d, d + perp, d - perp, np.zeros_like(d)], axis=1)   # (4 actions, 4 outcomes, 2)
    probs = np.array([p_intended, p_side, p_side, stay])
    keep = probs > 0
    offsets, probs = offsets[:, keep], probs[keep]
    # Within a row the targets are s + (ox * ny + oy): the same offsets for every state, so their sorted
    # order is fixed per action; outcomes that leave the grid all land on s itself (offset 0). One slot per
    # distinct offset, filled with masks, gives the CSR arrays sorted and merged with no sort at run time.
    keys = offsets[..., 0] * ny + offsets[..., 1]                          # (4, k)
    slot_keys = [sorted(set(row.tolist()) | {0}) for row in keys]
    width = max(len(sk) for sk in slot_keys)
    slot_key = np.array([sk + [sk[-1]] * (width - len(sk)) for sk in slot_keys])   # (4, width)
    slot_of = np.array([[slot_keys[a].index(int(kk)) for kk in keys[a]] for a in range(4)])
    bounce_slot = np.array([slot_keys[a].index(0) for a in range(4)])
    from ltlplan.mdp import _grid_kernels

    offsets = np.ascontiguousarray(offsets)
    args = (nx, ny, offsets, probs, slot_key, slot_of, bounce_slot)
    empty = np.zeros(0, dtype=np.int64)
    # The loop visits every cell, action and slot whatever its arrays' sizes: its steps, for ltlplan._jit.
    work = 4.0 * S * (width + probs.size)
    nnz = _grid_kernels.fill_transitions.run(work, *args, empty, empty, np.zeros(0))     # count, then fill
    index = np.int32 if max(nnz, 4 * S) < 2**31 - 1 else np.int64             # scipy's choice
    indptr, indices, data = np.empty(4 * S + 1, dtype=index), np.empty(nnz, dtype=index), np.empty(nnz)
    _grid_kernels.fill_transitions.run(work, *args, indptr, indices, data)
    P = sp.csr_matrix((data, indices, indptr), shape=(4 * S, S))
    P.has_sorted_indices = True
    return P


def _cell_overlaps(region_map: RegionMap, shape, cell_size, origin):
    """Yield (region index, flat cell indices, overlap areas) for the cells near each region.

    Box regions: exact products of 1-D overlaps. Polygons: shapely areas of intersection, computed only for
    the cells of the polygon's bounding box that are neither disjoint from nor inside the polygon (an index
    range plays the STRtree's role: the cells are a regular grid).
    """
    nx, ny = shape
    hx, hy = cell_size
    ox, oy = origin
    for k, region in enumerate(region_map.regions):
        geom = region.geometry
        if region.is_box:
            bx = np.asarray(region.box, dtype=float)
            (xmin, xmax), (ymin, ymax) = bx[0], bx[1]
        else:
            xmin, ymin, xmax, ymax = shapely.bounds(geom)
        i0 = max(int(math.floor((xmin - ox) / hx)) - 1, 0)
        i1 = min(int(math.ceil((xmax - ox) / hx)) + 1, nx)
        j0 = max(int(math.floor((ymin - oy) / hy)) - 1, 0)
        j1 = min(int(math.ceil((ymax - oy) / hy)) + 1, ny)
        if i0 >= i1 or j0 >= j1:
            continue
        ci = np.arange(i0, i1)
        cj = np.arange(j0, j1)
        cx0, cx1 = ox + ci * hx, ox + (ci + 1) * hx
        cy0, cy1 = oy + cj * hy, oy + (cj + 1) * hy
        flat = (ci[:, None] * ny + cj[None, :]).ravel()
        if region.is_box:
            wx = np.clip(np.minimum(cx1, xmax) - np.maximum(cx0, xmin), 0.0, None)
            wy = np.clip(np.minimum(cy1, ymax) - np.maximum(cy0, ymin), 0.0, None)
            area = (wx[:, None] * wy[None, :]).ravel()
        elif _on_grid_lines(geom, (ox, oy), (hx, hy)):
            # Every edge on a grid line (a map's pixels at one cell per pixel): each cell is inside or its
            # interior misses the polygon, and its centre, half a cell from every edge, says which.
            inside = _centres_inside(geom, (ox, oy), (hx, hy), (i0, i1), (j0, j1))
            area = np.where(inside.ravel(), hx * hy, 0.0)
        else:
            boxes = shapely.box(np.repeat(cx0, cj.size), np.tile(cy0, ci.size),
                                np.repeat(cx1, cj.size), np.tile(cy1, ci.size))
            shapely.prepare(geom)
            area = np.zeros(flat.size)
            inside = shapely.contains_properly(geom, boxes)
            area[inside] = hx * hy
            touch = ~inside & shapely.intersects(geom, boxes)
            if touch.any():
                # Cells that only share boundary with the polygon (on a map's pixel grid, the cells along
                # its edges) overlap it with area 0: no intersection to compute.
                touch[touch] = ~shapely.touches(geom, boxes[touch])
            if touch.any():
                area[touch] = shapely.area(shapely.intersection(boxes[touch], geom))
        yield k, flat, area


def _on_grid_lines(geom, origin, cell_size, tol: float = 1e-12) -> bool:
    """Whether every edge of the polygon runs along a grid line: every edge is axis-parallel and every
    vertex lies on a corner of the cell grid (within ``tol`` of a cell, relative). Then the overlap of a
    cell with the polygon is the whole cell or has area at most ``tol`` of it, far below the labelling
    tolerance of [spec §5]."""
    rings = shapely.get_rings(shapely.get_parts(geom))
    xy, ring = shapely.get_coordinates(rings, return_index=True)
    if xy.size == 0:
        return False
    same_ring = ring[1:] == ring[:-1]
    step = np.diff(xy, axis=0)[same_ring]
    if not np.all((step[:, 0] == 0.0) | (step[:, 1] == 0.0)):
        return False
    for axis in (0, 1):
        t = (xy[:, axis] - origin[axis]) / cell_size[axis]
        if not np.all(np.abs(t - np.rint(t)) <= tol * np.maximum(1.0, np.abs(t))):
            return False
    return True


def _centres_inside(geom, origin, cell_size, rows: tuple[int, int], cols: tuple[int, int]) -> np.ndarray:
    """(i1 − i0, j1 − j0) bool: whether the centre of cell (i, j) lies in ``geom``, a polygon whose edges all
    run along grid lines (:func:`_on_grid_lines`), for the cells i0 ≤ i < i1, j0 ≤ j < j1.

    By the even-odd rule: a point off the boundary of a valid (multi)polygon, shells and holes alike, is
    inside when a ray from it crosses the boundary an odd number of times. The ray goes from the centre of
    cell (i, j), at height j + ½ in cell units, towards −x: it crosses a vertical edge at grid line e from
    row lo to hi exactly when e ≤ i and lo ≤ j < hi (no vertex on it: centres are half a cell off every
    grid line, horizontal edges never cross it). Each edge flips the parity of a quadrant of cells; the
    flips are summed as a 2-D difference array, O(cells + edges) where a point-in-polygon test per centre
    walks the boundary (1.4 s for a 1000² maze's walls, whose one polygon has 13,838 vertices).
    """
    (i0, i1), (j0, j1) = rows, cols
    ni, nj = i1 - i0, j1 - j0
    rings = shapely.get_rings(shapely.get_parts(geom))
    xy, ring = shapely.get_coordinates(rings, return_index=True)
    same = ring[1:] == ring[:-1]
    p, q = xy[:-1][same], xy[1:][same]
    vertical = p[:, 0] == q[:, 0]
    e = np.rint((p[vertical, 0] - origin[0]) / cell_size[0]).astype(np.int64)
    ya = np.rint((p[vertical, 1] - origin[1]) / cell_size[1]).astype(np.int64)
    yb = np.rint((q[vertical, 1] - origin[1]) / cell_size[1]).astype(np.int64)
    # An edge left of the window flips every row it spans there; one right of it flips nothing.
    e = np.clip(e - i0, 0, None)
    lo = np.clip(np.minimum(ya, yb) - j0, 0, nj)
    hi = np.clip(np.maximum(ya, yb) - j0, 0, nj)
    keep = (e < ni) & (lo < hi)
    e, lo, hi = e[keep], lo[keep], hi[keep]
    corners = np.concatenate([e * (nj + 1) + lo, e * (nj + 1) + hi])
    flips = (np.bincount(corners, minlength=(ni + 1) * (nj + 1)) & 1).astype(np.int8)
    flips = flips.reshape(ni + 1, nj + 1)
    parity = np.bitwise_xor.accumulate(np.bitwise_xor.accumulate(flips, axis=1), axis=0)
    return parity[:ni, :nj].astype(bool)


def cell_labels(region_map: RegionMap, shape: tuple[int, int], cell_size: tuple[float, float],
                over_approximated: Sequence[str] | None = None):
    """Return ``(label_sets, label_index)`` of the cells by the labelling rule K of [PPFM §5.1] / [spec §5].

    A cell whose interior meets a region carrying an over-approximated label (overlap area more than 1e-9 of
    the cell's) gets the over-approximated labels of all regions it meets; otherwise a cell lying wholly in
    one region (outside part at most 1e-9 of its area) gets that region's labels; otherwise the free label.
    ``over_approximated`` defaults to the map's avoid labels (:func:`avoid_labels`).

    Examples
    --------
    >>> from ltlplan.world.scenario import load_scenario
    >>> m = load_scenario({"bounds": [[0, 2], [0, 1]], "initial": [0.5, 0.5],
    ...                    "regions": [{"name": "G", "labels": ["goal1"], "box": [[1, 2], [0, 1]]}]})
    >>> sets, index = cell_labels(m, (2, 1), (1.0, 1.0))
    >>> [sorted(sets[k]) for k in index]
    [['free'], ['goal1']]
    """
    label_sets, label_index, _ = _label_cells(region_map, shape, cell_size,
                                              avoid_labels(region_map, over_approximated))
    return label_sets, label_index


def avoid_labels(region_map: RegionMap, over_approximated: Sequence[str] | None = None) -> tuple[str, ...]:
    """The over-approximated labels: ``over_approximated`` when given, else the map's avoid labels, sorted.

    The default is data of the map (its ``obstacle_label`` and keepout masks, [spec §5, §8]), never a
    fixed name: renaming the obstacle label keeps the abstraction exactly as safe.

    Examples
    --------
    >>> from ltlplan.world.scenario import load_scenario
    >>> m = load_scenario({"bounds": [[0, 1], [0, 1]], "initial": [0, 0], "obstacle_label": "wall",
    ...                    "regions": [{"name": "W", "labels": ["wall"], "box": [[0.5, 1], [0, 1]]},
    ...                                {"name": "G", "labels": ["goal1"], "box": [[0, 0.5], [0.5, 1]]}]})
    >>> avoid_labels(m), avoid_labels(m, ["wall", "goal1"])
    (('wall',), ('wall', 'goal1'))
    >>> avoid_labels(m, ["obstacle"])  # not this map's name for its walls: refused, never ignored
    Traceback (most recent call last):
    ...
    ltlplan.errors.InputError: over_approximated: 'obstacle' is not a proposition of the map; it has: ...
    """
    if over_approximated is None:
        return tuple(sorted(region_map.avoid_labels))
    if isinstance(over_approximated, str):
        raise InputError(f"expected a list of labels, got the text {over_approximated!r}",
                         source="over_approximated")
    try:
        labels = tuple(dict.fromkeys(over_approximated))
    except TypeError:  # not iterable, or an unhashable entry
        raise InputError(f"expected a list of labels, got {shown(over_approximated)}",
                         source="over_approximated") from None
    known = region_map.propositions
    for label in labels:
        # A misspelt label would leave the region it meant without its over-approximation: less safe.
        if not isinstance(label, str) or label not in known:
            raise InputError(f"{shown(label)} is not a proposition of the map; it has: {', '.join(known)}",
                             source="over_approximated")
    return labels


def _label_cells(region_map: RegionMap, shape: tuple[int, int], cell_size: tuple[float, float],
                 over_approximated: Sequence[str]):
    """:func:`cell_labels`, plus (K,) bool: the regions that gave their labels to at least one cell."""
    nx, ny = shape
    S = nx * ny
    origin = (float(region_map.bounds[0, 0]), float(region_map.bounds[1, 0]))
    cell_area = cell_size[0] * cell_size[1]
    over = tuple(dict.fromkeys(over_approximated))
    over_bit = {name: 1 << b for b, name in enumerate(over)}
    over_mask = np.zeros(S, dtype=np.int64)
    inside = np.full(S, -1, dtype=np.int64)
    met = np.zeros(len(region_map.regions), dtype=bool)
    for k, flat, area in _cell_overlaps(region_map, shape, cell_size, origin):
        region = region_map.regions[k]
        bits = sum(over_bit[name] for name in region.labels if name in over_bit)
        if bits:
            meets = area > _REL_TOL * cell_area
            over_mask[flat[meets]] |= bits
            met[k] = bool(meets.any())
        whole = area >= (1.0 - _REL_TOL) * cell_area
        inside[flat[whole]] = k
    K = len(region_map.regions)
    # One integer key per cell: region index for "wholly inside", K for free, K + 1 + mask for over-labels.
    key = np.where(over_mask > 0, K + 1 + over_mask, np.where(inside >= 0, inside, K))
    uniq, first, inverse = np.unique(key, return_index=True, return_inverse=True)

    def key_labels(u: int) -> frozenset[str]:
        if u > K:
            m = u - K - 1
            return frozenset(name for name in over if m & over_bit[name])
        if u == K:
            return frozenset({region_map.free_label})
        return region_map.regions[u].labels

    # A region labels a cell when it wins "wholly inside" somewhere, or (over-approximated) meets one.
    given = met.copy()
    given[uniq[uniq < K]] = True
    sets = [key_labels(int(u)) for u in uniq]
    # Distinct keys may share a label set (two goal1 regions); order label sets by first occurrence.
    order = np.argsort(first, kind="stable")
    label_sets: list[frozenset[str]] = []
    remap = np.empty(len(uniq), dtype=np.int64)
    for u in order.tolist():
        if sets[u] not in label_sets:
            label_sets.append(sets[u])
        remap[u] = label_sets.index(sets[u])
    return tuple(label_sets), remap[inverse.ravel()], given


def grid_mdp(region_map: RegionMap, cell=0.1, p_intended: float = 0.8, p_side: float = 0.1,
             over_approximated: Sequence[str] | None = None) -> GridMDP:
    """Return the grid MDP abstraction of a 2-D environment ([PPFM §5.1, §5.3]; [spec §5]).

    Parameters
    ----------
    region_map
        The environment; must be 2-D.
    cell
        Cell side ``h`` (square cells) or ``(hx, hy)``; must divide D's extent (relative tolerance 1e-9).
        On a map scenario ([spec §8]) a whole number of map pixels also works: the grid then covers D
        padded up to whole cells at the top/right, the padding labelled as the map's unknown space.
    p_intended, p_side
        Probability of the intended neighbour and of each ±45° neighbour; the rest stays in the cell.
    over_approximated
        Labels assigned to a cell on any overlap with a region carrying them; by default the map's avoid
        labels: its ``obstacle_label`` and the labels of its keepout masks ([spec §5, §8]).

    Returns
    -------
    GridMDP

    Raises
    ------
    InputError
        If the map is not 2-D, the cell size is not positive or does not divide D, or the probabilities are
        outside [0, 1] or ``p_intended + 2 p_side > 1`` (beyond 1e-12) (source ``cell``, ``p_intended``,
        ``p_side``).
    JobTooLargeError
        Before any array is built, when the grid and its solution would not fit in the available memory
        (:func:`check_grid_size`, parameter ``cell``).

    Warns
    -----
    AbstractionWarning
        When a region gives its labels to no cell at this cell size (a goal smaller than a cell vanishes
        and its probability would silently be 0), and when x0's cell is labelled with an over-approximated
        label (the obstacle label or a keepout label, by default).

    Examples
    --------
    >>> import numpy as np
    >>> from ltlplan.world.regions import Region, RegionMap
    >>> m = grid_mdp(RegionMap(bounds=np.array([[0., 1.], [0., 1.]]), initial=np.array([0.05, 0.05]),
    ...                        regions=()), cell=0.5)
    >>> m.shape, m.initial_cell, m.transitions.shape
    ((2, 2), (0, 0), (16, 4))
    """
    import time

    t0 = time.perf_counter()
    if not isinstance(region_map, RegionMap):
        raise InputError(f"expected a RegionMap (load_scenario gives one), got {shown(region_map)}",
                         source="region_map")
    source = region_map.source or "scenario"
    if region_map.dim != 2:
        raise InputError(f"the grid MDP needs a 2-D scenario, this one has n = {region_map.dim}",
                         source=source)
    if getattr(region_map, "initial_heading", None) is not None:
        raise InputError("initial has a heading (3rd entry), which only car-like robots use; the grid MDP "
                         "moves between cells: drop it", source=source)
    p_intended, p_side = _check_probabilities(p_intended, p_side)
    bounds = np.asarray(region_map.bounds, dtype=float)
    resolution = region_map.raster.grid.resolution if region_map.raster is not None else None
    shape, cell_size = _check_cell(cell, bounds, _outcomes(p_intended, p_side), resolution)
    origin = (float(bounds[0, 0]), float(bounds[1, 0]))
    over = avoid_labels(region_map, over_approximated)
    padding = _padding(region_map, shape, cell_size)
    # The padding lies beyond D: label the cells on a map whose box is the whole padded grid.
    grid_box = np.array([[origin[0], origin[0] + shape[0] * cell_size[0]],
                         [origin[1], origin[1] + shape[1] * cell_size[1]]])
    labelled = dataclasses.replace(region_map, bounds=np.maximum(bounds, grid_box) if padding else bounds,
                                   regions=region_map.regions + padding)
    label_sets, label_index, given = _label_cells(labelled, shape, cell_size, over)
    given = given[:len(region_map.regions)]
    t1 = time.perf_counter()
    P = grid_transitions(shape, p_intended, p_side)
    t2 = time.perf_counter()
    x0 = np.asarray(region_map.initial, dtype=float)
    i0 = _initial_index(float(x0[0]), origin[0], cell_size[0], shape[0])
    j0 = _initial_index(float(x0[1]), origin[1], cell_size[1], shape[1])
    _warn_lost(region_map, source, given, label_sets, cell_size)
    start_labels = label_sets[int(label_index[i0 * shape[1] + j0])]
    over_start = sorted(start_labels & set(over))
    if over_start:
        warnings.warn(AbstractionWarning(
            f"{source}: x0 = ({x0[0]:g}, {x0[1]:g}) lies in cell ({i0}, {j0}), which is labelled "
            f"{', '.join(over_start)} at cell size {cell_size[0]:g} x {cell_size[1]:g} (the cell meets "
            f"such a region): the run starts on {over_start[0]}"), stacklevel=2)
    return GridMDP(shape=shape, cell_size=cell_size, origin=origin, label_sets=label_sets,
                   label_index=label_index, propositions=region_map.propositions,
                   initial=i0 * shape[1] + j0, transitions=P, p_intended=p_intended, p_side=p_side,
                   over_approximated=over, region_map=region_map,
                   stats={"seconds": {"labels": t1 - t0, "transitions": t2 - t1}})


def _warn_lost(region_map: RegionMap, source: str, given: np.ndarray,
               label_sets: tuple[frozenset[str], ...], cell_size: tuple[float, float]) -> None:
    """Warn for every region that labels no cell: a goal smaller than a cell would silently vanish."""
    present = set().union(*label_sets)
    for k in np.flatnonzero(~given).tolist():
        region = region_map.regions[k]
        gone = sorted(region.labels - present)
        note = f"; no cell has {' or '.join(gone)} any more" if gone else ""
        # On an occupancy-grid map the regions are the map's pieces (walls, masks, then the zones): their
        # index is not the entry of the file's ``regions``, so the piece is named, not numbered.
        entry = f"regions[{k}] ({region.name})" if region_map.raster is None else f"region {region.name}"
        warnings.warn(AbstractionWarning(
            f"{source}: {entry} gives its labels {sorted(region.labels)} to no cell at "
            f"cell size {cell_size[0]:g} x {cell_size[1]:g}: no cell lies wholly inside it, or each one "
            f"that does meets an over-approximated region{note}"), stacklevel=3)


def grid_mdp_from_labels(label_grid: np.ndarray, label_sets: Sequence[frozenset[str]],
                         initial_cell: tuple[int, int] = (0, 0), *, cell_size=(1.0, 1.0),
                         origin=(0.0, 0.0), p_intended: float = 0.8, p_side: float = 0.1,
                         propositions: Sequence[str] | None = None) -> GridMDP:
    """Return a grid MDP from cell labels given directly (benchmarks, tests): no geometry involved.

    Parameters
    ----------
    label_grid
        (nx, ny) int array of indices into ``label_sets``.
    label_sets
        The label sets; those that no cell uses are dropped.
    initial_cell
        q0 as ``(i, j)``.
    """
    import time

    label_grid = np.asarray(label_grid)
    if label_grid.ndim != 2 or label_grid.size == 0:
        raise InputError(f"label grid must be a non-empty 2-D array, got shape {label_grid.shape}",
                         source="labels")
    p_intended, p_side = _check_probabilities(p_intended, p_side)
    nx, ny = label_grid.shape
    i0, j0 = (int(v) for v in initial_cell)
    if not (0 <= i0 < nx and 0 <= j0 < ny):
        raise InputError(f"initial cell {initial_cell} is outside the {nx} x {ny} grid", source="initial")
    check_grid_size(float(nx) * float(ny), _outcomes(p_intended, p_side))
    t0 = time.perf_counter()
    used, first, inverse = np.unique(label_grid.ravel(), return_index=True, return_inverse=True)
    # Same convention as the geometric constructor: label sets in order of first occurrence.
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    sets = [frozenset(label_sets[int(u)]) for u in used[order]]
    distinct = list(dict.fromkeys(sets))       # two indices may carry the same label set
    merge = np.array([distinct.index(ls) for ls in sets], dtype=np.int64)
    inverse = merge[rank[inverse.ravel()]]
    sets = distinct
    P = grid_transitions((nx, ny), p_intended, p_side)
    props = tuple(sorted(set().union(*sets) | set(propositions or ())))
    hx, hy = (float(c) for c in np.broadcast_to(cell_size, 2))
    ox, oy = (float(c) for c in origin)
    return GridMDP(shape=(nx, ny), cell_size=(hx, hy), origin=(ox, oy), label_sets=tuple(sets),
                   label_index=inverse.ravel().astype(np.int64), propositions=props,
                   initial=i0 * ny + j0, transitions=P, p_intended=p_intended, p_side=p_side,
                   stats={"seconds": {"transitions": time.perf_counter() - t0}})
