"""A stereo rig measures only where Left and a camera it is matched with both
see (review r1 of issue 12): the coverage rule must not take Left's view alone."""

import numpy as np
import pytest

from bumperlab.bumper.coverage import measured_end_faults, reach_x_m
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.geometry import PointCloud
from bumperlab.scenario import StereoConfig, TrinocularConfig, Vehicle
from bumperlab.sensors import make_sensor
from bumperlab.bumper.settings import BumperSettings, SensorView


def _partner_sees(cam, name, points):
    T = cam.poses[name]
    return cam.camera.in_image((np.asarray(points, float) - T[:3, 3]) @ T[:3, :3])


def test_a_point_only_left_sees_is_not_in_view():
    cam = make_sensor("st", StereoConfig(kind="stereo"))
    # 5 m ahead, in Left's image 10 px from its left edge: disparity f·B/Z = 20 px,
    # so the Right camera sees it 10 px outside its image
    z, u = 5.0, 10.0
    x_opt = (u - cam.camera.cx) / cam.camera.fx * z
    p = cam.poses["left"][:3, :3] @ np.array([x_opt, 0.0, z]) + cam.poses["left"][:3, 3]
    assert not _partner_sees(cam, "right", [p])[0]
    assert not cam.in_view([p])[0]
    # 50 px in: both see it
    x_opt = (50.0 - cam.camera.cx) / cam.camera.fx * z
    q = cam.poses["left"][:3, :3] @ np.array([x_opt, 0.0, z]) + cam.poses["left"][:3, 3]
    assert cam.in_view([q])[0]


@pytest.mark.parametrize("pairs, expected", [("horizontal", False), ("vertical", True),
                                             ("both", True)])
def test_a_trinocular_measures_where_either_pair_matches(pairs, expected):
    cam = make_sensor("tr", TrinocularConfig(kind="trinocular", pairs=pairs))
    z = 5.0
    x_opt = (10.0 - cam.camera.cx) / cam.camera.fx * z      # Left's left edge, mid-height
    p = cam.poses["left"][:3, :3] @ np.array([x_opt, 0.0, z]) + cam.poses["left"][:3, 3]
    assert bool(cam.in_view([p])[0]) is expected


def test_a_stereo_pair_yawed_so_that_only_left_sees_the_paths_edge_stops():
    # yawed 26° right, the path's left edge at the end of the default truck's
    # stop zone (6.31 m) lies in Left's image, beyond the Right's: an obstacle
    # there is never matched. Before: no coverage fault, and a floor-only
    # cloud gave CLEAR.
    from bumperlab.bumper import bumper_decision

    veh = Vehicle()
    cam = make_sensor("st", StereoConfig(kind="stereo", yaw_deg=-26.0))
    S = from_vehicle(veh, detector_latency_s=0.05, frame_rate_hz=30.0)
    vol = DetectionVolume.from_vehicle(veh, stop_length_m=S)
    edge = vol.far_section(x_m=vol.stop_end_x_m)[-5:]          # the path's left edge
    assert np.all(~_partner_sees(cam, "right", edge))
    faults = measured_end_faults(vol, in_view=cam.in_view, floor_height_m=0.0,
                                 reach_x=reach_x_m(cam.origin(), cam.max_range_m),
                                 speed_mps=veh.speed_mps, frame_rate_hz=30.0,
                                 distance=cam.distance_m, min_range_m=cam.min_range_m)
    assert len(faults) == 1 and "outside its field of view" in faults[0]
    rng = np.random.default_rng(0)
    floor = np.column_stack([rng.uniform(2, 12, 5000), rng.uniform(-3, 3, 5000),
                             rng.normal(0, 0.003, 5000)])
    decision, _ = bumper_decision(PointCloud(floor, cam.origin()), veh, detector_latency_s=0.05, frame_rate_hz=30.0, rng=rng, settings=BumperSettings(prior_height_m=0.0), view=SensorView(in_view=cam.in_view, distance=cam.distance_m, min_range_m=cam.min_range_m, range_m=cam.max_range_m))
    assert decision.decision.value == "stop", decision.reason
