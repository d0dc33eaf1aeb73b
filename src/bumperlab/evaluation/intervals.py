"""Confidence intervals of rates pooled over jobs (campaign summaries).

A campaign pools test points over many jobs, but the points of one job are
not independent draws: one dim basement misses most of its points together.
The interval is Wilson's score interval with the effective number of trials
of a ratio estimate over clusters (jobs), ``n_eff = p (1 − p) / var(p)``,
var(p) from the spread of the jobs around the pooled rate. Where the jobs
agree it is as narrow as Wilson on the pooled counts; where they scatter it
is as wide as their scatter says (``docs/decisions/007-campaign-intervals.md``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from bumperlab.errors import InputError

#: The normal quantile of a two-sided 95 % interval.
Z_95 = 1.959963984540054


def wilson_interval(successes: float, trials: float, z: float = Z_95) -> tuple[float, float] | None:
    """Wilson's score interval of a binomial proportion.

    Parameters
    ----------
    successes, trials : float
        Counts (``trials`` may be an effective, non-integer number).
    z : float
        Normal quantile (1.96 for 95 %).

    Returns
    -------
    (lo, hi) or None
        In [0, 1]; None where ``trials`` is 0.

    Examples
    --------
    >>> [round(v, 4) for v in wilson_interval(0, 10)]
    [0.0, 0.2775]
    >>> [round(v, 4) for v in wilson_interval(5, 10)]
    [0.2366, 0.7634]
    """
    if trials < 0 or successes < 0 or successes > trials:
        raise InputError(f"wilson_interval: need 0 <= successes <= trials, "
                         f"got {successes} of {trials}")
    if trials == 0:
        return None
    p = successes / trials
    z2 = z * z
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = z * np.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / (1 + z2 / trials)
    return max(0.0, float(centre - half)), min(1.0, float(centre + half))


def effective_trials(successes: Sequence[float], trials: Sequence[float]) -> float:
    """Effective number of independent trials of a rate pooled over clusters.

    Parameters
    ----------
    successes, trials : sequence of float
        Per cluster (job): its successes and its trials.

    Returns
    -------
    float
        ``p (1 − p) / var(p)`` with p the pooled rate and var(p) the
        linearised variance of the ratio over clusters, at most the pooled
        trials; the pooled trials where p is 0 or 1 or one cluster holds
        every trial (no spread to measure: the binomial bound).
    """
    k = np.asarray(successes, float)
    n = np.asarray(trials, float)
    if k.shape != n.shape or np.any(n < 0) or np.any(k < 0) or np.any(k > n):
        raise InputError("effective_trials: need per-cluster 0 <= successes <= trials")
    keep = n > 0
    k, n = k[keep], n[keep]
    total = float(n.sum())
    if len(n) < 2 or total == 0:
        return total
    p = float(k.sum()) / total
    if p in (0.0, 1.0):
        return total
    m = len(n)
    var = m / (m - 1) * float(np.sum((k - p * n) ** 2)) / total ** 2
    if var <= 0:
        return total
    return float(min(total, p * (1 - p) / var))


def pooled_interval(successes: Sequence[float], trials: Sequence[float],
                    z: float = Z_95) -> tuple[float, float] | None:
    """95 % Wilson interval of a rate pooled over jobs, with the jobs' spread.

    Parameters
    ----------
    successes, trials : sequence of float
        Per job.
    z : float
        Normal quantile.

    Returns
    -------
    (lo, hi) or None
        :func:`wilson_interval` of the pooled rate at
        :func:`effective_trials`; None with no trial.

    Examples
    --------
    >>> lo, hi = pooled_interval([10, 90], [100, 100])   # two jobs that disagree
    >>> round(lo, 2), round(hi, 2)
    (0.08, 0.92)
    """
    n_eff = effective_trials(successes, trials)
    total = float(np.sum(trials))
    if total == 0:
        return None
    p = float(np.sum(successes)) / total
    return wilson_interval(p * n_eff, n_eff, z)
