"""The world: what the robot plans in, before any abstraction.

* :mod:`~ltlplan.world.regions` — :class:`RegionMap`: the box D, labelled regions, ``label(x)`` and the
  simple-edge rule [PPFM §4.1.3] (docs/specification.md §1–§2);
* :mod:`~ltlplan.world.scenario` — reading and validating scenario files (YAML/JSON);
* :mod:`~ltlplan.world.builtins` — the built-in scenarios (``fig1``, ``fig3``, benchmark maps).

Everything downstream (roadmaps, grid MDPs, plots) reads a :class:`RegionMap` and nothing else of this
package, so new sources of geometry only have to produce one.
"""

from ltlplan._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "Region": "ltlplan.world.regions",
    "RegionMap": "ltlplan.world.regions",
    "load_scenario": "ltlplan.world.scenario",
    "builtins": "ltlplan.world.builtins:",
})
