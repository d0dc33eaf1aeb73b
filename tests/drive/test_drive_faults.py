"""A fault STOPs the truck in the frame it appears, whatever the temporal stage says."""

import yaml

import bumperlab.drive.loop as loop
from bumperlab.bumper.decision import BumperDecision, Decision
from bumperlab.scenario import parse_scenario
from bumperlab.sensors.lidar2d import Lidar2D

from drive.test_drive_cli import TOWARD_RIG

SHORT = TOWARD_RIG.replace("duration_s: 20.0", "duration_s: 1.0")


def test_a_frozen_sensor_stops_in_the_same_frame_even_if_the_filter_says_clear(monkeypatch):
    everything_clear = BumperDecision(Decision.CLEAR, None, 0, "a filter that sees nothing")
    monkeypatch.setattr(loop, "temporal_stage", lambda frame, memory, sensor=None: (everything_clear, memory))
    first = {}
    real_capture = Lidar2D.capture

    def stuck(self, scene, rng, **kwargs):
        # a stuck driver: the first scan again and again (timestamps advance)
        if "scan" not in first:
            first["scan"] = real_capture(self, scene, rng, **kwargs)
        return first["scan"]

    monkeypatch.setattr(Lidar2D, "capture", stuck)
    doc = loop.drive(parse_scenario(yaml.safe_load(SHORT), "s.yaml")).document
    frames = doc["frames"]
    # frame 0: the lidar's own SLOW (its plane cannot vouch) survives the filter's CLEAR
    assert frames[0]["decision"] == "slow"
    # frame 1 repeats frame 0: STOP at once, and it stays stopped
    assert frames[1]["decision"] == "stop"
    assert frames[1]["sensors"]["lidar"]["reason"].startswith("sensor fault: frozen")
    assert all(f["decision"] == "stop" for f in frames[1:])
    speeds = [f["speed_mps"] for f in frames]
    assert speeds[-1] < speeds[1] and speeds == sorted(speeds, reverse=True)
