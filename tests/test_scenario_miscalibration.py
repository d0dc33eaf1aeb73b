"""The scenario key ``sensors[].miscalibration`` (CONTRACT "Fail-safe keys")."""

import pytest

from bumperlab.errors import ScenarioError
from bumperlab.scenario import load_scenario, parse_scenario, resolved_dict


def _doc(sensor):
    return {"version": 1, "name": "t", "sensors": [sensor]}


def test_good_entries_validate_with_defaults(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("version: 1\nname: t\nsensors:\n  - kind: trinocular\n    miscalibration:\n"
                 "      - {camera: right, pitch_deg: 0.3}\n"
                 "      - {camera: up, roll_deg: -0.1, yaw_deg: 0.2}\n")
    sc = load_scenario(p)
    right, up = sc.sensors[0].miscalibration
    assert (right.camera, right.roll_deg, right.pitch_deg, right.yaw_deg) == ("right", 0, 0.3, 0)
    assert (up.camera, up.roll_deg, up.pitch_deg, up.yaw_deg) == ("up", -0.1, 0, 0.2)
    # written into --out and read back as the same
    again = parse_scenario(resolved_dict(sc))
    assert again.sensors[0].miscalibration == sc.sensors[0].miscalibration
    assert resolved_dict(sc)["sensors"][0]["miscalibration"][0] == {
        "camera": "right", "roll_deg": 0.0, "pitch_deg": 0.3, "yaw_deg": 0.0}
    # none by default; a stereo pair's left and right may be turned
    assert parse_scenario(_doc({"kind": "trinocular"})).sensors[0].miscalibration == ()
    pair = parse_scenario(_doc({"kind": "stereo", "miscalibration": [
        {"camera": "left", "yaw_deg": 10}, {"camera": "right", "roll_deg": -10}]}))
    assert len(pair.sensors[0].miscalibration) == 2


@pytest.mark.parametrize("sensor, expected", [
    ({"kind": "trinocular", "miscalibration": [{"camera": "right"}, {"camera": "right",
                                                                     "roll_deg": 1}]},
     "sensors[0].miscalibration: camera(s) right named more than once"),
    ({"kind": "stereo", "miscalibration": [{"camera": "up", "yaw_deg": 0.2}]},
     "sensors[0].miscalibration: this sensor has no camera up; its cameras are left, right"),
    ({"kind": "trinocular", "miscalibration": [{"camera": "up", "yaw_deg": 10.5}]},
     "sensors[0].miscalibration[0].yaw_deg: must be less than or equal to 10"),
    ({"kind": "trinocular", "miscalibration": [{"camera": "up", "pitch_deg": -45}]},
     "sensors[0].miscalibration[0].pitch_deg: must be greater than or equal to -10"),
    ({"kind": "trinocular", "miscalibration": [{"camera": "middle"}]},
     "sensors[0].miscalibration[0].camera: must be one of 'right', 'up' or 'left'"),
    ({"kind": "trinocular", "miscalibration": [{"pitch_deg": 0.3}]},
     "sensors[0].miscalibration[0].camera: required key is missing"),
    ({"kind": "trinocular", "miscalibration": [{"camera": "up", "pitch": 0.3}]},
     "sensors[0].miscalibration[0].pitch: unknown key"),
    ({"kind": "trinocular", "miscalibration": [{"camera": "up", "roll_deg": "0.3"}]},
     "sensors[0].miscalibration[0].roll_deg: must be a valid number"),
    ({"kind": "trinocular", "miscalibration": [{"camera": "up", "roll_deg": float("nan")}]},
     "sensors[0].miscalibration[0].roll_deg: must be a finite number"),
    ({"kind": "trinocular", "miscalibration": {"camera": "up"}},
     "sensors[0].miscalibration: must be a list of entries"),
    ({"kind": "kinect", "miscalibration": [{"camera": "right"}]},
     "sensors[0].miscalibration: unknown key"),
])
def test_bad_entries_are_refused_naming_the_key(sensor, expected):
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(_doc(sensor), "s.yaml")
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith("s.yaml: ") and expected in msg, msg
