"""Drop-offs: missing floor in the path (bumperlab.bumper.floor_gap) on synthetic clouds."""

import re

import numpy as np
import pytest

from bumperlab.bumper.decision import Decision
from bumperlab.bumper.floor import prior_plane
from bumperlab.bumper.floor_gap import floor_crossings, floor_gap
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.geometry import PointCloud
from bumperlab.scenario import Vehicle
from bumperlab.bumper.settings import BumperSettings, SensorView

#: A camera 0.9 m above the floor at the front, as the trinocular rig's Left camera.
ORIGIN = np.array([0.0, 0.0, 0.9])
#: The trinocular sensor's nominal timing (bumperlab.pipeline.NOMINAL_TIMING).
LATENCY_S, RATE_HZ = 0.05, 30.0


def _decide(points, seed=0):
    from bumperlab.bumper import bumper_decision

    return bumper_decision(PointCloud(np.asarray(points, float), ORIGIN), Vehicle(),
                           detector_latency_s=LATENCY_S, frame_rate_hz=RATE_HZ,
                           rng=np.random.default_rng(seed))[0]


def _floor(rng, n, x, y=(-1.2, 1.2), sigma=0.005):
    return np.column_stack([rng.uniform(*x, n), rng.uniform(*y, n), rng.normal(0.0, sigma, n)])


def _beyond_edge(rng, n, *, edge_x, far_x, depth=1.2, y=(-1.2, 1.2)):
    """What a camera at ORIGIN sees past a dock edge: the lower ground ``depth``
    below, on rays that cross the floor plane between ``edge_x`` and ``far_x``."""
    crossing = np.column_stack([rng.uniform(edge_x, far_x, n), rng.uniform(*y, n), np.zeros(n)])
    t = (ORIGIN[2] + depth) / ORIGIN[2]           # from the origin, past the crossing
    return ORIGIN + t * (crossing - ORIGIN)


def test_a_drop_at_3_m_stops_the_default_vehicle():
    """The floor seen from 1.9 m to the edge at 3 m, the lower ground 1.2 m
    down beyond it (seen at 7-10 m, what a 10 m stereo range leaves): STOP,
    the reason names the drop-off near 3 m. On baafd19 this was CLEAR (the
    400 low points, fewer than the floor's, were dropped as reflections)."""
    rng = np.random.default_rng(1)
    pts = np.vstack([_floor(rng, 2000, (1.9, 3.0)), _beyond_edge(rng, 400, edge_x=3.0,
                                                                   far_x=4.3)])
    d = _decide(pts)
    assert d.decision is Decision.STOP
    assert "drop-off at x ≈ 3.0" in d.reason and "stop zone" in d.reason
    assert d.nearest_obstacle_m == pytest.approx(3.0, abs=0.1)


def test_a_drop_in_the_slow_zone_slows():
    """The edge at 8 m: beyond the stop zone (6.31 m), in the slow zone: SLOW."""
    rng = np.random.default_rng(2)
    pts = np.vstack([_floor(rng, 4000, (1.9, 8.0)), _beyond_edge(rng, 300, edge_x=8.0,
                                                                   far_x=9.0)])
    d = _decide(pts)
    assert d.decision is Decision.SLOW
    assert "drop-off at x ≈ 8.0" in d.reason and "slow zone" in d.reason


def test_mirror_images_of_the_walls_are_no_drop():
    """A glossy floor seen only near the truck (1.9-2.5 m) mirrors the walls
    beside the path (y = ±1.45 m, up to 2.8 m): their images lie below the
    floor, on rays that cross it inside the path beyond where the floor is
    seen, across 4 of its 6 strips. Each image's mirror position (the wall) is
    in the cloud: no drop, CLEAR. The same images without the walls seen are
    evidence of a hole: STOP (baafd19: CLEAR)."""
    rng = np.random.default_rng(3)
    n = 3000
    walls = np.column_stack([rng.uniform(3.0, 12.0, n), rng.choice([-1.45, 1.45], n),
                             rng.uniform(0.0, 2.8, n)])
    images = walls * [1.0, 1.0, -1.0] + rng.normal(0.0, 0.02, walls.shape)
    floor = _floor(rng, 4000, (1.9, 2.5))
    assert _decide(np.vstack([floor, walls, images])).decision is Decision.CLEAR
    d = _decide(np.vstack([floor, images]))
    assert d.decision is Decision.STOP and "floor missing/drop-off" in d.reason


def test_reflections_over_a_seen_floor_are_no_drop():
    """Low points whose own mirror position was not matched (lamps, a plain
    ceiling) but over a floor that is seen where their rays cross it (the
    corridor's tiles): no drop."""
    rng = np.random.default_rng(4)
    image = _beyond_edge(rng, 600, edge_x=2.0, far_x=3.5, depth=2.7)
    pts = np.vstack([_floor(rng, 6000, (1.9, 6.0)), image])
    assert _decide(pts).decision is Decision.CLEAR


def test_no_floor_points_on_a_plain_floor_is_no_drop():
    """Stereo on a plain floor: no floor point in the path at all, only the
    walls beside it and a far wall across it. No evidence of a hole: CLEAR."""
    rng = np.random.default_rng(5)
    walls = np.column_stack([rng.uniform(2.0, 12.0, 3000), rng.choice([-1.45, 1.45], 3000),
                             rng.uniform(0.0, 2.8, 3000)])
    far = np.column_stack([np.full(1000, 14.0), rng.uniform(-1.4, 1.4, 1000),
                           rng.uniform(0.0, 2.8, 1000)])
    assert _decide(np.vstack([walls, far])).decision is Decision.CLEAR


def test_scattered_mismatches_below_the_floor_are_no_drop():
    """40 points scattered below the floor (stereo mismatches) in one strip of
    the path: no 15 of them at one depth (no lower surface)."""
    rng = np.random.default_rng(6)
    low = np.column_stack([rng.uniform(5.0, 9.0, 40), rng.uniform(0.0, 0.2, 40),
                           rng.uniform(-1.5, -0.4, 40)])
    assert _decide(np.vstack([_floor(rng, 2000, (1.9, 3.5)), low])).decision is Decision.CLEAR


def test_mismatches_across_the_path_at_scattered_depths_are_no_drop():
    """60 mismatches below the floor beyond where it is seen, across the whole
    path (all 6 strips) but at depths from 0.4 to 2.4 m: no lower surface, no
    drop."""
    rng = np.random.default_rng(8)
    low = np.column_stack([rng.uniform(5.0, 9.0, 60), rng.uniform(-1.5, 1.5, 60),
                           rng.uniform(-2.4, -0.4, 60)])
    assert _decide(np.vstack([_floor(rng, 2000, (1.9, 3.5)), low])).decision is Decision.CLEAR


def test_a_drop_seen_along_two_lines_of_the_lower_ground_stops():
    """What the trinocular sees past a corridor's dock edge at 3 m: the lower
    ground 1.2 m down only along two of its edges running along the path (the
    left wall's foot and one tile joint), 40 points each, 6-10 m out: their
    rays cross the floor plane in two narrow lines, 2 of the 6 strips. STOP
    for the drop at 3 m (9490ae0's rule wanted 3 strips: CLEAR)."""
    rng = np.random.default_rng(9)
    lines = []
    for y_ground in (-1.45, 0.3):
        x = rng.uniform(7.0, 9.9, 40)
        lines.append(np.column_stack([x, y_ground + rng.normal(0, 0.01, 40),
                                      -1.2 + rng.normal(0, 0.03, 40)]))
    pts = np.vstack([_floor(rng, 3000, (1.9, 3.0))] + lines)
    d = _decide(pts)
    assert d.decision is Decision.STOP
    assert "drop-off at x ≈ 3." in d.reason
    depth = float(re.search(r"one surface ([0-9.]+) m below", d.reason).group(1))
    assert depth == pytest.approx(1.2, abs=0.05)
    assert 3.0 <= d.nearest_obstacle_m <= 3.3


def test_floor_crossings_lie_where_the_rays_pass_the_floor():
    pts = np.array([[7.0, 0.7, -1.2], [5.0, 0.0, 0.0], [4.0, 0.0, 1.0]])
    c = floor_crossings(pts, pts[:, 2], ORIGIN, prior_plane(0.0))
    np.testing.assert_allclose(c, [[3.0, 0.3, 0.0]], atol=1e-12)


def test_no_gap_without_an_origin_above_the_floor():
    vol = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0)
    rng = np.random.default_rng(7)
    low = _beyond_edge(rng, 300, edge_x=3.0, far_x=4.3)
    assert floor_gap(low, low[:, 2], np.array([0.0, 0.0, -0.5]), prior_plane(0.0), vol) is None
    assert floor_gap(low, low[:, 2], ORIGIN, prior_plane(0.0), vol).decision is Decision.STOP


def _in_view(points):
    """A depth camera at ORIGIN that sees the floor from 2.2 m on (below: out of its view)."""
    p = np.asarray(points, float)
    return (p[:, 0] >= 2.2) & (np.abs(p[:, 1]) <= 0.5 * p[:, 0])


def _depth_decide(points, dense=True, min_points=100):
    from bumperlab.bumper import bumper_decision

    cloud = PointCloud(np.asarray(points, float).reshape(-1, 3), ORIGIN)
    return bumper_decision(cloud, Vehicle(), detector_latency_s=0.033, frame_rate_hz=30.0,
                           rng=np.random.default_rng(0),
                           settings=BumperSettings(min_points=min_points),
                           view=SensorView(range_m=4.0, in_view=_in_view, dense=dense))[0]


def _rows(x, y=(-1.0, 1.0), n_y=60):
    """A depth camera's floor returns: rows of points at the given x."""
    gx, gy = np.meshgrid(np.asarray(x, float), np.linspace(*y, n_y), indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])


def test_a_depth_camera_with_no_return_beyond_the_edge_stops():
    """Kinect-like (range 4 m): floor returns every 2 cm from 2.2 m to the edge
    at 3 m, none beyond, where its rays must meet the floor: STOP, 'no return'.
    The same cloud from a sensor that is not dense (stereo) is only judged by
    its range (SLOW: 4 m does not reach the stop zone's end)."""
    pts = _rows(np.arange(2.2, 3.0, 0.02))
    d = _depth_decide(pts, dense=True)
    assert d.decision is Decision.STOP and "drop-off at x ≈ 3.0" in d.reason
    assert "no return from the floor" in d.reason
    d = _depth_decide(pts, dense=False)
    assert d.decision is Decision.SLOW and "sensor range" in d.reason


def test_a_depth_camera_seeing_its_floor_or_none_at_all_is_no_drop():
    """Returns up to its range (a TOF's rows 0.3 m apart far out): no gap. No
    return at all (a black floor that returns nothing): no evidence either."""
    assert "sensor range" in _depth_decide(_rows(np.arange(2.2, 3.9, 0.02)), dense=True).reason
    far = np.concatenate([np.arange(2.2, 3.0, 0.05), np.arange(3.0, 3.9, 0.3)])
    assert "sensor range" in _depth_decide(_rows(far), dense=True).reason
    assert "sensor range" in _depth_decide(np.zeros((0, 3)), dense=True, min_points=0).reason
