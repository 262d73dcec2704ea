"""The roadmap abstraction [PPFM §4.1–§4.2]: samples, the PRM roadmap and its transition system.

* :mod:`~ltlplan.roadmap.prm` — OMPL's PRM grown under the simple-edge rule; the only OMPL import;
* :mod:`~ltlplan.roadmap.transys` — :class:`TransitionSystem` (the roadmap as T = (X, x0, Δ, AP, J)),
  its NuSMV and JSON forms;
* :mod:`~ltlplan.roadmap.guided` — automaton-guided sampling.

Names are loaded on first use: importing this package does not load OMPL.
"""

from ltlplan._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "RoadmapBuilder": "ltlplan.roadmap.prm",
    "build_roadmap": "ltlplan.roadmap.prm",
    "TransitionSystem": "ltlplan.roadmap.transys",
    "GuidedSampler": "ltlplan.roadmap.guided",
    "guided_roadmap": "ltlplan.roadmap.guided",
})
