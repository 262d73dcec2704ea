"""The benchmark scenarios of the samples-versus-success sweep, with their formulas and radii.

A scenario file holds no formula ([spec §1]), so the sweep's scenarios are kept here as a table: the
scenario (a file shipped with the package under ``ltlplan/experiments/data/``, or a built-in name), the
formula it is run with and the connection radius r. Each stresses one thing uniform sampling finds hard
([PPFM §4.1.1, §4.3]): a gap narrower than r, goals of under 1 % of D, six goals in order, three dimensions,
a maze.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ltlplan.errors import InputError

DATA = Path(__file__).resolve().parent / "data"


@dataclass(frozen=True)
class BenchmarkScenario:
    """A benchmark: a scenario (file under ``data/`` or built-in name), its formula and radius.

    Examples
    --------
    >>> s = SCENARIOS["narrow_passage"]
    >>> s.formula, s.radius, s.path().endswith("narrow_passage.yaml")
    ('G !obstacle & G F goal1 & G F home', 0.12, True)
    """

    name: str
    source: str
    formula: str
    radius: float
    note: str = ""

    def path(self) -> str:
        """The scenario as :func:`~ltlplan.world.scenario.load_scenario` takes it (a path or a built-in)."""
        candidate = DATA / self.source
        return str(candidate) if candidate.suffix in (".yaml", ".yml", ".json") else self.source


SCENARIOS: dict[str, BenchmarkScenario] = {
    s.name: s
    for s in (
        BenchmarkScenario("fig1", "fig1", "G(!obstacle & F goal1 & F goal2 & F goal3)", 0.2,
                          "the report's Fig. 1 example (built-in), [PPFM §4.4]"),
        BenchmarkScenario("narrow_passage", "narrow_passage.yaml", "G !obstacle & G F goal1 & G F home", 0.12,
                          "a 0.03 gap through a wall 0.1 thick"),
        BenchmarkScenario("small_goals", "small_goals.yaml",
                          "G !obstacle & G F goal1 & G F goal2 & G F goal3", 0.15,
                          "three goals of 0.64 % of D each"),
        BenchmarkScenario("many_goals", "many_goals.yaml",
                          "G !obstacle & F(goal1 & F(goal2 & F(goal3 & F(goal4 & F(goal5 & F goal6)))))",
                          0.15, "six goals of 1 % of D, visited in order"),
        BenchmarkScenario("boxes3d", "boxes3d.yaml", "G !obstacle & G F goal1 & G F goal2", 0.25,
                          "3-D: pillars and a slab, two goals of 0.34 % of D"),
        BenchmarkScenario("maze", "maze.yaml", "G !obstacle & F goal1", 0.1,
                          "a serpentine maze, goal at the far end"),
    )
}
"""The benchmark table, by name."""


def benchmark_scenario(name: str) -> BenchmarkScenario:
    """Return the benchmark called ``name``, or raise InputError listing the known ones.

    Examples
    --------
    >>> benchmark_scenario("maze").radius
    0.1
    """
    try:
        return SCENARIOS[name]
    except KeyError:
        raise InputError(f"unknown benchmark {name!r}; known: {', '.join(SCENARIOS)}",
                         source="scenarios") from None
