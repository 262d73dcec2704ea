"""Sound maximum reachability for MDPs given as CSR rows and row groups ([PPFM §5.2]; [spec §6]).

The MDP is plain data (``P``, ``row_start``, ``target``, ``avoid``; the layout is described in
:mod:`ltlplan.mdp.qualitative`). :func:`max_reachability` computes ``Pmax[!avoid U target]`` for every
state with an error bound that is *known*, not hoped ([spec §6]), and a policy attaining it: inside Q^yes
one that reaches the target with probability 1, elsewhere one that is proper (it leaves the maybe-states
almost surely).

Soundness of ``method="vi"`` (the default), in short (docs/mdp.md has the long form):

1. Q^no and Q^yes come from graph fixpoints (exact), and the maximal end components (MECs) of the
   maybe-states are collapsed into a quotient in which every policy leaves the maybe-states almost surely
   (:mod:`ltlplan.mdp.qualitative` argues both). So each policy's linear system ``(I - A_σ) x = b_σ`` is
   nonsingular and policy iteration with exact solves of these systems converges to the unique Bellman
   fixpoint.
2. **Lower bound**: the optimal quotient policy is lifted to the original MDP (inside a MEC: walk to the
   member that takes the exit choice), its chain is solved, and ``l = x - η w`` (``w`` the expected number of
   steps in the maybe-states) is checked to satisfy ``l <= B_σ(l)``; since the lifted chain is checked to be
   proper, ``l <= v^σ <= Pmax``.
3. **Upper bound**: ``u = min(1, x + δ W)`` with ``W`` an upper bound on the expected steps under the choices
   that are (nearly) optimal, constant on each MEC, is checked to satisfy ``B(u) <= u`` at every choice of
   every maybe-state of the *original* MDP; by Knaster–Tarski the least fixpoint ``Pmax`` is below every such
   ``u``.
4. If ``(u - l) / 2`` exceeds ``epsilon`` anywhere, both are refined by Bellman sweeps on the quotient (each
   sweep keeps them sound) until it does not. Where floating point cannot get there (an ``epsilon`` near
   the rounding of the values), ``ReachabilityResult.epsilon`` is the larger bound actually certified;
   it is never smaller than what the checks above established.

Two numerical loops are compiled with numba in :mod:`ltlplan.mdp._solve_kernels`, which argues them: the
Bellman products with the best choice per state, and the solve of a policy's chain one strongly connected
component at a time (:func:`_solve_chain`; scipy numbers the components, SuperLU factorizes a component
too large for dense elimination, alone). Policy iteration starts from the policy that follows the layers
of a backward search toward the target (:func:`_policy_iteration`): any first policy gives the same
fixpoint, so this changes only how many improvements it takes.

The module is about 580 lines because the solve and its two certificates are one argument:
the bounds are sound only for the policy the solve chose and the chain solver it used, and both
certificates read the same quotient, so they stay together; the qualitative part before them is a module
of its own.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as sla

from ltlplan.errors import InputError
from ltlplan.mdp import qualitative
from ltlplan.mdp.qualitative import Quotient, Structure, SubMDP
from ltlplan.world.inputs import real_parameter

_MARGIN = 1e-13        # slack demanded of every checked inequality: far above the rounding of a short sum
_IMPROVE_TOL = 1e-13   # policy iteration switches a choice only for a gain above this

#: Peak bytes per transition of building a grid MDP and solving it (CSR matrix, labels, this solver's index
#: structures, sub-MDP, quotient and the policy solves), measured as the peak resident memory of
#: ``grid_mdp_from_labels`` + ``synthesize`` on random 15 %-obstacle maps: 154 B at 200 x 200, 100 B at
#: 500 x 500 (the fixed overheads amortize). The size checks of [spec §10] use this, with headroom.
BYTES_PER_TRANSITION = 160


@dataclass
class ReachabilityResult:
    """Sound bounds on the maximum reachability probability and a policy attaining it ([PPFM §5.2]).

    Attributes
    ----------
    lower, upper
        (S,) float: ``lower <= Pmax <= upper`` at every state, and ``upper - lower <= 2 * epsilon``.
        Both are exactly 1 on ``prob1`` and exactly 0 on ``prob0``.
    prob0, prob1
        (S,) bool: Q^no (max probability 0) and Q^yes (max probability 1), from graph fixpoints.
    choice
        (S,) int: the chosen row *offset* within the state's row group (row ``row_start[s] + choice[s]``),
        ``-1`` where no choice matters (``prob0``, target and avoid states).
    epsilon
        The bound actually guaranteed on ``|Pmax - values|``: at most the one asked for unless floating point
        (or ``max_sweeps``) stopped the refinement short, and then the larger bound achieved, never less.
    iterations
        Number of policy-iteration steps (``"vi"``) or Bellman sweeps (``"interval"``) made.
    seconds
        Wall-clock seconds per stage (``"structure"``, ``"prob0"``, ``"prob1"`` (with the almost-sure
        choices inside Q^yes), ``"mec"``, ``"solve"``, ``"certify"``, ``"total"``).
    method
        ``"vi"``, ``"lp"`` or ``"interval"``.
    policy_lower
        (S,) float: a checked lower bound on the probability that the policy ``choice`` itself reaches the
        target (1 on ``prob1``, whose policy provably reaches it; 0 on ``prob0``). It equals ``lower`` when
        the bounds come from the policy's own chain; after extra sweeps it may lag behind where floating
        point cannot certify the chosen policy (probabilities far below 1e-16), and then says so.
    """

    lower: np.ndarray
    upper: np.ndarray
    prob0: np.ndarray
    prob1: np.ndarray
    choice: np.ndarray
    epsilon: float
    iterations: int = 0
    seconds: dict = field(default_factory=dict)
    method: str = "vi"
    policy_lower: np.ndarray | None = None

    @property
    def certified_epsilon(self) -> float:
        """The bound certified for both claims ([spec §6]): every value is within it of Pmax, and the policy
        ``choice`` attains every value within it. At least ``epsilon``; larger only where floating point
        cannot certify the chosen policy (probabilities far below 1e-16)."""
        return max(float(self.epsilon), self.policy_gap)

    @property
    def policy_gap(self) -> float:
        """Largest shortfall of the policy's checked value below the reported values (0 if none)."""
        if self.policy_lower is None:
            return 0.0
        return max(0.0, float(np.max(self.values - self.policy_lower, initial=0.0)))

    @property
    def values(self) -> np.ndarray:
        """(S,) float: the midpoint of the sound bounds, exactly 1 on ``prob1`` and 0 on ``prob0``."""
        mid = 0.5 * (self.lower + self.upper)
        mid[self.prob1] = 1.0
        mid[self.prob0] = 0.0
        return mid


# ----------------------------------------------------------------------------------------------------------
# Numerical solution


def _group_argmax(Q: np.ndarray, group: np.ndarray):
    """Per row group: (max value, first row attaining it)."""
    from ltlplan.mdp import _solve_kernels

    none = np.zeros(Q.size + 1, dtype=np.int64)    # a matrix without entries: Q_r = 0 + Q_r
    best, arg, _ = _solve_kernels.group_best(none, none[:0], Q[:0], Q, group, Q[:0], none[:0])
    return best, arg


class _SingularError(ArithmeticError):
    """A policy's linear system is singular in floating point (it is not, in exact arithmetic)."""


#: Dense elimination of a policy chain's strongly connected components: each at most this many states, and
#: at most this many multiply-adds in all (size³ / 3 per component, about 0.05 s); else sparse LU.
_DENSE_BLOCK = 256
_DENSE_WORK = 5e7


def _solve_chain(A_sig: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
    """Solve ``(I - A_σ) x = rhs`` for the chain ``A_σ`` (substochastic rows; ``rhs`` (n,) or (n, k)).

    A policy's chain on the maybe-states is nearly acyclic (on grids most of its strongly connected
    components have a few states), so the system is block triangular in the order of its components and is
    solved one component at a time (:func:`ltlplan.mdp._solve_kernels.chain_solve_part`), a direct solve
    like LU without its ordering and factorization of the whole matrix. scipy numbers the components sinks
    first; the kernel checks that order at every entry. A component over ``_DENSE_BLOCK`` states (a policy
    walking inside a large end component, on open floor) is solved alone by SuperLU, with what it refers to
    outside already solved, and the kernel resumes after it; only where the order does not hold, or the dense
    eliminations would cost more than ``_DENSE_WORK``, does the whole system go to SuperLU.
    """
    from ltlplan.mdp import _solve_kernels

    n = A_sig.shape[0]
    A_sig = sp.csr_matrix(A_sig)
    columns = np.ascontiguousarray(rhs.reshape(n, -1), dtype=np.float64)
    n_labels, label = csgraph.connected_components(A_sig, directed=True, connection="strong")
    sizes = np.bincount(label).astype(np.float64)
    small = sizes[(sizes > 1) & (sizes <= _DENSE_BLOCK)]
    status = 1
    if float(np.sum(small ** 3)) / 3 <= _DENSE_WORK:
        start, members = _solve_kernels.chain_order(label, n_labels)
        x = np.zeros_like(columns)
        c = 0
        # The kernel's steps: every entry and right-hand side once, and the dense eliminations.
        work = float(A_sig.nnz + columns.size) + float(np.sum(small ** 3)) / 3
        while True:
            status, c = _solve_kernels.chain_solve_part.run(work, A_sig.indptr, A_sig.indices, A_sig.data,
                                                            columns, label, start, members, x, c,
                                                            _DENSE_BLOCK)
            if status != 3:
                break
            block = members[start[c]:start[c + 1]]
            rows = A_sig[block]
            inside = label[rows.indices] == c
            if np.any(label[rows.indices[~inside]] > c):
                status = 1                          # an entry to an unsolved component: order broken
                break
            outside = rows.copy()
            outside.data = np.where(inside, 0.0, outside.data)
            local = rows[:, block]
            x[block] = _lu_solve(sp.identity(block.size, format="csr") - local,
                                 columns[block] + outside @ x)
            c += 1
    if status == 1:
        x = _lu_solve(sp.identity(n, format="csr") - A_sig, columns)
    elif status == 2:
        raise _SingularError("a pivot of the chain's system is 0")
    x = x.reshape(rhs.shape)
    if not np.all(np.isfinite(x)):
        raise _SingularError("non-finite solution")
    return x


def _lu_solve(M: sp.spmatrix, rhs: np.ndarray) -> np.ndarray:
    """SuperLU's solution of ``M x = rhs``; an exactly singular factor is a :class:`_SingularError`."""
    try:
        lu = sla.splu(sp.csc_matrix(M), permc_spec="COLAMD")
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        raise _SingularError(str(exc)) from None
    return lu.solve(rhs)


def _upstream(A_sig: sp.csr_matrix, seeds: np.ndarray) -> np.ndarray:
    """States of the chain ``A_sig`` that can reach one of ``seeds`` (seeds included), as a sorted array."""
    n = A_sig.shape[0]
    reverse = sp.csr_matrix(A_sig.T)
    indptr = np.concatenate([reverse.indptr, [reverse.indptr[-1] + seeds.size]])
    indices = np.concatenate([reverse.indices, seeds]).astype(np.int32)
    G = sp.csr_matrix((np.ones(indices.size), indices, indptr), shape=(n + 1, n + 1))
    order = csgraph.breadth_first_order(G, n, directed=True, return_predecessors=False)
    return np.sort(order[order < n])


def _policy_iteration(q: Quotient, sigma: np.ndarray | None = None, max_iter: int = 1000):
    """Policy iteration for the values on the quotient; every policy there is proper (no end components).

    Without a first policy, it starts from the one that moves toward the target by the layers of a backward
    search (:func:`ltlplan.mdp._solve_kernels.layered_policy`): through a long narrow passage (a maze with
    corridors two cells wide), starting from the best one-step choices took hundreds of improvements, each
    moving the values a few cells further along the passage."""
    if sigma is None:
        from ltlplan.mdp import _solve_kernels

        sigma = _solve_kernels.layered_policy(q.A.indptr, q.A.indices, q.A.data, q.b, q.group)
    return _improve(q.A, q.b, q.group, sigma, clip=True, max_iter=max_iter)


def _improve(A: sp.csr_matrix, b: np.ndarray, group: np.ndarray, sigma: np.ndarray, *, clip: bool,
             max_iter: int):
    """Maximize ``x = b_σ + A_σ x`` over policies by policy iteration, each policy evaluated exactly
    (:func:`_solve_chain`).

    After a switch only the states that can reach a switched state change value, so each later evaluation
    solves just that upstream part, with the other values as boundary: the systems shrink quickly.
    Returns (x, sigma, evaluations).
    """
    from ltlplan.mdp import _solve_kernels

    x = _solve_chain(A[sigma], b[sigma])
    if clip:
        x = np.clip(x, 0.0, 1.0)
    it = 1
    while it < max_iter:
        # Q = A x + b, its best row per group and its value at sigma, in one pass over A.
        best, best_row, current = _solve_kernels.group_best(A.indptr, A.indices, A.data, b, group, x, sigma)
        improve = best > current + _IMPROVE_TOL * np.maximum(1.0, np.abs(current))
        if not improve.any():
            break
        it += 1
        sigma = np.where(improve, best_row, sigma)
        A_sig = A[sigma]
        part = _upstream(A_sig, np.flatnonzero(improve))
        rest = np.ones(x.size, dtype=bool)
        rest[part] = False
        A_part = A_sig[part]
        rhs = b[sigma[part]] + A_part[:, rest] @ x[rest]
        y = _solve_chain(A_part[:, part], rhs)
        x[part] = np.clip(y, 0.0, 1.0) if clip else y
    return x, sigma, it


def _max_steps_bound(q: Quotient, tight: np.ndarray, sigma: np.ndarray, max_iter: int = 100) -> np.ndarray:
    """Return W with ``W_s >= 1 + A_a W`` for every tight row a (margin 1/2), by policy iteration on the
    maximal expected number of steps over tight rows only."""
    rows = np.flatnonzero(tight)
    sub_group = np.searchsorted(rows, q.group)  # tight rows are a sorted subset of the quotient rows
    w, _, _ = _improve(q.A[rows], np.ones(rows.size), sub_group, np.searchsorted(rows, sigma), clip=False,
                       max_iter=max_iter)
    return 2.0 * w + 1.0


def _lift_policy(st: Structure, sub: SubMDP, q: Quotient, sigma: np.ndarray, mec: np.ndarray,
                 internal: np.ndarray) -> np.ndarray:
    """Global row chosen at every maybe-state: the quotient's choice; inside a MEC, an internal row that
    moves toward the member owning the exit choice (breadth-first ranking,
    :func:`ltlplan.mdp._solve_kernels.walk_rows`), so the lifted chain is proper."""
    n = sub.states.size
    chosen_sub = q.rows[sigma]                      # sub-row per class
    exit_local = sub.row_local[chosen_sub]
    rows = np.full(n, -1, dtype=np.int64)
    rows[exit_local] = sub.rows[chosen_sub]
    rest = np.flatnonzero((mec >= 0) & (rows < 0))
    if rest.size:
        # Backward search inside the MECs' internal choices from the exit members (compiled): each remaining
        # member gets an internal row with an entry into a member found before it.
        from ltlplan.mdp import _solve_kernels

        A = sub.A
        seeds = exit_local[mec[exit_local] >= 0].astype(np.int64)
        pick = _solve_kernels.walk_rows(A.indptr, A.indices, sub.row_local, internal, seeds, n)
        if np.any(pick[rest] < 0):
            raise RuntimeError("a MEC member cannot walk to its exit")  # a bug, never a user error
        rows[rest] = sub.rows[pick[rest]]
    return rows


def _policy_lower(st: Structure, sub: SubMDP, rows: np.ndarray) -> np.ndarray:
    """Return a checked lower bound on the value of the policy choosing global ``rows`` on the maybe-states.

    The chain of the policy is proper (checked), so a vector ``l`` with ``A_σ l + b_σ >= l`` satisfies
    ``l <= v_σ``: it is the policy's exact value minus a margin, checked with slack ``_MARGIN/2`` wherever
    ``l > 0`` (where ``l = 0`` the inequality is a sum of non-negative numbers, exact in floating point).
    """
    n = sub.states.size
    # The sub-row of each chosen global row: rows are grouped by state in both numberings.
    sub_row = sub.group[:-1] + (rows - st.row_start[sub.states])
    A_sig = sub.A[sub_row]
    b_sig = sub.b[sub_row]
    # Properness of the lifted chain: every maybe-state must reach the outside (mass leaving the states).
    from ltlplan.mdp import _solve_kernels

    leaks = np.ascontiguousarray(sub.exits[sub_row], dtype=np.bool_)
    if _solve_kernels.reach_count(A_sig.indptr, A_sig.indices, leaks) != n:
        raise RuntimeError("the lifted policy is not proper")  # a bug, never a user error
    xw = _solve_chain(A_sig, np.column_stack([b_sig, np.ones(n)]))
    x, w = np.clip(xw[:, 0], 0.0, 1.0), np.maximum(xw[:, 1], 1.0)
    r = A_sig @ x + b_sig - x
    eta = 2.0 * max(0.0, float(-r.min())) + _MARGIN
    for _ in range(60):
        lower = np.maximum(x - eta * w, 0.0)
        if np.all((A_sig @ lower + b_sig - lower >= 0.5 * _MARGIN) | (lower == 0.0)):
            break
        eta *= 2.0
    else:
        lower = np.zeros(n)
    return lower


def _certify(st: Structure, sub: SubMDP, q: Quotient, x_c: np.ndarray, sigma: np.ndarray,
             mec: np.ndarray, internal: np.ndarray):
    """Return (lower, upper, chosen global rows) on the maybe-states, both bounds checked (see module)."""
    n = sub.states.size
    rows = _lift_policy(st, sub, q, sigma, mec, internal)
    lower = _policy_lower(st, sub, rows)
    # Upper bound: a Bellman super-solution built on the quotient's values.
    Qc = q.A @ x_c + q.b
    owner_c = np.repeat(np.arange(q.group.size - 1), np.diff(q.group))
    r_c = Qc - x_c[owner_c]
    tau = 1e-9
    upper = None
    for _ in range(8):
        tight = r_c > -tau
        tight[sigma] = True
        W = _max_steps_bound(q, tight, sigma)
        delta = max(0.0, float(r_c[tight].max())) + _MARGIN
        u_c = np.minimum(1.0, x_c + delta * W)
        u = u_c[q.cls]
        # Check every non-internal choice of the original maybe-states; internal ones have successors all in
        # the state's own MEC, where u is constant, so they hold exactly.
        Qu = sub.A @ u + sub.b
        ok = (Qu - u[sub.row_local] <= -0.5 * _MARGIN) | internal | (u[sub.row_local] >= 1.0)
        if ok.all():
            upper = u
            break
        tau = max(tau * 10.0, 4.0 * delta * float(W.max()))
    if upper is None:
        upper = np.ones(n)
    return lower, upper, rows


def _progressive_greedy(q: Quotient, lo_c: np.ndarray, epsilon: float) -> np.ndarray:
    """Per class, a row that is greedy for ``lo_c`` (within ``epsilon / 8``) AND makes progress to the target.

    Plain argmax is not enough near a fixpoint ([spec §6]): a row that stays put with probability
    1 − 1e-30 ties in floating point with one that moves on. Among the near-greedy rows, classes are ranked by
    attractor layers toward the target (layer 0: a row reaching the target directly) and each picks a row
    with positive probability into a lower layer; classes the layers never reach keep the plain argmax.
    """
    values = q.A @ lo_c + q.b
    best, sigma = _group_argmax(values, q.group)
    owner = np.repeat(np.arange(q.group.size - 1), np.diff(q.group))
    candidate = values >= best[owner] - 0.125 * epsilon
    nc = q.group.size - 1
    placed = np.zeros(nc, dtype=bool)
    frontier_rows = candidate & (q.b > 0)
    while frontier_rows.any():
        rows = np.flatnonzero(frontier_rows)
        rows = rows[~placed[owner[rows]]]
        if rows.size == 0:
            break
        # The first qualifying row of each newly placed class.
        classes, first = np.unique(owner[rows], return_index=True)
        sigma[classes] = rows[first]
        placed[classes] = True
        into_placed = (q.A @ placed.astype(float)) > 0
        frontier_rows = candidate & into_placed & ~placed[owner]
    return sigma


def _greedy_policy(st: Structure, sub: SubMDP, q: Quotient, lower: np.ndarray, upper: np.ndarray,
                   mec: np.ndarray, internal: np.ndarray, epsilon: float,
                   max_sweeps: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Return (global rows, checked lower bound of that policy, sweeps) for the policy greedy for ``lower``.

    The bound starts from the policy's checked chain solution (or 0 if the chain is singular in floating
    point) — a sub-solution of the policy's Bellman operator — and is raised by sweeps of that operator,
    which keep it below the policy's value, until it is within ``2 epsilon`` of ``upper``.
    """
    lo_c = np.zeros(q.group.size - 1)
    np.maximum.at(lo_c, q.cls, lower)
    sigma = _progressive_greedy(q, lo_c, epsilon)
    rows = _lift_policy(st, sub, q, sigma, mec, internal)
    try:
        bound = _policy_lower(st, sub, rows)
    except _SingularError:
        bound = np.zeros(sub.states.size)
    sub_row = sub.group[:-1] + (rows - st.row_start[sub.states])
    A_sig, b_sig = sub.A[sub_row], sub.b[sub_row]
    sweeps = 0
    while sweeps < max_sweeps and np.max(upper - bound, initial=0.0) > 2.0 * epsilon:
        sweeps += 1
        bound = np.maximum(bound, A_sig @ bound + b_sig)
    return rows, bound, sweeps


def _refine(q: Quotient, lower: np.ndarray, upper: np.ndarray, epsilon: float, max_sweeps: int):
    """Bellman sweeps on the quotient from sound bounds (class-wise min of lower, max of upper)."""
    nc = q.group.size - 1
    lo = np.full(nc, np.inf)
    np.minimum.at(lo, q.cls, lower)
    hi = np.zeros(nc)
    np.maximum.at(hi, q.cls, upper)
    sweeps = 0
    while sweeps < max_sweeps and np.max(hi - lo, initial=0.0) > 2.0 * epsilon:
        sweeps += 1
        lo = np.maximum(lo, np.maximum.reduceat(q.A @ lo + q.b, q.group[:-1]))
        hi = np.minimum(hi, np.maximum.reduceat(q.A @ hi + q.b, q.group[:-1]))
    return lo[q.cls], hi[q.cls], sweeps


def _lp_values(sub: SubMDP) -> np.ndarray:
    """[PPFM eq. (1)] on the maybe-states with HiGHS: minimize sum y subject to y_s >= P_a y + b_a."""
    from scipy.optimize import linprog

    n = sub.states.size
    m = sub.rows.size
    E = sp.csr_matrix((np.ones(m), (np.arange(m), sub.row_local)), shape=(m, n))
    res = linprog(np.ones(n), A_ub=(sub.A - E).tocsr(), b_ub=-sub.b, bounds=(0.0, 1.0), method="highs")
    if res.status != 0:
        raise RuntimeError(f"HiGHS failed on the reachability LP: {res.message}")
    return np.clip(res.x, 0.0, 1.0)


def check_solver_options(epsilon: object, method: object) -> float:
    """Return ``epsilon`` as a float, or refuse it unless it is a number in (0, 0.5]; refuse an unknown
    ``method``. The one check of both, which :func:`ltlplan.mdp.policy.synthesize` runs before any work.

    Examples
    --------
    >>> check_solver_options(1e-6, "vi")
    1e-06
    """
    if method not in ("vi", "lp", "interval"):
        raise InputError(f"unknown method {method!r} (use 'vi', 'lp' or 'interval')", source="method")
    return real_parameter(epsilon, "epsilon", above=0.0, maximum=0.5)


def max_reachability(P: sp.csr_matrix, row_start: np.ndarray, target: np.ndarray, *,
                     epsilon: float = 1e-6, method: str = "vi",
                     avoid: np.ndarray | None = None, max_sweeps: int = 100_000) -> ReachabilityResult:
    """Return sound bounds on ``Pmax[!avoid U target]`` at every state and a policy attaining it.

    [PPFM §5.2] (eq. 1), [spec §6]. States are split into Q^yes
    (:func:`~ltlplan.mdp.qualitative.max_reach_prob1`), Q^no
    (:func:`~ltlplan.mdp.qualitative.max_reach_prob0`) and the maybe-states Q^?, on which the values are
    computed numerically:

    ``method="vi"``
        Policy iteration with exact linear solves on the maybe-states with their maximal end components
        collapsed (so every policy is proper), then certified bounds: the lower bound is checked against
        the chosen policy's own Bellman operator (it is at most that policy's value), the upper bound is
        checked to be a Bellman super-solution of the original MDP (so it is at least the least fixpoint,
        Pmax). The module docstring gives the argument.
    ``method="lp"``
        The report's linear program (eq. 1) with HiGHS on Q^?, as a cross-check for small models; its
        solution seeds the same policy iteration and certification.
    ``method="interval"``
        Interval iteration (Jacobi sweeps from 0 and from 1 on the quotient); slow, for cross-checks.

    Parameters
    ----------
    P, row_start, target, avoid
        The MDP and the reach-avoid objective (module docstring).
    epsilon
        Absolute error bound asked for on every state's value, in (0, 0.5].
    method
        ``"vi"``, ``"lp"`` or ``"interval"``.
    max_sweeps
        Cap on the Bellman sweeps of ``"interval"`` and of the refinement fallback; when it is reached the
        reported ``epsilon`` is the (larger) bound actually achieved.

    Returns
    -------
    ReachabilityResult

    Examples
    --------
    A two-state chain: from state 0, the only choice reaches the target (state 1) with probability 1/2 and
    stays otherwise, so Pmax = 1 (Q^yes); with an avoid state instead of the self-loop it is exactly 1/2.

    >>> import numpy as np, scipy.sparse as sp
    >>> P = sp.csr_matrix(np.array([[0.5, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    >>> r = max_reachability(P, np.arange(4), np.array([False, True, False]))
    >>> r.values.tolist(), r.prob1.tolist()
    ([1.0, 1.0, 0.0], [True, True, False])
    >>> P = sp.csr_matrix(np.array([[0.0, 0.5, 0.5], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    >>> r = max_reachability(P, np.arange(4), np.array([False, True, False]))
    >>> round(float(r.values[0]), 12), r.epsilon < 1e-9
    (0.5, True)
    """
    epsilon = check_solver_options(epsilon, method)
    seconds: dict[str, float] = {}
    t0 = time.perf_counter()
    P, row_start, target, avoid = qualitative.check_mdp(P, row_start, target, avoid)
    st = Structure(P, row_start)
    t1 = time.perf_counter()
    seconds["structure"] = t1 - t0
    prob0 = qualitative.prob0(st, target, avoid)
    t2 = time.perf_counter()
    seconds["prob0"] = t2 - t1
    # Q^yes and its almost-sure choices come from one compiled pass (the policy's two ranking searches
    # are part of it, so "prob1_policy" is no longer timed apart).
    prob1, prob1_rows, _ = qualitative.prob1(st, target, prob0)
    t3 = time.perf_counter()
    seconds["prob1"] = t3 - t2
    lower = prob1.astype(float)
    upper = prob1.astype(float)
    chosen = prob1_rows.copy()
    maybe = ~prob0 & ~prob1
    policy_lower = lower.copy()
    iterations = 0
    achieved = 0.0
    if maybe.any():
        sub = qualitative.sub_mdp(st, maybe, prob1)
        mec, internal = qualitative.sub_end_components(sub)
        q = qualitative.quotient(sub, mec, internal)
        t4 = time.perf_counter()
        seconds["mec"] = t4 - t3
        sigma0 = None
        if method == "lp":
            y = _lp_values(sub)
            y_c = np.zeros(q.group.size - 1)
            np.maximum.at(y_c, q.cls, y)
            _, sigma0 = _group_argmax(q.A @ y_c + q.b, q.group)
        n = sub.states.size
        rows = policy_lo = None
        try:
            x_c, sigma, iterations = _policy_iteration(q, sigma0)
            t5 = time.perf_counter()
            seconds["solve"] = t5 - t4
            lo, hi, rows = _certify(st, sub, q, x_c, sigma, mec, internal)
            policy_lo = lo
        except _SingularError:
            # Probabilities so small that a chain is singular in floating point (a leak below 1e-16):
            # fall back on sweeps, which stay sound, and a progressive greedy policy (below).
            t5 = time.perf_counter()
            seconds["solve"] = t5 - t4
            lo, hi, iterations = _refine(q, np.zeros(n), np.ones(n), epsilon, max_sweeps)
        refined = method == "interval" or rows is None or np.max(hi - lo) > 2.0 * epsilon
        if method == "interval":
            # Independent of the solves above: the bounds come from sweeps from 0 and 1 alone.
            lo, hi, iterations = _refine(q, np.zeros(n), np.ones(n), epsilon, max_sweeps)
        elif np.max(hi - lo) > 2.0 * epsilon:
            lo2, hi2, sweeps = _refine(q, lo, hi, epsilon, max_sweeps)
            lo, hi = np.maximum(lo, lo2), np.minimum(hi, hi2)
            iterations += sweeps
        if refined:
            # Sweeps raise the lower bound past what the policy-iteration policy is known to attain: try the
            # greedy policy for the refined bound that makes progress, and keep whichever policy has the
            # better checked value (recorded in ``policy_lower``).
            rows_g, lo_g, sweeps = _greedy_policy(st, sub, q, lo, hi, mec, internal, epsilon, max_sweeps)
            iterations += sweeps
            if rows is None or np.max(hi - lo_g) < np.max(hi - policy_lo):
                rows, policy_lo = rows_g, lo_g
        seconds["certify"] = time.perf_counter() - t5
        lower[sub.states] = lo
        upper[sub.states] = hi
        policy_lower[sub.states] = policy_lo
        chosen[sub.states] = rows
        achieved = 0.5 * float(np.max(hi - lo))
    choice = np.where(chosen >= 0, chosen - row_start[:-1], -1)
    choice[target | prob0] = -1
    seconds["total"] = time.perf_counter() - t0
    return ReachabilityResult(lower=lower, upper=upper, prob0=prob0, prob1=prob1, choice=choice,
                              epsilon=achieved, iterations=iterations, seconds=seconds, method=method,
                              policy_lower=policy_lower)
