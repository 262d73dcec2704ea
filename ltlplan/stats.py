"""Confidence intervals for success rates: the one Wilson score interval of ltlplan.

Success rates are binomial proportions: the sweep's "the plan was found in k of n seeds"
(:mod:`ltlplan.experiments.sweep`) and a policy's simulated runs (:mod:`ltlplan.mdp.policy`). Both report the
Wilson score interval (Wilson 1927), which, unlike the normal ("Wald") interval, stays inside [0, 1], is
never empty at k = 0 or k = n, and keeps close to its nominal coverage for small n.
"""

from __future__ import annotations

import math

Z95 = 1.959963984540054
"""The two-sided 95 % standard normal quantile."""


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion of ``successes`` in ``n`` trials.

    With p̂ = k / n the interval is ``(p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n)``. It ends exactly
    at 0 when k = 0 and at 1 when k = n (the formula gives that up to round-off, which is removed).

    Parameters
    ----------
    successes
        k, the number of successes, 0 <= k <= n.
    n
        The number of trials; n = 0 gives the uninformative (0, 1).
    z
        The standard normal quantile of the confidence level: 1.96 for 95 % (the default), 4 for a
        one-in-15,000 chance of a false alarm when a test compares a simulated rate with an exact one.

    Returns
    -------
    tuple of float
        (low, high), with 0 <= low <= k / n <= high <= 1.

    Raises
    ------
    ValueError
        n < 0, k outside [0, n], or z not a positive finite number.

    Examples
    --------
    >>> low, high = wilson_interval(5, 10)
    >>> round(low, 4), round(high, 4)
    (0.2366, 0.7634)
    >>> wilson_interval(0, 10)[0], wilson_interval(100, 100)[1], wilson_interval(0, 0)
    (0.0, 1.0, (0.0, 1.0))
    >>> round(wilson_interval(80, 100, z=4)[0], 3)
    0.604
    """
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got successes={successes}, n={n}")
    if not (z > 0 and math.isfinite(z)):
        raise ValueError(f"z must be a positive number, got {z}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high
