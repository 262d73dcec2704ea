"""Planning on a roadmap [PPFM §4.3]: the product T × B, the cheapest accepting lasso and the plan.

* :mod:`~ltlplan.planning.product` — the product graph and the certified branch-and-bound lasso search;
* :mod:`~ltlplan.planning.plan` — :class:`Plan`: the result, its independent ``verify()``, JSON, plot;
* :mod:`~ltlplan.planning.planner` — :func:`plan`, the verb that runs the whole flow.
"""

from ltlplan._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "Plan": "ltlplan.planning.plan",
    "plan": "ltlplan.planning.planner",
    "ProductGraph": "ltlplan.planning.product",
    "cheapest_lasso": "ltlplan.planning.product",
})
