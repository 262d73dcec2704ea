"""Tests of the grid MDP abstraction ([PPFM §5.1, §5.3]; [spec §5]) and its PRISM / Storm exports."""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from ltlplan.errors import AbstractionWarning, InputError
from ltlplan.mdp.grid import ACTIONS, grid_mdp, grid_mdp_from_labels, grid_transitions
from ltlplan.mdp.reachability import max_reachability
from ltlplan.world.scenario import load_scenario


def scenario(regions, bounds=((0.0, 1.0), (0.0, 1.0)), initial=(0.05, 0.05)):
    return load_scenario({"bounds": [list(b) for b in bounds], "initial": list(initial),
                          "regions": regions})


def cells_with(mdp, proposition) -> set[tuple[int, int]]:
    i, j = mdp.cell_of(np.flatnonzero(mdp.has_label(proposition)))
    return set(zip(i.tolist(), j.tolist(), strict=True))


def reference_labels(region_map, shape, cell_size, over=("obstacle",)):
    """[spec §5]'s rule, cell by cell with scalar shapely calls (the slow, obvious form)."""
    nx, ny = shape
    hx, hy = cell_size
    lo = region_map.bounds[:, 0]
    out = {}
    for i in range(nx):
        for j in range(ny):
            cell = shapely.box(lo[0] + i * hx, lo[1] + j * hy, lo[0] + (i + 1) * hx, lo[1] + (j + 1) * hy)
            area = cell.area
            over_labels, inside = set(), None
            for region in region_map.regions:
                a = cell.intersection(region.geometry).area
                if a > 1e-9 * area and region.labels & set(over):
                    over_labels |= region.labels & set(over)
                if a >= (1 - 1e-9) * area:
                    inside = region
            if over_labels:
                out[i, j] = frozenset(over_labels)
            elif inside is not None:
                out[i, j] = inside.labels
            else:
                out[i, j] = frozenset({region_map.free_label})
    return out


def reference_transitions(nx, ny, p_i, p_s):
    """[spec §5]'s outcomes, state by state (dense, small grids only)."""
    S = nx * ny
    P = np.zeros((4 * S, S))
    moves = {"right": (1, 0), "up": (0, 1), "left": (-1, 0), "down": (0, -1)}
    for i in range(nx):
        for j in range(ny):
            s = i * ny + j
            for a, name in enumerate(ACTIONS):
                dx, dy = moves[name]
                sides = [(dx - dy, dy + dx), (dx + dy, dy - dx)]  # ±45°
                outcomes = [((dx, dy), p_i)] + [(o, p_s) for o in sides] + [((0, 0), 1 - p_i - 2 * p_s)]
                for (ox, oy), p in outcomes:
                    ti, tj = i + ox, j + oy
                    t = ti * ny + tj if 0 <= ti < nx and 0 <= tj < ny else s
                    P[4 * s + a, t] += p
    P[P < 1e-12] = 0.0
    return P


# ---------------------------------------------------------------------------------------------------------
# Cells, states, initial state


def test_shape_state_numbering_and_actions():
    mdp = grid_mdp(scenario([]), cell=(0.25, 0.5))
    assert mdp.shape == (4, 2) and mdp.cell_size == (0.25, 0.5) and mdp.num_states == 8
    assert mdp.actions == ("right", "up", "left", "down")
    assert mdp.state_index(3, 1) == 7 and mdp.cell_of(7) == (3, 1)
    i, j = mdp.cell_of(np.arange(8))
    assert np.array_equal(mdp.state_index(i, j), np.arange(8))
    np.testing.assert_allclose(mdp.cell_centers[mdp.state_index(2, 1)], [0.625, 0.75])
    assert mdp.transitions.shape == (32, 8)
    assert np.array_equal(mdp.row_start, 4 * np.arange(9))


@pytest.mark.parametrize("x0, cell", [
    ((0.05, 0.05), (0, 0)),
    ((0.0, 0.0), (0, 0)),
    ((0.1, 0.2), (0, 1)),          # on shared cell edges: the smaller index per axis
    ((0.3, 0.95), (2, 9)),         # 0.3 / 0.1 is 2.9999999999999996 in binary: still on the edge
    ((0.7, 0.7), (6, 6)),
    ((1.0, 1.0), (9, 9)),          # the upper edge of D: the last cell
    ((1.0, 0.55), (9, 5)),
    ((0.99, 0.01), (9, 0)),
])
def test_initial_cell_tie_rules(x0, cell):
    assert grid_mdp(scenario([], initial=x0), cell=0.1).initial_cell == cell


def test_initial_cell_rectangular_and_offset_domain():
    m = grid_mdp(scenario([], bounds=((-1.0, 1.0), (2.0, 3.0)), initial=(0.0, 2.5)), cell=(0.5, 0.25))
    assert m.shape == (4, 4)
    assert m.initial_cell == (1, 1)


# ---------------------------------------------------------------------------------------------------------
# Labels ([PPFM §5.1] K)


def test_grid_aligned_decimal_geometry_comes_out_exactly_as_drawn():
    regions = [
        {"name": "R1", "labels": ["obstacle"], "box": [[0.3, 0.5], [0.2, 0.7]]},
        {"name": "G", "labels": ["goal1"], "box": [[0.7, 0.9], [0.7, 0.9]]},
        {"name": "T", "labels": ["goal2"], "polygon": [[0.1, 0.8], [0.3, 0.8], [0.3, 1.0], [0.1, 1.0]]},
        {"name": "L", "labels": ["obstacle"],
         "polygon": [[0.6, 0.0], [0.9, 0.0], [0.9, 0.1], [0.7, 0.1], [0.7, 0.3], [0.6, 0.3]]},
    ]
    mdp = grid_mdp(scenario(regions), cell=0.1)
    expected_obstacle = {(i, j) for i in (3, 4) for j in range(2, 7)}
    expected_obstacle |= {(6, 0), (7, 0), (8, 0), (6, 1), (6, 2)}
    assert cells_with(mdp, "obstacle") == expected_obstacle
    assert cells_with(mdp, "goal1") == {(7, 7), (7, 8), (8, 7), (8, 8)}
    assert cells_with(mdp, "goal2") == {(1, 8), (1, 9), (2, 8), (2, 9)}
    assert len(cells_with(mdp, "free")) == 100 - 10 - 5 - 4 - 4
    # Every cell has exactly one label set, and label_sets/label_index describe them.
    assert set(mdp.label_sets) == {frozenset({"free"}), frozenset({"obstacle"}), frozenset({"goal1"}),
                                   frozenset({"goal2"})}
    assert mdp.labels_grid()[3][2] == ["obstacle"] and mdp.labels_grid()[0][0] == ["free"]
    assert mdp.propositions == ("free", "goal1", "goal2", "obstacle")


def test_partial_overlap_rules_and_configurable_over_approximation():
    regions = [
        {"name": "O", "labels": ["obstacle"], "box": [[0.25, 0.35], [0.0, 0.1]]},     # half of two cells
        {"name": "G", "labels": ["goal1"], "box": [[0.55, 0.8], [0.5, 0.8]]},         # not whole in (5, *)
        {"name": "W", "labels": ["obstacle", "wall"], "box": [[0.0, 0.1], [0.9, 1.0]]},
    ]
    region_map = scenario(regions)
    mdp = grid_mdp(region_map, cell=0.1)
    assert cells_with(mdp, "obstacle") == {(2, 0), (3, 0), (0, 9)}
    assert cells_with(mdp, "goal1") == {(i, j) for i in (6, 7) for j in (5, 6, 7)}
    assert cells_with(mdp, "wall") == set()  # only the over-approximated label of W is given
    assert mdp.labels_grid()[5][6] == ["free"]
    over = grid_mdp(region_map, cell=0.1, over_approximated=("obstacle", "goal1"))
    assert cells_with(over, "goal1") == {(i, j) for i in (5, 6, 7) for j in (5, 6, 7)}


def test_polygon_with_hole_against_reference():
    regions = [{"name": "R", "labels": ["obstacle"],
                "polygon": [[0.05, 0.05], [0.95, 0.1], [0.6, 0.93]],
                "holes": [[[0.4, 0.3], [0.6, 0.3], [0.5, 0.5]]]},
               {"name": "G", "labels": ["goal1"], "polygon": [[0.0, 0.5], [0.3, 0.9], [0.0, 1.0]]}]
    region_map = scenario(regions)
    mdp = grid_mdp(region_map, cell=0.05)
    ref = reference_labels(region_map, mdp.shape, mdp.cell_size)
    got = mdp.labels_grid()
    assert all(set(got[i][j]) == ref[i, j] for (i, j) in ref)


@st.composite
def random_boxes(draw):
    """Disjoint boxes with coordinates on a 0.05 grid (half of them off the 0.1 cell lines)."""
    boxes: list[tuple[float, float, float, float]] = []
    for _ in range(draw(st.integers(1, 6))):
        x0, y0 = draw(st.integers(0, 18)), draw(st.integers(0, 18))
        x1, y1 = x0 + draw(st.integers(1, 6)), y0 + draw(st.integers(1, 6))
        x1, y1 = min(x1, 20), min(y1, 20)
        b = shapely.box(x0 / 20, y0 / 20, x1 / 20, y1 / 20)
        if any(b.intersection(shapely.box(*o)).area > 0 for o in boxes):
            continue
        boxes.append((x0 / 20, y0 / 20, x1 / 20, y1 / 20))
    labels = [draw(st.sampled_from([["obstacle"], ["goal1"], ["goal2", "home"]])) for _ in boxes]
    return [{"name": f"R{k}", "labels": lab, "box": [[b[0], b[2]], [b[1], b[3]]]}
            for k, (b, lab) in enumerate(zip(boxes, labels, strict=True))]


@pytest.mark.filterwarnings("ignore::ltlplan.errors.AbstractionWarning")
@settings(max_examples=25, deadline=None)
@given(regions=random_boxes(), cell=st.sampled_from([0.1, 0.05, 0.25, (0.2, 0.1)]))
def test_labels_equal_cell_by_cell_reference(regions, cell):
    region_map = scenario(regions)
    mdp = grid_mdp(region_map, cell=cell)
    ref = reference_labels(region_map, mdp.shape, mdp.cell_size)
    got = mdp.labels_grid()
    assert all(set(got[i][j]) == ref[i, j] for (i, j) in ref)
    assert len(set(mdp.label_sets)) == len(mdp.label_sets)
    assert set(mdp.label_sets) == set(ref.values())


# ---------------------------------------------------------------------------------------------------------
# Transitions


def test_transition_rows_interior_corner_and_remainder():
    P = grid_transitions((3, 3), 0.8, 0.1)
    ny = 3
    centre = 1 * ny + 1
    right = P[4 * centre + 0].toarray().ravel()
    assert right[2 * ny + 1] == 0.8 and right[2 * ny + 2] == 0.1 and right[2 * ny + 0] == 0.1
    up = P[4 * centre + 1].toarray().ravel()
    assert up[1 * ny + 2] == 0.8 and up[0 * ny + 2] == 0.1 and up[2 * ny + 2] == 0.1
    # The corner (0, 0): "left" and "down" bounce back entirely; "right" loses its down-right slip.
    corner = P[0:4].toarray()
    assert corner[2, 0] == pytest.approx(1.0) and corner[3, 0] == pytest.approx(1.0)
    assert corner[0, 0] == pytest.approx(0.1) and corner[0, 1 * ny] == 0.8 and corner[0, 1 * ny + 1] == 0.1
    # A stay-in-place remainder: 1 - 0.5 - 2 * 0.2.
    Q = grid_transitions((3, 3), 0.5, 0.2)
    assert Q[4 * centre, centre] == pytest.approx(0.1)
    # No explicit zeros when p_side = 0.
    Z = grid_transitions((3, 3), 1.0, 0.0)
    assert Z.nnz == 36 and (Z.data > 0).all()


@settings(max_examples=20, deadline=None)
@given(nx=st.integers(1, 6), ny=st.integers(1, 6), p_i=st.floats(0.0, 1.0), frac=st.floats(0.0, 1.0))
def test_transitions_equal_reference(nx, ny, p_i, frac):
    p_s = frac * (1.0 - p_i) / 2.0
    P = grid_transitions((nx, ny), p_i, p_s)
    np.testing.assert_allclose(P.toarray(), reference_transitions(nx, ny, p_i, p_s), atol=1e-12)
    np.testing.assert_allclose(np.asarray(P.sum(axis=1)).ravel(), 1.0, atol=1e-12)
    assert P.has_sorted_indices and (P.data > 0).all()


# ---------------------------------------------------------------------------------------------------------
# Bad input ([spec §5])


@pytest.mark.parametrize("kwargs, source, match", [
    ({"cell": 0.3}, "cell", "does not divide"),
    ({"cell": (0.1, 0.3)}, "cell", "along y"),
    ({"cell": 0.0}, "cell", "positive"),
    ({"cell": -0.1}, "cell", "positive"),
    ({"cell": float("nan")}, "cell", "positive"),
    ({"cell": float("inf")}, "cell", "positive"),
    ({"cell": (0.1, 0.1, 0.1)}, "cell", "one cell size"),
    ({"cell": "0.1"}, "cell", "number"),
    ({"cell": 2.0}, "cell", "does not divide"),
    ({"p_intended": 1.2}, "p_intended", "outside"),
    ({"p_intended": -0.1}, "p_intended", "outside"),
    ({"p_intended": float("nan")}, "p_intended", "outside"),
    ({"p_side": -0.01}, "p_side", "outside"),
    ({"p_side": 1.5}, "p_side", "outside"),
    ({"p_intended": 0.8, "p_side": 0.2}, "p_side", "exceeds 1"),
    ({"p_intended": 0.8, "p_side": 0.1 + 1e-11}, "p_side", "exceeds 1"),
])
def test_bad_input_is_refused(kwargs, source, match):
    with pytest.raises(InputError, match=match) as info:
        grid_mdp(scenario([]), **{"cell": 0.1, **kwargs})
    assert info.value.source == source


def test_rounding_within_tolerances_is_accepted():
    m = grid_mdp(scenario([]), cell=0.1, p_intended=0.8, p_side=0.1 + 1e-13)
    assert m.shape == (10, 10)
    assert grid_mdp(scenario([]), cell=1 / 3).shape == (3, 3)
    assert grid_mdp(scenario([], bounds=((0, 0.3), (0, 0.7))), cell=0.1).shape == (3, 7)


def test_three_dimensional_scenarios_are_refused():
    rm = load_scenario({"bounds": [[0, 1], [0, 1], [0, 1]], "initial": [0.5, 0.5, 0.5], "regions": []})
    with pytest.raises(InputError, match="2-D"):
        grid_mdp(rm, cell=0.1)


def test_from_labels_refuses_bad_initial_cell():
    with pytest.raises(InputError, match="outside"):
        grid_mdp_from_labels(np.zeros((2, 2), dtype=int), [frozenset({"free"})], (2, 0))


# ---------------------------------------------------------------------------------------------------------
# Exports


def _fig_like():
    regions = [{"name": "O", "labels": ["obstacle"], "box": [[0.2, 0.4], [0.0, 0.6]]},
               {"name": "G", "labels": ["goal1"], "box": [[0.6, 0.8], [0.6, 0.8]]}]
    return grid_mdp(scenario(regions), cell=0.2)


def test_prism_explicit_format(tmp_path):
    mdp = _fig_like()
    paths = mdp.to_prism_explicit(tmp_path / "grid")
    S, P = mdp.num_states, mdp.transitions
    tra = (tmp_path / "grid.tra").read_text().splitlines()
    assert tra[0] == f"{S} {4 * S} {P.nnz}"
    rows = [line.split() for line in tra[1:]]
    assert all(len(r) == 5 and r[4] in ACTIONS and ACTIONS.index(r[4]) == int(r[1]) for r in rows)
    back = sp.csr_matrix(([float(r[3]) for r in rows], ([4 * int(r[0]) + int(r[1]) for r in rows],
                                                       [int(r[2]) for r in rows])), shape=P.shape)
    assert (back != P).nnz == 0  # repr-exact probabilities
    keys = [(int(r[0]), int(r[1]), int(r[2])) for r in rows]
    assert keys == sorted(keys)
    lab = (tmp_path / "grid.lab").read_text().splitlines()
    header = dict(re.findall(r'(\d+)="([^"]+)"', lab[0]))
    assert header["0"] == "init" and header["1"] == "deadlock"
    assert list(header.values()) == ["init", "deadlock", *mdp.propositions]
    per_state = {int(line.split(":")[0]): {header[k] for k in line.split(":")[1].split()} for line in lab[1:]}
    assert per_state[mdp.initial] >= {"init"}
    for s in range(S):
        assert per_state.get(s, set()) - {"init"} == set(mdp.label_sets[mdp.label_index[s]])
    sta = (tmp_path / "grid.sta").read_text().splitlines()
    assert sta[0] == "(i,j)" and sta[1 + 7] == f"7:{mdp.cell_of(7)}".replace(" ", "")
    assert set(paths) == {"tra", "lab", "sta"}


def test_storm_reads_the_export_and_gives_the_same_values(tmp_path):
    stormpy = pytest.importorskip("stormpy")
    mdp = _fig_like()
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")
    ours = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid)
    prop = stormpy.parse_properties('Pmax=? [ !"obstacle" U "goal1" ]')[0]

    def check(model):
        assert model.nr_states == mdp.num_states and model.nr_choices == 4 * mdp.num_states
        assert model.nr_transitions == mdp.transitions.nnz
        assert list(model.initial_states) == [mdp.initial]
        env = stormpy.environments.sound()
        env.solver().min_max().precision = stormpy.Rational(1e-12)
        res = stormpy.model_checking(model, prop, only_initial_states=False, environment=env)
        np.testing.assert_allclose(np.array(res.get_value_vector()), ours.values,
                                   atol=2 * ours.epsilon + 1e-9)

    paths = mdp.to_storm_explicit(tmp_path / "storm")
    check(stormpy.build_model_from_explicit(paths["tra"], paths["lab"]))
    # The PRISM files carry the same model: Storm reads their body once given its own header style.
    prism = mdp.to_prism_explicit(tmp_path / "prism")
    with open(prism["tra"]) as fh:
        body = [" ".join(line.split()[:4]) for line in fh.read().splitlines()[1:]]
    (tmp_path / "conv.tra").write_text("mdp\n" + "\n".join(body) + "\n")
    with open(prism["lab"]) as fh:
        lab = fh.read().splitlines()
    names = dict(re.findall(r'(\d+)="([^"]+)"', lab[0]))
    lines = [f"{line.split(':')[0]} " + " ".join(names[k] for k in line.split(":")[1].split())
             for line in lab[1:]]
    (tmp_path / "conv.lab").write_text("#DECLARATION\n" + " ".join(names.values()) + "\n#END\n"
                                       + "\n".join(lines) + "\n")
    check(stormpy.build_model_from_explicit(str(tmp_path / "conv.tra"), str(tmp_path / "conv.lab")))


def test_grid_mdp_values_match_from_labels():
    """The geometric and the label-grid constructors build the same MDP for the same cells."""
    mdp = _fig_like()
    again = grid_mdp_from_labels(mdp.label_index.reshape(mdp.shape), mdp.label_sets, mdp.initial_cell,
                                 cell_size=mdp.cell_size, origin=mdp.origin)
    assert (again.transitions != mdp.transitions).nnz == 0
    assert [again.label_sets[k] for k in again.label_index] == [mdp.label_sets[k] for k in mdp.label_index]
    assert math.isclose(again.cell_size[0], 0.2)


# ---------------------------------------------------------------------------------------------------------
# Hardening ([spec §10]): size estimates, lost regions, reserved labels, atomic exports


def reference_labelling_regions(region_map, shape, cell_size, over=("obstacle",)) -> set[int]:
    """Regions that give their labels to some cell, by [spec §5]'s rule with scalar shapely calls."""
    nx, ny = shape
    hx, hy = cell_size
    lo = region_map.bounds[:, 0]
    given = set()
    for i in range(nx):
        for j in range(ny):
            cell = shapely.box(lo[0] + i * hx, lo[1] + j * hy, lo[0] + (i + 1) * hx, lo[1] + (j + 1) * hy)
            meets_over, inside = False, None
            for k, region in enumerate(region_map.regions):
                a = cell.intersection(region.geometry).area
                if region.labels & set(over):
                    if a > 1e-9 * cell.area:
                        given.add(k)
                        meets_over = True
                elif a >= (1 - 1e-9) * cell.area:
                    inside = k
            if inside is not None and not meets_over:
                given.add(inside)
    return given


@settings(max_examples=20, deadline=None)
@given(regions=random_boxes(), cell=st.sampled_from([0.1, 0.25, (0.2, 0.1), 0.5]))
def test_exactly_the_regions_that_label_no_cell_are_warned(regions, cell):
    import warnings

    from ltlplan.errors import AbstractionWarning

    region_map = scenario(regions, initial=(0.99, 0.99))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mdp = grid_mdp(region_map, cell=cell)
    found = [re.search(r"regions\[(\d+)\]", str(w.message)) for w in caught
             if issubclass(w.category, AbstractionWarning)]
    warned = {int(m.group(1)) for m in found if m is not None}
    expected = set(range(len(regions))) - reference_labelling_regions(region_map, mdp.shape, mdp.cell_size)
    assert warned == expected


def test_goal_smaller_than_a_cell_warns_and_names_the_label():
    from ltlplan import scenarios
    from ltlplan.errors import AbstractionWarning

    with pytest.warns(AbstractionWarning, match=r"regions\[6\] \(R7\).*no cell has goal1 any more"):
        mdp = grid_mdp(scenarios.fig3(), cell=0.25)
    assert not mdp.has_label("goal1").any()


def test_start_in_an_obstacle_cell_warns():
    import warnings

    from ltlplan.errors import AbstractionWarning

    regions = [{"name": "O", "labels": ["obstacle"], "box": [[0.0, 0.12], [0.0, 0.12]]}]
    with pytest.warns(AbstractionWarning, match=r"x0 = \(0.05, 0.05\) lies in cell \(0, 0\).*obstacle"):
        grid_mdp(scenario(regions), cell=0.1)
    # The next cell along x meets the obstacle too; a start there warns, a start beyond it does not.
    with pytest.warns(AbstractionWarning, match=r"cell \(1, 0\)"):
        grid_mdp(scenario(regions, initial=(0.15, 0.05)), cell=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        grid_mdp(scenario(regions, initial=(0.25, 0.05)), cell=0.1)


@pytest.mark.parametrize("cell", [0.0001, 1e-300, (1e-200, 0.1)])
def test_grid_too_large_for_memory_is_refused_before_building(cell):
    from ltlplan import scenarios
    from ltlplan.errors import JobTooLargeError

    with pytest.raises(JobTooLargeError, match="cell: a grid (of about|with more cells)") as info:
        grid_mdp(scenarios.fig3(), cell=cell)
    assert info.value.source == "cell" and info.value.needed > info.value.available


def test_grid_size_estimate_follows_the_memory_limit(monkeypatch):
    """The estimate is cells x 4 actions x outcomes x BYTES_PER_TRANSITION (+ per-cell labels): a limit just
    above it for a 100 x 100 grid admits that grid, a limit just below refuses it; both constructors."""
    from ltlplan.errors import JobTooLargeError
    from ltlplan.mdp.reachability import BYTES_PER_TRANSITION

    needed = 1e4 * 4 * 3 * BYTES_PER_TRANSITION + 1e4 * 64
    monkeypatch.setenv("LTLPLAN_MEMORY_LIMIT", str(int(needed * 1.01)))
    assert grid_mdp(scenario([]), cell=0.01).shape == (100, 100)
    grid_mdp_from_labels(np.zeros((100, 100), dtype=int), [frozenset({"free"})])
    monkeypatch.setenv("LTLPLAN_MEMORY_LIMIT", str(int(needed * 0.99)))
    with pytest.raises(JobTooLargeError, match="1e\\+04 cells"):
        grid_mdp(scenario([]), cell=0.01)
    with pytest.raises(JobTooLargeError):
        grid_mdp_from_labels(np.zeros((100, 100), dtype=int), [frozenset({"free"})])
    # Without slips there is one outcome per action: the same grid needs a third of that.
    grid_mdp(scenario([]), cell=0.01, p_intended=1.0, p_side=0.0)


def _reserved_map():
    regions = [{"name": "A", "labels": ["init"], "box": [[0.0, 0.4], [0.6, 1.0]]},
               {"name": "B", "labels": ["deadlock", "goal1"], "box": [[0.6, 1.0], [0.6, 1.0]]},
               {"name": "C", "labels": ["init_label"], "box": [[0.6, 1.0], [0.0, 0.4]]}]
    return grid_mdp(scenario(regions), cell=0.2)


def test_reserved_labels_round_trip_through_storm(tmp_path):
    stormpy = pytest.importorskip("stormpy")
    from ltlplan.errors import AbstractionWarning
    from ltlplan.mdp.export import exported_labels

    mdp = _reserved_map()
    names = exported_labels(mdp.propositions)
    assert names["init"] == "init_label_" and names["deadlock"] == "deadlock_label"
    assert names["init_label"] == "init_label" and len(set(names.values())) == len(names)
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        paths = mdp.to_storm_explicit(tmp_path / "m")
    assert sorted(str(w.message) for w in caught if w.category is AbstractionWarning) == [
        "proposition 'deadlock' is a reserved label in PRISM and Storm; exported as 'deadlock_label'",
        "proposition 'init' is a reserved label in PRISM and Storm; exported as 'init_label_'"]
    model = stormpy.build_model_from_explicit(paths["tra"], paths["lab"])
    assert list(model.initial_states) == [mdp.initial]
    assert list(model.labeling.get_states("init")) == [mdp.initial]
    for prop in mdp.propositions:
        states = sorted(model.labeling.get_states(names[prop]))
        assert states == np.flatnonzero(mdp.has_label(prop)).tolist(), prop
    assert mdp.has_label("init").any() and mdp.has_label("deadlock").any()
    # The PRISM dialect uses the same names: its header declares each once, after PRISM's own two.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AbstractionWarning)
        prism = mdp.to_prism_explicit(tmp_path / "p")
    header = re.findall(r'(\d+)="([^"]+)"', Path(prism["lab"]).read_text().splitlines()[0])
    assert [n for _, n in header] == ["init", "deadlock", *(names[p] for p in mdp.propositions)]


def test_exports_are_all_or_nothing(tmp_path, monkeypatch):
    import ltlplan.mdp.export as export

    mdp = _fig_like()
    first = mdp.to_prism_explicit(tmp_path / "m")
    before = {k: Path(p).read_text() for k, p in first.items()}
    other = grid_mdp(scenario([]), cell=0.5)
    real = export._write_lines
    calls = []

    def failing(path, header, lines):
        calls.append(path)
        if len(calls) == 3:            # the .sta, after .tra and .lab were written
            raise OSError("disk full")
        real(path, header, lines)

    monkeypatch.setattr(export, "_write_lines", failing)
    with pytest.raises(OSError, match="disk full"):
        other.to_prism_explicit(tmp_path / "m")
    with pytest.raises(OSError):
        calls.clear()
        other.to_prism_explicit(tmp_path / "new")
    monkeypatch.setattr(export, "_write_lines", real)
    # The earlier complete set is untouched, the new prefix has no file, and no temporary is left behind.
    assert {k: Path(p).read_text() for k, p in first.items()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.lab", "m.sta", "m.tra"]


def test_write_to_given_paths_and_the_header_counts_the_lines(tmp_path):
    import dataclasses

    from ltlplan.mdp.export import write_prism_explicit

    mdp = _fig_like()
    # An explicit zero in the matrix is no transition: not written, not counted.
    coo = mdp.transitions.tocoo()
    far = mdp.num_states - 1
    assert mdp.transitions[0, far] == 0
    P = sp.csr_matrix((np.r_[coo.data, 0.0], (np.r_[coo.row, 0], np.r_[coo.col, far])),
                      shape=mdp.transitions.shape)
    assert (P.data == 0).sum() == 1
    zero = dataclasses.replace(mdp, transitions=P)
    paths = {k: tmp_path / f"staged_{k}.txt" for k in ("tra", "lab", "sta")}
    write_prism_explicit(zero, paths)
    lines = paths["tra"].read_text().splitlines()
    states, choices, transitions = map(int, lines[0].split())
    assert transitions == len(lines) - 1 == mdp.transitions.nnz
    assert (states, choices) == (mdp.num_states, 4 * mdp.num_states)
    with pytest.raises(ValueError, match="keys"):
        write_prism_explicit(mdp, {"tra": tmp_path / "x"})


# ---------------------------------------------------------------------------------------------------------
# Maps ([spec §8]): a cell of whole pixels that does not divide the extent pads D to whole cells


def _map_scenario(tmp_path, pixels: np.ndarray, unknown: str, zone=None, initial=(0.5, 0.5)):
    """A MovingAI map (resolution 1) of the (H, W) bool array ``pixels`` (True: occupied), row 0 on top."""
    import yaml

    h, w = pixels.shape
    rows = ["".join("@" if v else "." for v in row) for row in pixels]
    (tmp_path / "m.map").write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n")
    doc = {"map": "m.map", "unknown": unknown, "initial": list(initial)}
    if zone is not None:
        doc["regions"] = [{"name": "G", "labels": ["goal1"], "box": zone}]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc))
    return load_scenario(path)


def _pixel_labels(pixels: np.ndarray, unknown: str, zone, k: tuple[int, int]) -> dict[tuple[int, int], str]:
    """Oracle from the pixels alone: pad the (Y, X) pixel array to whole cells with the unknown value."""
    h, w = pixels.shape
    nx, ny = -(-w // k[0]), -(-h // k[1])
    blocked = np.full((ny * k[1], nx * k[0]), unknown == "obstacle")      # [Y, X], Y from the bottom
    blocked[:h, :w] = pixels[::-1]
    in_zone = np.zeros_like(blocked)
    if zone is not None:
        (x0, x1), (y0, y1) = zone
        in_zone[y0:y1, x0:x1] = True
    out = {}
    for i in range(nx):
        for j in range(ny):
            block = np.s_[j * k[1]:(j + 1) * k[1], i * k[0]:(i + 1) * k[0]]
            out[i, j] = "obstacle" if blocked[block].any() else "goal1" if in_zone[block].all() else "free"
    return out


@pytest.mark.parametrize("unknown", ["obstacle", "free"])
@pytest.mark.parametrize("k", [(2, 2), (3, 2), (2, 4), (1, 3)])
def test_padded_map_cells_are_labelled_from_the_pixels(tmp_path, unknown, k):
    rng = np.random.default_rng(sum(k))
    pixels = rng.random((7, 9)) < 0.15
    pixels[-1, 0] = False                              # x0's pixel
    zone = [[4, 9], [3, 7]]                            # reaches D's right and top edges
    m = _map_scenario(tmp_path, pixels, unknown, zone)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AbstractionWarning)
        mdp = grid_mdp(m, cell=(float(k[0]), float(k[1])))
    expected = _pixel_labels(pixels, unknown, zone, k)
    assert mdp.shape == (-(-9 // k[0]), -(-7 // k[1]))
    grid = mdp.labels_grid()
    got = {(i, j): "/".join(grid[i][j]) for i in range(mdp.shape[0]) for j in range(mdp.shape[1])}
    assert got == expected


def test_padded_map_values_equal_storm(tmp_path):
    stormpy = pytest.importorskip("stormpy")
    pixels = np.zeros((11, 13), dtype=bool)
    pixels[2:9, 6] = True
    pixels[5, 6] = False                              # a gap in the wall
    m = _map_scenario(tmp_path, pixels, "obstacle", zone=[[10, 13], [8, 11]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AbstractionWarning)
        mdp = grid_mdp(m, cell=2.0)
    assert mdp.shape == (7, 6)
    assert mdp.has_label("obstacle").reshape(mdp.shape)[:, -1].all()      # the top row overhangs D
    target, avoid = mdp.has_label("goal1"), mdp.has_label("obstacle")
    assert target.any()
    ours = max_reachability(mdp.transitions, mdp.row_start, target, avoid=avoid)
    paths = mdp.to_storm_explicit(tmp_path / "storm")
    model = stormpy.build_model_from_explicit(paths["tra"], paths["lab"])
    env = stormpy.environments.sound()
    env.solver().min_max().precision = stormpy.Rational(1e-12)
    prop = stormpy.parse_properties('Pmax=? [ !"obstacle" U "goal1" ]')[0]
    res = stormpy.model_checking(model, prop, only_initial_states=False, environment=env)
    storm = np.array(res.get_value_vector())
    assert 0.1 < ours.values[mdp.initial] < 1.0
    np.testing.assert_allclose(storm, ours.values, atol=2 * ours.epsilon + 1e-9)


def test_map_cell_sizes_that_are_not_whole_pixels_are_refused(tmp_path):
    m = _map_scenario(tmp_path, np.zeros((3, 5), dtype=bool), "obstacle")
    with pytest.raises(InputError, match=r"not a whole number of map pixels.*multiple of 1") as info:
        grid_mdp(m, cell=1.5)
    assert info.value.source == "cell"
    assert grid_mdp(m, cell=(2.5, 1.5)).shape == (2, 2)      # divides the extent: §5 as before
    assert grid_mdp(m, cell=2.0).shape == (3, 2)


def test_depot_at_quarter_metre_cells():
    m = load_scenario("depot")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AbstractionWarning)
        mdp = grid_mdp(m, cell=0.25)
    assert mdp.shape == (121, 62)                              # 604 / 5 = 120.8, 307 / 5 = 61.4 pixels
    grid = mdp.has_label("obstacle").reshape(mdp.shape)
    assert grid[:, -1].all() and grid[-1, :].all()             # both overhanging strips are unknown space
    assert mdp.has_label("dock_a").any() and mdp.label_sets[mdp.label_index[mdp.initial]] == {"free"}


# ------------------------------------------------------------------------------ the obstacle label is data


def _scenario_docs():
    """(name, scenario mapping, folder its map paths are relative to) of every 2-D built-in and shipped
    experiment scenario."""
    from importlib import resources

    import yaml

    from ltlplan.experiments.suite import DATA
    from ltlplan.world.builtins import available

    folder = resources.files("ltlplan.world") / "data"
    docs = [(name, yaml.safe_load((folder / f"{name}.yaml").read_text(encoding="utf-8")), Path(str(folder)))
            for name in available()]
    docs += [(p.stem, yaml.safe_load(p.read_text(encoding="utf-8")), DATA)
             for p in sorted(DATA.glob("*.yaml"))]
    # A team scenario (fig1_team, [spec §11]) has no single robot to abstract: grid_mdp reads one RegionMap.
    return [d for d in docs if len(d[1].get("bounds", [[0, 1], [0, 1]])) == 2 and "team" not in d[1]]


def renamed_obstacles(doc, new="wall"):
    """The scenario with its obstacle label called ``new`` everywhere it is written."""
    import copy

    doc = copy.deepcopy(doc)
    for region in doc.get("regions", []):
        region["labels"] = [new if label == "obstacle" else label for label in region["labels"]]
    doc["obstacle_label"] = new
    return doc


@pytest.mark.parametrize("name, doc, base", _scenario_docs(), ids=lambda v: v if isinstance(v, str) else "")
def test_renaming_the_obstacle_label_changes_no_value_and_no_policy(name, doc, base):
    """Every built-in and shipped 2-D scenario: the MDP with the obstacle label renamed has the same cell
    labels (up to the name), the same values and the same policy, for reach-avoid and full LTL."""
    from ltlplan.mdp.policy import synthesize
    from ltlplan.world.scenario import region_map_from_dict

    cell = {"depot": 0.25, "tb3_sandbox": 0.2}.get(name, 0.05)
    goal = "dock_a" if name == "depot" else "goal1"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AbstractionWarning)    # a goal thinner than a cell, on both maps
        original = grid_mdp(region_map_from_dict(doc, name, base_dir=base), cell=cell)
        renamed = grid_mdp(region_map_from_dict(renamed_obstacles(doc), name, base_dir=base), cell=cell)
    assert "wall" in renamed.over_approximated and "obstacle" not in renamed.propositions
    back = [[sorted("obstacle" if lab == "wall" else lab for lab in cell_labels) for cell_labels in row]
            for row in renamed.labels_grid()]
    assert back == original.labels_grid()
    for formula in (f"!obstacle U {goal}", f"G !obstacle & G F {goal}"):
        a = synthesize(original, formula)
        b = synthesize(renamed, formula.replace("obstacle", "wall"))
        assert a.probability == b.probability
        assert np.array_equal(a.values, b.values, equal_nan=True) and np.array_equal(a.actions, b.actions)


def test_renamed_obstacle_label_on_a_map_is_over_approximated(tmp_path):
    """The user trial: on a map with ``obstacle_label: wall``, ``!wall U room_a`` must not beat
    ``!obstacle U room_a`` on the same map with the default label; cells touching the grown wall are
    ``wall``, exactly the cells that are ``obstacle`` by default."""
    from ltlplan.mdp.policy import synthesize
    from tests.world.test_maps import write_map, write_scenario

    pixels = np.full((20, 20), 254, dtype=np.uint8)
    pixels[5:15, 9:11] = 0                                  # a wall x in [0.9, 1.1], y in [0.5, 1.5]
    write_map(tmp_path, "m", pixels, resolution=0.1)
    doc = {"map": "m.yaml", "robot_radius": 0.05, "initial": [0.3, 1.0],
           "regions": [{"name": "A", "labels": ["room_a"], "box": [[1.5, 2.0], [0.75, 1.25]]}]}
    default = grid_mdp(load_scenario(write_scenario(tmp_path, doc, "a.yaml")), cell=0.25)
    wall = grid_mdp(load_scenario(write_scenario(tmp_path, {**doc, "obstacle_label": "wall"}, "b.yaml")),
                    cell=0.25)
    assert wall.over_approximated == ("wall",)
    assert np.array_equal(wall.has_label("wall"), default.has_label("obstacle"))
    assert wall.has_label("wall").sum() > 0 and not default.has_label("wall").any()
    p_default = synthesize(default, "!obstacle U room_a").probability
    assert synthesize(wall, "!wall U room_a").probability == p_default < 1.0


def test_polygon_on_grid_lines_against_reference():
    """A rectilinear polygon with a hole, every edge on a grid line (the labelling then reads cell
    centres instead of intersecting): the labels of the exact overlap rule, and at a cell size whose
    lines the edges do not follow, too."""
    regions = [{"name": "R", "labels": ["obstacle"],
                "polygon": [[0.1, 0.1], [0.6, 0.1], [0.6, 0.3], [0.3, 0.3], [0.3, 0.8], [0.1, 0.8]],
                "holes": [[[0.15, 0.4], [0.25, 0.4], [0.25, 0.6], [0.15, 0.6]]]},
               {"name": "G", "labels": ["goal1"],
                "polygon": [[0.7, 0.7], [0.9, 0.7], [0.9, 0.9], [0.7, 0.9]]}]
    region_map = scenario(regions)
    for cell in (0.05, 0.1, 0.04):
        mdp = grid_mdp(region_map, cell=cell)
        ref = reference_labels(region_map, mdp.shape, mdp.cell_size)
        got = mdp.labels_grid()
        assert all(set(got[i][j]) == ref[i, j] for (i, j) in ref)


def test_centres_inside_by_parity_equals_point_in_polygon():
    """The even-odd count of a rectilinear polygon's vertical edges gives, for every cell centre of a
    window, what a point-in-polygon test gives: holes, several parts, diagonal touches, windows that cut
    the polygon, a shifted and scaled grid."""
    from ltlplan.mdp.grid import _centres_inside
    from ltlplan.world.maps import cells_polygon

    rng = np.random.default_rng(11)
    for _ in range(60):
        h, w = (int(v) for v in rng.integers(1, 25, size=2))
        mask = rng.random((h, w)) < rng.random()
        if not mask.any():
            continue
        unit = cells_polygon(mask)
        i0, j0 = int(rng.integers(0, w)), int(rng.integers(0, h))
        i1, j1 = int(rng.integers(i0 + 1, w + 3)), int(rng.integers(j0 + 1, h + 3))
        ci, cj = np.arange(i0, i1), np.arange(j0, j1)
        ref = shapely.contains_xy(unit, np.repeat(ci + 0.5, cj.size), np.tile(cj + 0.5, ci.size))
        origin, cell = (float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2))), (0.05, 0.2)
        scale, shift = np.array(cell), np.array(origin)
        shifted = shapely.transform(unit, lambda xy, scale=scale, shift=shift: xy * scale + shift)
        for geom, o, c in ((unit, (0.0, 0.0), (1.0, 1.0)), (shifted, origin, cell)):
            got = _centres_inside(geom, o, c, (i0, i1), (j0, j1))
            assert got.shape == (ci.size, cj.size)
            assert np.array_equal(got.ravel(), ref)
