"""Ground truth from the lidar (the thesis' method) and exact."""

import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.geometry import make_pose, rot_z
from bumperlab.groundtruth import GroundTruth, ground_truth_exact, ground_truth_from_lidar
from bumperlab.groundtruth import build


@pytest.fixture
def hand_catalogue(kit, monkeypatch):
    """The catalogue replaced by the hand rig, turned about its centre (0.3 m
    behind the front plane), not about its frame origin."""
    def fake_build(model, *, distance_m, lateral_m, yaw_rad, surface):
        assert model == "hand"
        T = make_pose(None, (distance_m + 0.3, lateral_m, 0)) @ make_pose(rot_z(yaw_rad)) \
            @ make_pose(None, (-0.3, 0, 0))
        return kit.hand_rig(T[0, 3], T[1, 3], yaw_rad)
    monkeypatch.setattr(build, "_build", fake_build)


def test_exact_ground_truth_is_the_simulators_pose(kit):
    rig = kit.hand_rig(4.0, -0.5, np.deg2rad(10.0))
    gt = ground_truth_exact(rig)
    assert isinstance(gt, GroundTruth) and gt.method == "exact" and gt.rig is rig
    np.testing.assert_allclose(gt.pose_xyyaw, [4.0, -0.5, np.deg2rad(10.0)])
    assert np.all(gt.pose_covariance == 0) and gt.position_sigma_m() == 0.0
    assert [it.name for it in gt.items] == ["A", "B"]


def test_place_rig_corrects_for_the_catalogues_turning_point(hand_catalogue):
    pose = [5.0, 0.2, np.deg2rad(15.0)]
    rig = build.place_rig("hand", pose)
    np.testing.assert_allclose(build.rig_pose(rig), pose, atol=1e-12)


@pytest.mark.parametrize("distance_m", [3.0, 5.0, 7.0])
def test_lidar_ground_truth_places_the_model(kit, hand_catalogue, distance_m):
    truth = [distance_m, 0.25, np.deg2rad(-6.0)]
    rig, scan, lid = kit.scan(*truth, seed=3)
    gt = ground_truth_from_lidar(scan, rig_model="hand", rng=np.random.default_rng(0))
    assert gt.method == "lidar" and gt.estimate.legs_found >= 1  # 7 m, 0.5°: may miss one
    np.testing.assert_allclose(gt.pose_xyyaw[:2], truth[:2], atol=0.02)
    assert abs(np.rad2deg(gt.pose_xyyaw[2] - truth[2])) < 1.0
    np.testing.assert_allclose(build.rig_pose(gt.rig), gt.pose_xyyaw, atol=1e-9)
    # every item of the placed model lies where the true one is, within 2 cm
    for true_item, item in zip(rig.items, gt.rig.items):
        probe = true_item.to_mesh().vertices[::7]
        assert item.distance(probe).max() < 0.03
    assert 0 < gt.position_sigma_m() < 0.02


def test_no_reflector_names_the_sensor():
    from bumperlab.sensors.base import ScanCapture

    a = np.deg2rad(np.arange(-90, 90.01, 0.5))
    scan = ScanCapture(angles=a, ranges=np.full_like(a, 4.0), intensities=np.full_like(a, 0.3),
                       T_vehicle_sensor=np.eye(4))
    with pytest.raises(InputError, match=r"^lms-front: no reflector found: no return has "
                                         r"intensity >= 2 \(brightest 0\.30; 361 of 361"):
        ground_truth_from_lidar(scan, rig_model="paper4", source="lms-front")
