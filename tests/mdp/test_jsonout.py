"""The ``mdp --json`` grid arrays written row by row (:mod:`ltlplan.mdp.jsonout`): the same document as
``Policy.to_json_dict``, every number read back as the same double."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ltlplan.cli import main
from ltlplan.cli.outputs import json_text
from ltlplan.mdp.grid import grid_mdp_from_labels
from ltlplan.mdp.jsonout import GridRows
from ltlplan.mdp.policy import synthesize

SETS = [frozenset({"free"}), frozenset({"obstacle"}), frozenset({"goal1"})]


def _doubles(rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform, log-uniform down to 1e-14, near 1, and the edges of what the kernel claims."""
    special = [0.0, 1.0, np.nan, np.inf, -np.inf, 1e-11, np.nextafter(1e-11, 1.0), np.nextafter(1e-11, 0.0),
               0.5, 0.1, 0.512, 1 - 2**-53, 1 - 2**-52, 1 - 1e-16, 0.1 + 0.2, 1e-5, 5e-324, 2 / 3, 1e-300,
               np.nextafter(0.1, 1.0), 0.09999999999999999, 0.01, 0.001, 1e-10]
    return np.concatenate([rng.random(n), 10 ** rng.uniform(-14, 0, n), 1 - 10 ** rng.uniform(-17, -1, n),
                           np.array(special)])


@pytest.mark.parametrize("cols", [1, 7, 300])
def test_numbers_read_back_as_the_same_doubles(cols):
    rng = np.random.default_rng(cols)
    v = _doubles(rng, 20_000)
    v = np.concatenate([v, rng.random(-v.size % cols)]).reshape(-1, cols)
    rng.shuffle(v.reshape(-1))
    back = json.loads(json_text({"values": GridRows(numbers=v)}))["values"]
    assert len(back) == v.shape[0] and all(len(row) == cols for row in back)
    flat = [x for row in back for x in row]
    finite = np.isfinite(v.ravel())
    assert all(x is None for x, f in zip(flat, finite, strict=True) if not f)
    got = np.array([x for x, f in zip(flat, finite, strict=True) if f])
    assert got.tobytes() == v.ravel()[finite].tobytes()


def test_index_grids_and_empty_grids():
    index = np.array([[0, 1, 2], [2, 2, 0]])
    grid = GridRows(index=index, items=[["free"], None, "up"])
    assert json.loads(json_text({"a": grid}))["a"] == grid.tolist() == [[["free"], None, "up"],
                                                                        ["up", "up", ["free"]]]
    assert json.loads(json_text({"a": GridRows(numbers=np.zeros((0, 3)))}))["a"] == []


def test_policy_json_document_equals_to_json_dict():
    rng = np.random.default_rng(5)
    labels = (rng.random((23, 17)) < 0.2).astype(np.int64)
    labels[-3:, -3:] = 2
    labels[0, 0] = 0
    mdp = grid_mdp_from_labels(labels, SETS, (0, 0))
    for formula in ("!obstacle U goal1", "G !obstacle & G F goal1"):
        policy = synthesize(mdp, formula)
        text = json_text({**policy.json_document(), "warnings": []})
        assert json.loads(text) == {**policy.to_json_dict(), "warnings": []}
        assert list(json.loads(text)) == [*policy.to_json_dict(), "warnings"]   # same keys, same order


def test_mdp_command_writes_the_document_of_the_library(tmp_path):
    out = tmp_path / "policy.json"
    assert main(["mdp", "fig3", "--formula", "!obstacle U goal1", "--cell", "0.05", "--json", str(out)]) == 0
    from ltlplan import scenarios
    from ltlplan.mdp.grid import grid_mdp

    policy = synthesize(grid_mdp(scenarios.fig3(), cell=0.05), "!obstacle U goal1")
    data = json.loads(out.read_text())
    assert data.pop("warnings") == []
    assert data == policy.to_json_dict()
    values = np.array(data["values"], dtype=float)
    assert values.tobytes() == policy.values_grid().tobytes()
