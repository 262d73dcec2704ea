"""Tests of the samples-versus-success benchmark (benchmarks/samples_vs_success.py)."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ltlplan.automata import formula_propositions
from ltlplan.world.scenario import load_scenario

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "samples_vs_success.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("samples_vs_success", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["samples_vs_success"] = module  # dask pickles run_task by reference to this module
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop("samples_vs_success", None)


def test_every_benchmark_scenario_loads_and_fits_the_brief(bench):
    assert set(bench.SCENARIOS) == {"fig1", "narrow_passage", "small_goals", "many_goals", "boxes3d", "maze"}
    for name, entry in bench.SCENARIOS.items():
        region_map = load_scenario(entry.path())
        assert set(formula_propositions(entry.formula)) <= set(region_map.propositions), name
        assert entry.radius > 0
    small = load_scenario(bench.SCENARIOS["small_goals"].path())
    goals = [r for r in small.regions if "obstacle" not in r.labels]
    assert all(r.geometry.area <= 0.01 for r in goals)
    many = load_scenario(bench.SCENARIOS["many_goals"].path())
    assert len({lab for r in many.regions for lab in r.labels if lab.startswith("goal")}) >= 6
    assert load_scenario(bench.SCENARIOS["boxes3d"].path()).dim == 3


def test_wilson_interval_known_values(bench):
    # Reference values of the Wilson score interval at 95 % (z = 1.96).
    low, high = bench.wilson_interval(5, 10)
    assert low == pytest.approx(0.2366, abs=1e-4) and high == pytest.approx(0.7634, abs=1e-4)
    low, high = bench.wilson_interval(0, 10)
    assert low == 0.0 and high == pytest.approx(0.2775, abs=1e-4)
    low, high = bench.wilson_interval(100, 100)
    assert low == pytest.approx(0.9630, abs=1e-4) and high == 1.0
    assert bench.wilson_interval(0, 0) == (0.0, 1.0)


@given(st.integers(1, 500), st.data())
@settings(max_examples=30, deadline=None)
def test_wilson_interval_contains_the_rate(bench, n, data):
    k = data.draw(st.integers(0, n))
    low, high = bench.wilson_interval(k, n)
    assert 0 <= low <= k / n <= high <= 1


def _summary_row(scenario, sampler, m, rate):
    return {"scenario": scenario, "sampler": sampler, "m": m, "rate": rate}


def test_m_at_rate_and_table(bench):
    summary = [
        _summary_row("a", "uniform", 100, 0.2), _summary_row("a", "uniform", 200, 0.5),
        _summary_row("a", "uniform", 400, 0.95),
        _summary_row("a", "guided", 100, 0.9), _summary_row("a", "guided", 200, 1.0),
        _summary_row("b", "uniform", 100, 0.1), _summary_row("b", "guided", 100, 0.95),
    ]
    uniform = bench.m_at_rate(summary, "a", "uniform")
    assert uniform["m"] == 400
    # Log-linear between (200, 0.5) and (400, 0.95): 0.9 is 8/9 of the way.
    assert uniform["m_interpolated"] == pytest.approx(200 * 2 ** (8 / 9))
    assert bench.m_at_rate(summary, "a", "guided") == {"m": 100, "m_interpolated": 100.0}
    assert bench.m_at_rate(summary, "b", "uniform") == {"m": None, "m_interpolated": None}
    table = bench.m90_table(summary, ["a", "b"])
    assert table[0]["ratio"] == pytest.approx(2 * 2 ** (8 / 9)) and table[0]["ratio_grid"] == 4
    assert table[1]["ratio"] is None
    text = bench.markdown_table(table, [100, 200, 400])
    assert "| a | 400 (370) | 100 (100) | 3.70 (grid 4.00) |" in text
    assert "| b | > 400 | 100 (100) | > 4.0 |" in text


def test_summarize_counts_and_medians(bench):
    rows = [
        {"scenario": "a", "sampler": "guided", "m": 10, "seed": s, "found": s % 2 == 0,
         "cost": float(s) if s % 2 == 0 else None, "seconds": float(s),
         "verified": True if s % 2 == 0 else None}
        for s in range(5)
    ]
    (row,) = bench.summarize(rows)
    assert (row["runs"], row["successes"], row["rate"]) == (5, 3, 0.6)
    assert row["median_cost"] == 2.0 and row["median_seconds"] == 2.0
    assert (row["wilson_low"], row["wilson_high"]) == bench.wilson_interval(3, 5)


def _tiny_sweep(bench, **kwargs):
    return bench.sweep(["fig1"], [40, 120], [0, 1], progress=False, **kwargs)


def test_sweep_on_a_dask_local_cluster_writes_csv_and_json(bench, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        rows = _tiny_sweep(bench, client=client)
    assert len(rows) == 2 * 2 * 2  # samplers × m × seeds
    serial = _tiny_sweep(bench, workers=1)
    key = lambda r: (r["sampler"], r["m"], r["seed"])  # noqa: E731
    # Same seeds, same plans, whoever runs them.
    assert [(key(r), r["found"], r["cost"]) for r in sorted(rows, key=key)] == \
        [(key(r), r["found"], r["cost"]) for r in sorted(serial, key=key)]
    assert all(r["verified"] for r in rows if r["found"])

    out = tmp_path / "sweep"
    document = bench.write_outputs(rows, out, ["fig1"], [40, 120], {"seeds": 2})
    assert {p.name for p in out.iterdir()} == {"runs.csv", "summary.csv", "summary.json", "m90.md",
                                              "samples_vs_success.png"}
    with open(out / "runs.csv") as fh:
        runs = list(csv.DictReader(fh))
    assert len(runs) == 8 and {r["sampler"] for r in runs} == {"uniform", "guided"}
    data = json.loads((out / "summary.json").read_text())
    assert data == json.loads(json.dumps(document))
    assert len(data["summary"]) == 4 and data["config"] == {"seeds": 2}
    for entry in data["summary"]:
        assert 0 <= entry["wilson_low"] <= entry["rate"] <= entry["wilson_high"] <= 1
        assert entry["runs"] == 2
    assert data["m90"][0]["scenario"] == "fig1"
    assert (out / "m90.md").read_text().startswith("| scenario |")


def test_stop_after_full_skips_larger_m(bench):
    rows = bench.sweep(["fig1"], [150, 400, 800], [0, 1], samplers=["uniform"], workers=1, progress=False,
                       stop_after_full=1)
    # fig1 with r = 0.2 succeeds on both seeds at m = 150, so the larger m are not run.
    assert sorted({r["m"] for r in rows}) == [150]
    assert all(r["found"] for r in rows)


def test_command_line_runs_a_tiny_sweep(bench, tmp_path, capsys):
    code = bench.main(["--scenarios", "narrow_passage", "--m", "60", "--seeds", "1", "--workers", "1",
                       "--out", str(tmp_path), "--no-progress", "--no-plot"])
    assert code == 0
    assert "| narrow_passage |" in capsys.readouterr().out
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data["config"]["grid"] == [60] and data["config"]["seeds"] == 1
    assert math.isfinite(data["config"]["wall_seconds"])
    assert not (tmp_path / "samples_vs_success.png").exists()
