"""Statistics of landing campaigns: rates with their confidence intervals."""

from __future__ import annotations

import math

from .. import _checks

Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval (Wilson 1927) of a rate of ``k`` successes in ``n`` trials, at
    the confidence of the normal quantile ``z`` (default 95 %): the roots in p of
    (p̂ − p)² = z² p (1 − p) / n,

        (p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n).

    Unlike p̂ ± z√(p̂(1 − p̂)/n) it stays within [0, 1] and gives 0 of n a non-zero upper bound
    (about 3.8/n at 95 %)."""
    n = _checks.integer("n", n, minimum=1)
    k = _checks.integer("k", k, minimum=0)
    if k > n:
        raise ValueError(f"k must be at most n = {n}; got {k}")
    z = _checks.positive("z", z)
    p = k / n
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    d = 1 + z * z / n
    low = 0.0 if k == 0 else max(0.0, (centre - half) / d)
    high = 1.0 if k == n else min(1.0, (centre + half) / d)
    return low, high
