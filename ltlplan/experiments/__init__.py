"""Experiments over many seeds: how many samples a plan needs, with each sampler ([PPFM §4.1.1, §4.3]).

* :mod:`~ltlplan.experiments.suite` — the benchmark scenarios (files shipped with the package) with the
  formula and radius each is run with;
* :mod:`~ltlplan.experiments.sweep` — the samples-versus-success sweep: scenario × sampler × m × seed,
  success rates with Wilson intervals, the smallest m (and the seconds) for 90 % success, CSV/JSON/figure
  outputs; in this process, a local process pool, or a Dask cluster (``scheduler=``).

The command ``ltlplan sweep`` and the script ``benchmarks/samples_vs_success.py`` are thin layers over
:func:`~ltlplan.experiments.sweep.sweep`. Names are loaded on first use: importing this package loads
neither OMPL nor Spot.
"""

from ltlplan._lazy import lazy_exports

DEFAULT_GRID = (25, 50, 100, 200, 400, 800, 1600, 3200, 6400)
"""The default grid of sample counts m (log-spaced)."""

__getattr__, __dir__ = lazy_exports(__name__, {
    "BenchmarkScenario": "ltlplan.experiments.suite",
    "SCENARIOS": "ltlplan.experiments.suite",
    "SweepCase": "ltlplan.experiments.sweep",
    "sweep": "ltlplan.experiments.sweep",
    "summarize": "ltlplan.experiments.sweep",
    "m90_table": "ltlplan.experiments.sweep",
    "write_outputs": "ltlplan.experiments.sweep",
})
