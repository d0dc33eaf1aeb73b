"""The distance callback's result must be real numbers (review r1 of issue 12): a
float conversion would read text, complex numbers or bools as distances."""

import numpy as np
import pytest

from bumperlab.bumper import Decision


def _camera(half_vfov_deg=25.6, height_m=0.9):
    """A level camera at ``height_m`` (vehicle x = 0), ±half_vfov vertically, ±32.6° across
    (as in test_coverage.py)."""
    t = np.tan(np.deg2rad(half_vfov_deg))
    return lambda p: (p[:, 0] > 0) & (np.abs(p[:, 2] - height_m) <= t * p[:, 0]) \
        & (np.abs(p[:, 1]) <= 0.64 * p[:, 0])


def _floor(scene, seed=0):
    rng = np.random.default_rng(seed)
    return scene.cloud(scene.floor(rng), scene.wall(rng, x=15.0), origin=(0.0, 0.0, 0.9))


@pytest.mark.parametrize("bad", [
    lambda p: ["5"] * len(p),                         # text
    lambda p: np.full(len(p), 5.0 + 1.0j),            # complex
    lambda p: np.ones(len(p), bool),                  # bools
    lambda p: np.array([object()] * len(p)),          # objects
], ids=["text", "complex", "bool", "object"])
def test_a_distance_result_that_is_no_real_number_stops(scene, run, bad):
    d, _ = run(_floor(scene), in_view=_camera(), distance=bad, min_range_m=0.5)
    assert d.decision is Decision.STOP and "implausible: the distance callback" in d.reason


def test_integer_distances_are_taken(scene, run):
    d, _ = run(_floor(scene), in_view=_camera(), distance=lambda p: np.full(len(p), 5),
               min_range_m=0.5)
    assert d.decision is Decision.CLEAR, d.reason
