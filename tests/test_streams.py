"""Each sensor's random streams are keyed by its name, not its position
(issue 12, low item): inserting a sensor before another leaves the other's
numbers as they were; the same seed gives the same bytes."""

import numpy as np

from bumperlab import pipeline
from bumperlab.scenario import parse_scenario

TOF = {"kind": "tof", "name": "front", "resolution": [44, 36], "subrays": 1}
LIDAR = {"kind": "lidar2d", "name": "low", "subrays": 1}


def _scenario(sensors):
    return parse_scenario({"version": 1, "name": "s", "seed": 11,
                           "rig": {"model": "paper4", "distance_m": 3.0},
                           "sensors": sensors, "ground_truth": "exact"})


def test_inserting_a_sensor_before_another_keeps_its_noise():
    alone = pipeline.capture_all(pipeline.build(_scenario([TOF])))["front"].capture
    again = pipeline.capture_all(pipeline.build(_scenario([TOF])))["front"].capture
    after = pipeline.capture_all(pipeline.build(_scenario([LIDAR, TOF])))["front"].capture
    assert again.depth.tobytes() == alone.depth.tobytes()          # same seed, same bytes
    assert after.depth.tobytes() == alone.depth.tobytes()
    assert after.intensity.tobytes() == alone.intensity.tobytes()
    # and the noise is there to be kept: another seed changes it
    other = parse_scenario({**_scenario([TOF]).model_dump(mode="json", by_alias=True),
                            "seed": 12})
    moved = pipeline.capture_all(pipeline.build(other))["front"].capture
    assert not np.array_equal(np.nan_to_num(moved.depth), np.nan_to_num(alone.depth))


def test_results_of_a_sensor_do_not_depend_on_the_sensors_before_it():
    res1, _, _ = pipeline.evaluate(_scenario([TOF]))
    res2, _, _ = pipeline.evaluate(_scenario([LIDAR, TOF]))
    a, b = res1["sensors"]["front"], res2["sensors"]["front"]
    assert a["points"] == b["points"] and a["objects"] == b["objects"]
    assert a["bumper"] == b["bumper"]


def test_sensor_key_is_a_stable_hash_of_the_name():
    # fixed numbers: the same on every run and machine (Python's hash() is salted)
    assert pipeline.sensor_key("trinocular") == 13911815756023141944   # sha256[:8], little
    assert pipeline.sensor_key("a") != pipeline.sensor_key("b")
