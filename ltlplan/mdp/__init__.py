"""Planning under uncertainty [PPFM §5]: grid MDPs, sound reachability, full LTL and policies.

* :mod:`~ltlplan.mdp.grid` — :class:`GridMDP`: cells, labels, slip noise, PRISM/Storm export;
* :mod:`~ltlplan.mdp.reachability` — Prob0/Prob1, end components, certified maximum reachability, LP;
* :mod:`~ltlplan.mdp.product` — full LTL: product with a deterministic parity automaton, accepting end
  components, finite-memory policies;
* :mod:`~ltlplan.mdp.policy` — :class:`Policy`, :func:`synthesize`, simulation.
"""

from ltlplan._lazy import lazy_exports

__getattr__, __dir__ = lazy_exports(__name__, {
    "GridMDP": "ltlplan.mdp.grid",
    "grid_mdp": "ltlplan.mdp.grid",
    "Policy": "ltlplan.mdp.policy",
    "synthesize": "ltlplan.mdp.policy",
    "max_reachability": "ltlplan.mdp.reachability",
})
