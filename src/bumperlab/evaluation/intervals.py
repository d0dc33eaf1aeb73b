"""Confidence intervals of rates pooled over jobs (campaign summaries).

A campaign's row reports the mean of its jobs' rates, but the test points of
one job are not independent draws: one dim basement misses most of its
points together. The interval is Wilson's score interval around the mean at
the effective number of trials the jobs' spread allows,
``n_eff = m (1 − m) / (s² / n)``. Where the jobs agree it narrows towards
Wilson on the pooled test points; where they scatter it is as wide as their
scatter says (``docs/decisions/007-campaign-intervals.md``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np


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
        raise ValueError(f"wilson_interval: need 0 <= successes <= trials, "
                         f"got {successes} of {trials}")
    if trials == 0:
        return None
    p = successes / trials
    z2 = z * z
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = z * np.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / (1 + z2 / trials)
    # at 0 or all successes the bound is exactly 0 or 1 (rounding would move it)
    lo = 0.0 if successes == 0 else max(0.0, float(centre - half))
    hi = 1.0 if successes == trials else min(1.0, float(centre + half))
    return lo, hi


def effective_trials(rates: Sequence[float], trials: Sequence[float]) -> float:
    """Effective number of independent trials behind a mean of per-job rates.

    Parameters
    ----------
    rates : sequence of float
        Each job's rate, in [0, 1].
    trials : sequence of float
        Each job's trials (test points), >= 1.

    Returns
    -------
    float
        ``m (1 − m) / (s² / n)``, m the mean rate, s² the jobs' sample
        variance, n the jobs; at most the pooled trials, and the pooled trials
        where there is no spread to measure (one job, equal rates, m 0 or 1:
        then only the binomial noise of the test points is left).
    """
    r = np.asarray(rates, float)
    n = np.asarray(trials, float)
    if r.shape != n.shape or np.any((r < 0) | (r > 1)) or np.any(n < 1):
        raise ValueError("effective_trials: need one rate in [0, 1] and >= 1 trial per job")
    total = float(n.sum())
    if len(r) < 2:
        return total
    m = float(r.mean())
    var = float(r.var(ddof=1)) / len(r)
    if var <= 0 or m in (0.0, 1.0):
        return total
    return float(min(total, m * (1 - m) / var))


def mean_rate_interval(rates: Sequence[float], trials: Sequence[float],
                       z: float = Z_95) -> tuple[float, float] | None:
    """95 % Wilson interval of the mean of per-job rates.

    Parameters
    ----------
    rates, trials : sequence of float
        Per job (see :func:`effective_trials`).
    z : float
        Normal quantile.

    Returns
    -------
    (lo, hi) or None
        :func:`wilson_interval` of the mean rate at :func:`effective_trials`;
        None with no job.

    Examples
    --------
    >>> lo, hi = mean_rate_interval([0.1, 0.9], [100, 100])   # two jobs that disagree
    >>> round(lo, 2), round(hi, 2)
    (0.08, 0.92)
    >>> lo, hi = mean_rate_interval([0.9] * 4 + [0.8] * 4, [100] * 8)   # eight that agree
    >>> round(lo, 2), round(hi, 2)
    (0.81, 0.88)
    """
    if not len(rates):
        return None
    n_eff = effective_trials(rates, trials)
    m = float(np.mean(rates))
    return wilson_interval(m * n_eff, n_eff, z)
