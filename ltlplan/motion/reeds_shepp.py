"""Shortest Reeds–Shepp paths between batches of poses, in numpy ([spec §9]).

A Reeds–Shepp car drives forward and in reverse with curvature at most 1/ρ. Reeds and Shepp (1990)
showed that a shortest path is one of 48 words of at most five pieces (arcs L, R and segments S, each
driven forward + or in reverse −, with at most two cusps), in the families CSC, CCC, CCCC, CCSC and CCSCC.
Their closed forms (formulas 8.1–8.11 of the paper, with the corrections OMPL's ``ReedsSheppStateSpace``
makes to 8.3/8.4 and 8.11) reach the words through three symmetries of a base formula: *timeflip*
(drive it backwards: x → −x, φ → −φ, every length negated), *reflect* (mirror it: y → −y, φ → −φ, L ↔ R)
and *backwards* (read the word from the end: the goal frame seen from the start, pieces reversed). We
evaluate every formula under every symmetry OMPL evaluates (44 evaluations per pair, 18 path types), in
numpy over the whole batch, and keep the
least total length, which is OMPL's ``distance`` to 1e-9 (tests/test_motion.py checks 10,000 random pairs).

Coordinates: the end pose in the start's frame, scaled by 1/ρ (x, y, φ = θ₂ − θ₁); lengths come out in
units of ρ, signed (negative = reverse). The angle wrap is OMPL's for this space: to [−π, π].
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ltlplan.motion.curves import LEFT, RIGHT, STRAIGHT, CurvePaths

_L, _R, _S, _N = LEFT, RIGHT, STRAIGHT, STRAIGHT  # a missing piece is a straight piece of length 0
PATH_TYPES = np.array([
    [_L, _R, _L, _N, _N], [_R, _L, _R, _N, _N], [_L, _R, _L, _R, _N], [_R, _L, _R, _L, _N],
    [_L, _R, _S, _L, _N], [_R, _L, _S, _R, _N], [_L, _S, _R, _L, _N], [_R, _S, _L, _R, _N],
    [_L, _R, _S, _R, _N], [_R, _L, _S, _L, _N], [_R, _S, _R, _L, _N], [_L, _S, _L, _R, _N],
    [_L, _S, _R, _N, _N], [_R, _S, _L, _N, _N], [_L, _S, _L, _N, _N], [_R, _S, _R, _N, _N],
    [_L, _R, _S, _L, _R], [_R, _L, _S, _R, _L]], dtype=np.int8)
"""OMPL's ``reedsSheppPathType`` table: the turn of each of the five pieces of the 18 path types."""

_PIECES = {LEFT: "L", RIGHT: "R", STRAIGHT: "S"}
_ZERO = 10 * np.finfo(float).eps
_HALF_PI = 0.5 * np.pi


def _mod2pi(x: np.ndarray) -> np.ndarray:
    """OMPL's Reeds–Shepp wrap: fmod by 2π, then into [−π, π]."""
    v = np.fmod(x, 2 * np.pi)
    return np.where(v < -np.pi, v + 2 * np.pi, np.where(v > np.pi, v - 2 * np.pi, v))


def _polar(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.sqrt(x * x + y * y), np.arctan2(y, x)


def _tau_omega(u, v, xi, eta, phi):
    delta = _mod2pi(u - v)
    A = np.sin(u) - np.sin(delta)
    B = np.cos(u) - np.cos(delta) - 1.0
    t1 = np.arctan2(eta * A - xi * B, xi * A + eta * B)
    t2 = 2.0 * (np.cos(delta) - np.cos(v) - np.cos(u)) + 3.0
    tau = np.where(t2 < 0, _mod2pi(t1 + np.pi), _mod2pi(t1))
    return tau, _mod2pi(tau - u + v - phi)


# Each base formula returns (valid, t, u, v) for arrays x, y, φ.
def _lp_sp_lp(x, y, phi):                                   # formula 8.1
    u, t = _polar(x - np.sin(phi), y - 1.0 + np.cos(phi))
    v = _mod2pi(phi - t)
    return (t >= -_ZERO) & (v >= -_ZERO), t, u, v


def _lp_sp_rp(x, y, phi):                                   # formula 8.2
    u1, t1 = _polar(x + np.sin(phi), y - 1.0 - np.cos(phi))
    u1 = u1 * u1
    u = np.sqrt(np.maximum(u1 - 4.0, 0.0))
    t = _mod2pi(t1 + np.arctan2(2.0, u))
    v = _mod2pi(t - phi)
    return (u1 >= 4.0) & (t >= -_ZERO) & (v >= -_ZERO), t, u, v


def _lp_rm_l(x, y, phi):                                    # formulas 8.3 / 8.4
    xi, eta = x - np.sin(phi), y - 1.0 + np.cos(phi)
    u1, theta = _polar(xi, eta)
    u = -2.0 * np.arcsin(np.minimum(0.25 * u1, 1.0))
    t = _mod2pi(theta + 0.5 * u + np.pi)
    v = _mod2pi(phi - t + u)
    return (u1 <= 4.0) & (t >= -_ZERO) & (u <= _ZERO), t, u, v


def _lp_rup_lum_rm(x, y, phi):                              # formula 8.7
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho = 0.25 * (2.0 + np.sqrt(xi * xi + eta * eta))
    u = np.arccos(np.minimum(rho, 1.0))
    t, v = _tau_omega(u, -u, xi, eta, phi)
    return (rho <= 1.0) & (t >= -_ZERO) & (v <= _ZERO), t, u, v


def _lp_rum_lum_rp(x, y, phi):                              # formula 8.8
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    u = -np.arccos(np.clip(rho, -1.0, 1.0))
    t, v = _tau_omega(u, u, xi, eta, phi)
    return (rho >= 0) & (rho <= 1) & (u >= -_HALF_PI) & (t >= -_ZERO) & (v >= -_ZERO), t, u, v


def _lp_rm_sm_lm(x, y, phi):                                # formula 8.9
    xi, eta = x - np.sin(phi), y - 1.0 + np.cos(phi)
    rho, theta = _polar(xi, eta)
    r = np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    u = 2.0 - r
    t = _mod2pi(theta + np.arctan2(r, -2.0))
    v = _mod2pi(phi - _HALF_PI - t)
    return (rho >= 2.0) & (t >= -_ZERO) & (u <= _ZERO) & (v <= _ZERO), t, u, v


def _lp_rm_sm_rm(x, y, phi):                                # formula 8.10
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho, theta = _polar(-eta, xi)
    t = theta
    u = 2.0 - rho
    v = _mod2pi(t + _HALF_PI - phi)
    return (rho >= 2.0) & (t >= -_ZERO) & (u <= _ZERO) & (v <= _ZERO), t, u, v


def _lp_rm_s_lm_rp(x, y, phi):                              # formula 8.11
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho, theta = _polar(xi, eta)
    u = 4.0 - np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    t = _mod2pi(np.arctan2((4 - u) * xi - 2 * eta, -2 * xi + (u - 4) * eta))
    v = _mod2pi(t - phi)
    return (rho >= 2.0) & (u <= _ZERO) & (t >= -_ZERO) & (v >= -_ZERO), t, u, v


Formula = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, ...]]
# (formula, backwards?, path type without reflection, pieces from (t, u, v)); reflection adds 1 to the type.
_H = _HALF_PI
_FAMILIES: tuple[tuple[Formula, bool, int, Callable], ...] = (
    (_lp_sp_lp, False, 14, lambda t, u, v: (t, u, v, 0, 0)),                     # CSC
    (_lp_sp_rp, False, 12, lambda t, u, v: (t, u, v, 0, 0)),
    (_lp_rm_l, False, 0, lambda t, u, v: (t, u, v, 0, 0)),                       # CCC
    (_lp_rm_l, True, 0, lambda t, u, v: (v, u, t, 0, 0)),
    (_lp_rup_lum_rm, False, 2, lambda t, u, v: (t, u, -u, v, 0)),                # CCCC
    (_lp_rum_lum_rp, False, 2, lambda t, u, v: (t, u, u, v, 0)),
    (_lp_rm_sm_lm, False, 4, lambda t, u, v: (t, -_H, u, v, 0)),                 # CCSC
    (_lp_rm_sm_rm, False, 8, lambda t, u, v: (t, -_H, u, v, 0)),
    (_lp_rm_sm_lm, True, 6, lambda t, u, v: (v, u, -_H, t, 0)),
    (_lp_rm_sm_rm, True, 10, lambda t, u, v: (v, u, -_H, t, 0)),
    (_lp_rm_s_lm_rp, False, 16, lambda t, u, v: (t, -_H, u, -_H, v)),             # CCSCC
)


def reeds_shepp_paths(starts: np.ndarray, ends: np.ndarray, rho: float) -> CurvePaths:
    """Return the shortest Reeds–Shepp path from each start pose to the matching end pose.

    Parameters
    ----------
    starts, ends
        (E, 3) poses (x, y, θ).
    rho
        Turning radius ρ > 0.

    Returns
    -------
    CurvePaths
        Up to five pieces per path, signed lengths in units of ρ (negative: reverse); ``word`` indexes the
        18 path types of :data:`PATH_TYPES` and ``words`` spells each with its directions (``"L+R-L+"``).

    Examples
    --------
    >>> back = reeds_shepp_paths(np.array([[0.0, 0.0, 0.0]]), np.array([[-0.5, 0.0, 0.0]]), 1.0)
    >>> round(float(back.length[0]), 12), bool((back.lengths[0] <= 0).all())
    (0.5, True)
    """
    P = np.asarray(starts, dtype=float).reshape(-1, 3)
    Q = np.asarray(ends, dtype=float).reshape(-1, 3)
    dx, dy = Q[:, 0] - P[:, 0], Q[:, 1] - P[:, 1]
    c, s = np.cos(P[:, 2]), np.sin(P[:, 2])
    x, y, phi = (c * dx + s * dy) / rho, (-s * dx + c * dy) / rho, Q[:, 2] - P[:, 2]
    xb, yb = x * np.cos(phi) + y * np.sin(phi), x * np.sin(phi) - y * np.cos(phi)
    E = len(x)
    best = np.full(E, np.inf)
    lengths = np.zeros((E, 5))
    ptype = np.zeros(E, dtype=np.intp)
    with np.errstate(invalid="ignore", divide="ignore"):
        for formula, backwards, base_type, pieces in _FAMILIES:
            bx, by = (xb, yb) if backwards else (x, y)
            # identity, timeflip, reflect, timeflip + reflect
            for sx, sy, sphi, sign, reflect in ((1, 1, 1, 1, 0), (-1, 1, -1, -1, 0), (1, -1, -1, 1, 1),
                                                (-1, -1, 1, -1, 1)):
                ok, t, u, v = formula(sx * bx, sy * by, sphi * phi)
                seg = np.stack(np.broadcast_arrays(*pieces(t, u, v)), axis=1).astype(float) * sign
                total = np.abs(seg).sum(axis=1)
                better = ok & (total < best)
                best = np.where(better, total, best)
                lengths[better] = seg[better]
                ptype[better] = base_type + reflect
    turns = PATH_TYPES[ptype]
    return CurvePaths(starts=P, turns=turns, lengths=lengths, rho=float(rho), word=ptype, words=_word_names())


def _word_names() -> tuple[str, ...]:
    return tuple("".join(_PIECES[int(k)] for k in row) for row in PATH_TYPES)
