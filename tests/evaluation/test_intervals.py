"""Wilson intervals of rates over jobs: known values and coverage."""

import numpy as np
import pytest

from bumperlab.evaluation.intervals import effective_trials, mean_rate_interval, wilson_interval


def test_wilson_known_values():
    # Wilson (1927) / Newcombe (1998) table: 81 of 263 -> [0.2553, 0.3662]
    lo, hi = wilson_interval(81, 263)
    assert (round(lo, 4), round(hi, 4)) == (0.2553, 0.3662)
    assert wilson_interval(0, 0) is None
    assert wilson_interval(10, 10)[1] == 1.0 and wilson_interval(0, 10)[0] == 0.0
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_effective_trials_follow_the_spread_of_the_jobs():
    n = [100] * 10
    assert effective_trials([0.5] * 10, n) == 1000             # no spread: the points' bound
    agree = effective_trials([0.48, 0.52] * 5, n)
    scatter = effective_trials([0.1, 0.9] * 5, n)
    assert scatter < 15 < agree                                 # 0.1/0.9 jobs are ~10 trials
    assert effective_trials([0.3], [50]) == 50
    with pytest.raises(ValueError):
        effective_trials([1.2], [10])


def test_the_interval_covers_the_mean_rate_of_scenes_95_percent_of_the_time():
    """Jobs whose true rates scatter (Beta(8, 2), mean 0.8), 300 test points
    each, 30 jobs per campaign: the interval holds the true mean 0.8 in about
    95 % of 400 campaigns; Wilson on the pooled points would in far fewer."""
    rng = np.random.default_rng(3)
    held, pooled_held = 0, 0
    for _ in range(400):
        p = rng.beta(8, 2, size=30)
        k = rng.binomial(300, p)
        lo, hi = mean_rate_interval(k / 300, [300] * 30)
        held += lo <= 0.8 <= hi
        plo, phi = wilson_interval(k.sum(), 300 * 30)
        pooled_held += plo <= 0.8 <= phi
    assert 0.90 <= held / 400 <= 0.99
    assert pooled_held / 400 < 0.6


def test_no_job_no_interval():
    assert mean_rate_interval([], []) is None
