"""The ground truth judges a drive and never steers it: sensors and bumper see
the scene, their own noise and the odometry only."""

import numpy as np
import yaml

import bumperlab.drive.loop as loop
from bumperlab.drive.truth import PathSurfaces
from bumperlab.scenario import Motion, parse_scenario, resolved_dict
from bumperlab.sensors.lidar2d import Lidar2D
from bumperlab.world.scene import Scene

from drive.test_drive_cli import TOWARD_RIG

SHORT = TOWARD_RIG.replace("duration_s: 20.0", "duration_s: 2.0")
TRUTH_KEYS = {"truth_nearest_m"}


def _steering(doc):
    """What the bumper and the truck did, frame by frame (no truth in it)."""
    return [{k: v for k, v in f.items() if k not in TRUTH_KEYS} for f in doc["frames"]]


def test_the_drive_is_the_same_without_any_ground_truth(monkeypatch):
    scenario = parse_scenario(yaml.safe_load(SHORT), "s.yaml")
    seen = []
    real_capture = Lidar2D.capture

    def capture(self, scene, rng, **kwargs):
        # the scene, a noise stream and where the truck stands: nothing else
        seen.append((type(scene), type(rng), tuple(sorted(kwargs))))
        return real_capture(self, scene, rng, **kwargs)

    monkeypatch.setattr(Lidar2D, "capture", capture)
    with_truth = loop.drive(scenario).document
    monkeypatch.setattr(loop, "path_surfaces", lambda *a, **k: PathSurfaces(None, None))
    without = loop.drive(scenario).document
    assert _steering(with_truth) == _steering(without)
    assert {f["truth_nearest_m"] for f in without["frames"]} == {None}
    assert all(f["truth_nearest_m"] is not None for f in with_truth["frames"])
    assert set(seen) == {(Scene, np.random.Generator, ("T_world_vehicle",))}


def test_without_a_motion_block_nothing_changes():
    still = parse_scenario(yaml.safe_load(SHORT.replace(SHORT.splitlines()[-1], "")), "s.yaml")
    assert still.motion is None and "motion" not in resolved_dict(still)
    moving = parse_scenario(yaml.safe_load(SHORT), "s.yaml")
    resolved = resolved_dict(moving)["motion"]
    assert resolved["slow_speed_mps"] == 0.5 and resolved["auto_restart"] is False
    assert Motion.model_validate(resolved) == moving.motion


def test_the_rig_stands_its_distance_ahead_of_the_start():
    text = SHORT.replace("frame_rate_hz: 5}", "frame_rate_hz: 5, start_m: -2.5}")
    scenario = parse_scenario(yaml.safe_load(text), "s.yaml")
    assert loop.placed(scenario).rig.distance_m == 5.5
    assert loop.placed(parse_scenario(yaml.safe_load(SHORT), "s.yaml")).rig.distance_m == 8.0
