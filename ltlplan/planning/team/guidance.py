"""The guided sampler for a team: each robot's roadmap guided by what the team's formula asks of it.

A team's robots each have a roadmap ([spec §11]); the guided sampler of one robot
(:func:`~ltlplan.planning.guided.guided.guided_roadmap`, [PPFM §4.1.1]) needs a formula over that robot's
own labels. :func:`guidance_formula` derives one from the team's formula φ, conjunct by conjunct:

- robot r's own propositions ``r.l`` become ``l``;
- another robot's proposition that occurs only positively (in negation normal form) becomes true, one
  that occurs only negatively false: the conjunct only gets weaker, so what is left is *implied* by φ on
  r's own word (``G F (r1.meet & r2.meet)`` asks r1 for ``G F meet``; the mutual exclusion
  ``G !(r1.c & r2.c)`` asks it for nothing);
- a plain label (some robot) that occurs only negatively becomes r's own (``G !obstacle``: no robot is
  in an obstacle, so r is not: implied too); one that occurs only positively also becomes r's own
  (``G F dock``: some robot docks, and any robot may be the one: r's roadmap is guided there as well, so
  that whichever robot the plan gives the task has samples for it);
- a conjunct in which a proposition occurs with both signs is left out.

Why the plan stays what it was: guidance only moves samples. The guided sampler keeps a uniform share of
every batch ([PPFM §4.3]; ``docs/guided_sampling.md``), the roadmap's vertices and edges follow [spec §3]
whatever the samples, and the team is planned on the roadmaps as with the uniform sampler (the exact
mode's certified lasso over the joint product of these roadmaps, or the scalable mode), then verified. A
robot whose guidance asks nothing (or nothing that any word over its labels satisfies, as a task given to
every robot can be) is sampled uniformly.
"""

from __future__ import annotations

from ltlplan.automata import conjuncts, formula_propositions, polarity, substitute
from ltlplan.planning.planner import why_no_trajectory
from ltlplan.world.team import Team


def guidance_formula(formula: str, team: Team, index: int) -> str | None:
    """The formula that guides robot ``index``'s roadmap (module docstring), over its own labels; None
    when it asks nothing.

    Examples
    --------
    >>> from ltlplan.world.team import load_team
    >>> team = load_team("fig1_team")
    >>> guidance_formula("G !obstacle & G F r1.goal1 & G F (r1.goal2 & r2.goal2) & G !(r1.goal3 & r2.goal3)",
    ...                  team, 0)
    '(G!obstacle) & (GFgoal1) & (GFgoal2)'
    >>> guidance_formula("G F r1.goal1 & F goal3", team, 1)
    '(Fgoal3)'
    >>> guidance_formula("G F r1.goal1", team, 1) is None
    True
    """
    names = list(team.names)
    own = names[index] + "."
    parts = []
    for c in conjuncts(formula):
        signs = polarity(c)
        if any(len(s) > 1 for s in signs.values()):
            continue
        replacement = {}
        for p, s in signs.items():
            if p.startswith(own):
                replacement[p] = p[len(own):]
            elif "." in p and p.split(".", 1)[0] in names:
                replacement[p] = "1" if True in s else "0"
        guided = substitute(c, replacement)
        if formula_propositions(guided):
            parts.append(guided)
    if not parts:
        return None
    text = " & ".join(f"({p})" for p in parts)
    if why_no_trajectory(team.robots[index].region_map, text) is not None:
        return None  # a task given to every robot that this one cannot do: nothing to guide towards
    return text
