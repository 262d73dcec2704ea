"""The roadmap abstraction [PPFM §4.1–§4.2]: samples, the PRM roadmap and its transition system.

* :mod:`~ltlplan.roadmap.prm` — OMPL's PRM grown under the simple-edge rule; the only OMPL import;
* :mod:`~ltlplan.roadmap.transys` — :class:`TransitionSystem` (the roadmap as T = (X, x0, Δ, AP, J)),
  its NuSMV and JSON forms;
* :mod:`~ltlplan.roadmap.sampling` — uniform and automaton-guided sampling (the one ``SAMPLERS`` registry).

Names are loaded on first use: importing this package does not load OMPL.
"""

from ltlplan._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "RoadmapBuilder": "ltlplan.roadmap.prm",
    "build_roadmap": "ltlplan.roadmap.prm",
    "BatchSampler": "ltlplan.roadmap.prm",  # with Sampler: the names of ltlplan 0.1's ltlplan.roadmap
    "Sampler": "ltlplan.roadmap.prm",
    "TransitionSystem": "ltlplan.roadmap.transys",
    "SAMPLERS": "ltlplan.roadmap.sampling",
    "GuidedSampler": "ltlplan.roadmap.sampling.guided",
    "guided_roadmap": "ltlplan.roadmap.sampling.guided",
})
