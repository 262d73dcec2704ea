"""Where the PRM samples go: uniform and automaton-guided sampling of D ([PPFM §4.1.1, §4.3]).

The report's PRM draws i.i.d. uniform samples over D ([PPFM §4.1.1]); ``sampler="guided"`` draws each batch
from a mixture that spends most samples where the *specification* still needs them. The subpackage is cut
along the three things the guided sampler reads:

* :mod:`~ltlplan.roadmap.sampling.geometry` — :class:`RegionGeometry`: the regions of a map cut into
  pieces that can be sampled exactly (interiors, boundaries, narrow gaps); numpy and shapely only;
* :mod:`~ltlplan.roadmap.sampling.lead` — what the automaton wants: :class:`AutomatonGuide` (which
  regions move which automaton state closer to an accepting cycle) and :class:`LatticeLead` (the cheapest
  accepting lasso of a coarse lattice abstraction × B, the *lead* of Bhatia, Kavraki and Vardi 2010);
* :mod:`~ltlplan.roadmap.sampling.reach` — the cheap read of T × B between batches: reachability and
  whether a lasso exists, from scratch (:func:`product_reachability`) or updated batch by batch
  (:class:`IncrementalReach`);
* :mod:`~ltlplan.roadmap.sampling.guided` — :class:`GuidedSampler` (the mixture, adapted batch by batch),
  :func:`guided_roadmap` and :func:`batch_schedule`.

The anytime planner that grows a roadmap until a plan exists calls the planner, so it lives with it
(:mod:`ltlplan.planning.anytime`): planning imports roadmap, never the reverse. The one exception is
:mod:`ltlplan.planning.product`, which imports nothing of the roadmap (numpy, scipy and its own compiled
loops): the lattice lead and the from-scratch product read use its
:func:`~ltlplan.planning.product.product_arrays`, the package's product construction.
The incremental read (:class:`IncrementalReach`) is that construction restricted to the reached states
and done in pieces as batches arrive, which a from-scratch builder cannot do.

Why completeness is kept: probabilistic completeness ([PPFM §4.3]) needs only that the samples' support is
all of D and that the uniform samples grow without bound. Every guided batch keeps a fixed uniform share
(at least one sample per batch), and every other component only *adds* samples, so for any ε-ball B ⊂ D
the chance that no sample ever lands in B is at most that of the uniform samples alone, which tends to 0.
``docs/guided_sampling.md`` gives the argument in full.

This ``__init__`` holds the one registry of sampler names and its check, so that the roadmap builder and
the planner can validate ``sampler=`` without loading OMPL or Spot; the other names load on first use.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ltlplan._lazy import lazy_exports
from ltlplan.errors import InputError

SAMPLERS: tuple[str, ...] = ("uniform", "guided")
"""Names accepted by ``sampler=`` throughout ltlplan: ``"uniform"`` (i.i.d. uniform over D, OMPL's RNG) and
``"guided"`` (:class:`~ltlplan.roadmap.sampling.guided.GuidedSampler`, which needs the formula)."""


def check_sampler(sampler: Any, *, allow_callable: bool = False) -> str | Callable:
    """Return ``sampler`` if it names a built-in sampler (or, with ``allow_callable``, is a callable).

    Parameters
    ----------
    sampler
        A name from :data:`SAMPLERS`, or a batch sampler ``sampler(rng, count)`` where callables are allowed.
    allow_callable
        Accept callables (the roadmap builder does; the anytime planner does not).

    Raises
    ------
    InputError
        An unknown name (the message lists the known ones) or anything else; ``source="sampler"``.

    Examples
    --------
    >>> check_sampler("guided")
    'guided'
    >>> check_sampler("Guided")
    Traceback (most recent call last):
    ...
    ltlplan.errors.InputError: sampler: unknown sampler 'Guided'; known: uniform, guided
    """
    if isinstance(sampler, str):
        if sampler not in SAMPLERS:
            raise InputError(f"unknown sampler {sampler!r}; known: {', '.join(SAMPLERS)}", source="sampler")
        return sampler
    if allow_callable and callable(sampler):
        return sampler
    what = "a sampler name or a callable" if allow_callable else f"one of {', '.join(SAMPLERS)}"
    raise InputError(f"must be {what}, got {sampler!r}", source="sampler")


__getattr__, __dir__ = lazy_exports(__name__, {
    "RegionGeometry": "ltlplan.roadmap.sampling.geometry",
    "AutomatonGuide": "ltlplan.roadmap.sampling.lead",
    "LatticeLead": "ltlplan.roadmap.sampling.lead",
    "COMPONENTS": "ltlplan.roadmap.sampling.guided",
    "GuidanceShares": "ltlplan.roadmap.sampling.guided",
    "GuidedSampler": "ltlplan.roadmap.sampling.guided",
    "ProductReach": "ltlplan.roadmap.sampling.reach",
    "IncrementalReach": "ltlplan.roadmap.sampling.reach",
    "product_reachability": "ltlplan.roadmap.sampling.reach",
    "guided_roadmap": "ltlplan.roadmap.sampling.guided",
    "batch_schedule": "ltlplan.roadmap.sampling.guided",
})
