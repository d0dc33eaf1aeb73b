"""A low plate or step that covers the rest of the view is no floor (review r1 of
issue 12): nothing lies under it, so only the floor nearer the sensor tells."""

import numpy as np
import pytest

from bumperlab.bumper import Decision, bumper_decision
from bumperlab.bumper.floor import MAX_OFFSET_M, fit_floor, height_above
from bumperlab.geometry import PointCloud
from bumperlab.scenario import Vehicle

ORIGIN = np.array([0.0, 0.0, 0.9])
AGV = Vehicle(speed_mps=2.78, braking_distance_m=5.0, width_m=1.0, height_m=2.0)  # S = 6.31 m


def _step_scene(rng, *, height_m, front_m, n_floor, n_top, sigma=0.005, far_m=9.0,
                near_m=1.5, floor_end_m=None, half_width_m=2.0):
    """The floor from ``near_m`` to ``floor_end_m`` (default the step's front;
    a plain floor gives points only near), then the step's level top out to
    ``far_m`` across the whole view (no floor beyond or beside it)."""
    end = front_m if floor_end_m is None else floor_end_m
    floor = np.column_stack([rng.uniform(near_m, end, n_floor),
                             rng.uniform(-half_width_m, half_width_m, n_floor),
                             rng.normal(0, sigma, n_floor)])
    top = np.column_stack([rng.uniform(front_m, far_m, n_top),
                           rng.uniform(-half_width_m, half_width_m, n_top),
                           height_m + rng.normal(0, sigma, n_top)])
    return np.vstack([floor, top])


def _decide(pts, seed):
    return bumper_decision(PointCloud(pts, ORIGIN), AGV, detector_latency_s=0.05,
                           frame_rate_hz=30.0, rng=np.random.default_rng(seed))[0]


@pytest.mark.parametrize("height_m, front_m", [(0.06, 4.0), (0.06, 5.0), (0.08, 4.0),
                                               (0.08, 5.0)])
@pytest.mark.parametrize("seed", [0, 1])
def test_a_step_covering_the_rest_of_the_view_is_an_obstacle(height_m, front_m, seed):
    # before: a plane tilted up 0.5–0.9° held the near floor and the step's top
    # (its inliers anchored by the near floor), and the step vanished: CLEAR
    rng = np.random.default_rng(seed)
    pts = _step_scene(rng, height_m=height_m, front_m=front_m, n_floor=1500, n_top=3000)
    plane, _ = fit_floor(pts, rng=np.random.default_rng(1), pivot_xy=ORIGIN[:2])
    z_front = -(plane[0] * front_m + plane[3]) / plane[2]
    assert abs(z_front) < 0.01                        # the floor, not bent up onto the step
    d = _decide(pts, seed)
    assert d.decision is Decision.STOP, d.reason
    assert abs(d.nearest_obstacle_m - front_m) < 0.1


def test_the_anchor_rule_holds_for_the_plane_returned():
    # 150 floor points, 4000 on an 8 cm step from 3.5 m: the plane through both
    # was judged anchored on a sample (about 47 of its inliers lie where it
    # keeps within 3 cm of the prior, 50 are needed) and returned: CLEAR
    rng = np.random.default_rng(0)
    pts = _step_scene(rng, height_m=0.08, front_m=3.5, n_floor=150, n_top=4000, near_m=1.8,
                      floor_end_m=2.86, far_m=7.0, half_width_m=1.5, sigma=0.003)
    plane, n = fit_floor(pts, rng=np.random.default_rng(0))
    h = height_above(pts, plane)
    inl = np.abs(h) < 0.02
    rise = pts[:, 2] - h                               # the plane's height above the prior
    if np.any(inl & (rise > MAX_OFFSET_M)):
        assert np.count_nonzero(inl & (np.abs(rise) <= MAX_OFFSET_M)) >= 50
    assert _decide(pts, 0).decision is Decision.STOP
