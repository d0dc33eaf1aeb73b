"""Scenario files: every bad file is refused with one line naming file and key."""

from pathlib import Path

import pytest

from bumperlab.errors import ScenarioError
from bumperlab.scenario import load_scenario, parse_scenario, resolved_dict

EXAMPLES = sorted((Path(__file__).parents[1] / "examples").glob("*.yaml"))

GOOD = """\
version: 1
name: t
sensors:
  - kind: trinocular
"""


def _sensor(spec: str) -> str:
    """GOOD with its one sensor replaced by the flow mapping ``{spec}``."""
    return GOOD.replace("- kind: trinocular", f"- {{{spec}}}")


def _write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_validate(path):
    sc = load_scenario(path)
    assert sc.version == 1 and len(sc.sensors) >= 1


def test_defaults_filled():
    sc = parse_scenario({"version": 1, "name": "t", "sensors": [{"kind": "trinocular"}]})
    d = resolved_dict(sc)
    assert d["seed"] == 0
    assert d["rig"]["model"] == "paper4" and d["rig"]["distance_m"] == 5.0
    assert d["sensors"][0]["baseline_m"] == 0.2 and d["sensors"][0]["focal_px"] == 500.0
    assert d["evaluation"] == {"model": "grid", "occupancy": "item", "cell_m": 0.15,
                               "occupied_fraction": 0.1,
                               "match_radius_m": 0.25}
    assert sc.sensor_name(0) == "trinocular"


BAD = {
    "broken-yaml": ("version: 1\nname: [unclosed\n", "broken YAML"),
    "empty": ("", "empty"),
    "binary": (b"\x89PNG\r\n\x1a\n\x00\x00\x00", "not a text file"),
    "list": ("- 1\n- 2\n", "not a mapping"),
    "wrong-version": (GOOD.replace("version: 1", "version: 2"), "version"),
    "unknown-key": (GOOD + "colour: red\n", "colour: unknown key"),
    "unknown-preset": (GOOD + "environment: {preset: jungle}\n", "environment.preset"),
    "unknown-kind": (GOOD.replace("trinocular", "sonar"), "sensors[0].kind"),
    "negative-distance": (GOOD + "rig: {distance_m: -5}\n", "rig.distance_m"),
    "nan-distance": (GOOD + "rig: {distance_m: .nan}\n", "rig.distance_m: must be a finite"),
    "string-distance": (GOOD + "rig: {distance_m: far}\n", "rig.distance_m"),
    "zero-baseline": (GOOD.replace("- kind: trinocular", "- {kind: trinocular, baseline_m: 0}"),
                      "sensors[0].baseline_m"),
    "no-sensors": ("version: 1\nname: t\nsensors: []\n", "sensors"),
    "missing-sensors": ("version: 1\nname: t\n", "sensors: required"),
    "unknown-sensor-key": (GOOD.replace("- kind: trinocular", "- {kind: kinect, method: dense}"),
                           "sensors[0].method: unknown key"),
    "unknown-rig": (GOOD + "rig: {model: paper9}\n", "rig.model"),
    "path-in-name": (GOOD.replace("- kind: trinocular", "- {kind: tof, name: ../../evil}"),
                     "sensors[0].name"),
    "reserved-name": (GOOD.replace("- kind: trinocular", "- {kind: tof, name: results.json}"),
                      "clash with output files"),
    "duplicate-names": ("version: 1\nname: t\nsensors: [{kind: tof}, {kind: tof}]\n", "unique"),
    # a vehicle no stage can bound: no taller than the floor margin, S = 0
    "vehicle-below-floor-margin": (GOOD + "vehicle: {height_m: 0.01}\n",
                                   "vehicle.height_m: must be greater than 0.05"),
    "zero-stopping-distance": (GOOD + "vehicle: {speed_mps: 0, braking_distance_m: 0, "
                               "measuring_error_m: 0, foot_clearance_m: 0}\n",
                               "vehicle: the stopping distance S is 0"),
    # more rays than fit in memory
    "trinocular-rays": (_sensor("kind: trinocular, resolution: [4096, 4096], rays_per_pixel: 64"),
                        "sensors[0]: resolution x rays_per_pixel make 1,073,741,824 rays"),
    "tof-rays": (_sensor("kind: tof, resolution: [4096, 4096], subrays: 256"),
                 "sensors[0]: resolution x subrays make"),
    "lidar-step": (_sensor("kind: lidar2d, fov_deg: 360, resolution_deg: 0.001"),
                   "sensors[0].resolution_deg: must be greater than or equal to 0.05"),
    # ranges whose minimum is not below their maximum; counts of the wrong form
    "kinect-range": (_sensor("kind: kinect, min_range_m: 9, max_range_m: 2"),
                     "sensors[0]: min_range_m must be below max_range_m"),
    "kinect-range-beyond-default": (_sensor("kind: kinect, min_range_m: 5"),
                                    "min_range_m must be below max_range_m (got 5.0 and 4.0"),
    "stereo-distances": (_sensor("kind: stereo, min_distance_m: 12"),
                         "sensors[0]: min_distance_m must be below max_distance_m"),
    "kinect-even-window": (_sensor("kind: kinect, window: 8"), "sensors[0].window: must be odd"),
    "rays-not-square": (_sensor("kind: stereo, rays_per_pixel: 3"),
                        "sensors[0].rays_per_pixel: must be a square number"),
    # poses off the truck
    "mount-x-far": (_sensor("kind: tof, mount_x_m: 1e300"), "sensors[0].mount_x_m"),
    "mount-y-far": (_sensor("kind: tof, mount_y_m: -11"), "sensors[0].mount_y_m"),
    "baseline-far": (_sensor("kind: stereo, baseline_m: 1e6"), "sensors[0].baseline_m"),
    # wrong types are refused, not coerced
    "string-seed": (GOOD + 'seed: "3"\n', "seed: must be a valid integer (got '3')"),
    "bool-seed": (GOOD + "seed: true\n", "seed: must be a valid integer (got True)"),
    "float-seed": (GOOD + "seed: 3.0\n", "seed: must be a valid integer (got 3.0)"),
    "string-daylight": (GOOD + 'environment: {daylight: "yes"}\n', "environment.daylight"),
    "string-vignetting": (_sensor('kind: stereo, vignetting: "off"'), "sensors[0].vignetting"),
    "float-resolution": (_sensor("kind: stereo, resolution: [640.0, 480]"),
                         "sensors[0].resolution[0]: must be a valid integer"),
    "set-resolution": (_sensor("kind: stereo, resolution: !!set {640, 480}"),
                       "sensors[0].resolution"),
    "float-version": (GOOD.replace("version: 1", "version: 1.0"), "version: must be a valid integer"),
    "string-version": (GOOD.replace("version: 1", "version: '1'"), "version: must be a valid integer"),
    "number-name": (GOOD.replace("name: t", "name: 12"), "name: must be a valid string"),
    # a key given twice (the second would silently win)
    "duplicate-key": (GOOD + "name: u\n", "line 5, column 1: duplicate key 'name' (first given at line 2)"),
    "duplicate-nested-key": (GOOD + "rig:\n  distance_m: 3\n  distance_m: 4\n",
                             "line 7, column 3: duplicate key 'distance_m' (first given at line 6)"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_refused_with_one_line(tmp_path, case):
    text, expected = BAD[case]
    p = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(str(p))
    assert expected in msg


def test_all_errors_reported_at_once(tmp_path):
    p = _write(tmp_path, GOOD + "rig: {distance_m: -1, yaw_deg: 999}\nfoo: 1\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    msg = str(exc.value)
    assert "rig.distance_m" in msg and "rig.yaw_deg" in msg and "foo: unknown key" in msg


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "nope.yaml")


def test_rig_none_is_allowed():
    sc = parse_scenario({"version": 1, "name": "e", "rig": {"model": "none"},
                         "sensors": [{"kind": "trinocular"}]})
    assert sc.rig.model == "none"


def test_strict_types_still_take_what_yaml_writes(tmp_path):
    # an integer for a number, a list for a tuple, 1e6 as a number (YAML 1.2),
    # true/false as booleans (yes/no are text in YAML 1.2: test_yaml12.py),
    # merge keys overriding what they merge
    p = _write(tmp_path, "version: 1\nname: t\nseed: 7\nrig: {distance_m: 4}\n"
                         "environment: {daylight: True}\n"
                         "sensors:\n  - &tof {kind: tof, resolution: [64, 48], modulation_hz: 30e6}\n"
                         "  - {<<: *tof, name: tof2, subrays: 4}\n")
    sc = load_scenario(p)
    assert sc.seed == 7 and sc.rig.distance_m == 4.0 and sc.environment.daylight is True
    assert sc.sensors[0].resolution == (64, 48) and sc.sensors[0].modulation_hz == 30e6
    assert sc.sensors[1].name == "tof2" and sc.sensors[1].subrays == 4
    assert sc.sensors[1].resolution == (64, 48)


def test_validated_vehicle_always_builds_a_detection_volume():
    """The bounds are the detection volume's own: a vehicle just above the
    floor margin, or with only a foot clearance, is accepted and builds one."""
    from bumperlab.bumper.floor import FLOOR_MARGIN_M
    from bumperlab.bumper.stopping import from_vehicle
    from bumperlab.bumper.volume import DetectionVolume
    from bumperlab.scenario import Vehicle

    for v in (Vehicle(height_m=FLOOR_MARGIN_M + 1e-3),
              Vehicle(speed_mps=0, braking_distance_m=0, measuring_error_m=0,
                      foot_clearance_m=1e-3),
              Vehicle(speed_mps=0.1, braking_distance_m=0, measuring_error_m=0,
                      foot_clearance_m=0, truck_reaction_s=0)):
        s = from_vehicle(v, detector_latency_s=0.0, frame_rate_hz=1000.0)
        assert DetectionVolume.from_vehicle(v, stop_length_m=s).stop_length_m > 0


@pytest.mark.parametrize("sensor", [
    {"kind": "trinocular", "resolution": (4096, 4096), "rays_per_pixel": 1},
    {"kind": "tof", "resolution": (1024, 1024), "subrays": 16},
    {"kind": "lidar2d", "fov_deg": 360.0, "resolution_deg": 0.05, "subrays": 64},
], ids=lambda s: s["kind"])
def test_ray_cap_admits_the_largest_sensible_frames(sensor):
    from bumperlab.scenario import MAX_RAYS_PER_CAST

    sc = parse_scenario({"version": 1, "name": "t", "sensors": [sensor]})
    assert 0 < sc.sensors[0].rays_per_cast <= MAX_RAYS_PER_CAST


def test_lidar_beam_count_is_the_scans():
    from bumperlab.scenario import Lidar2dConfig
    from bumperlab.sensors import make_sensor

    for fov, step in ((180.0, 0.5), (360.0, 0.25), (100.0, 1.0)):
        cfg = Lidar2dConfig(kind="lidar2d", fov_deg=fov, resolution_deg=step)
        assert len(make_sensor("l", cfg).angles) == cfg.n_beams


#: CONTRACT's example scenario, its one comment made keys: every key it names
#: must validate as it is spelled there.
CONTRACT_EXAMPLE = """\
version: 1
name: workshop-5m
seed: 3
environment:
  preset: workshop
  wall_texture: brick
  floor_texture: concrete
  illumination: 1.0
  daylight: false
rig:
  model: paper4
  distance_m: 5.0
  lateral_m: 0.0
  yaw_deg: 0.0
  surface: black
sensors:
  - kind: trinocular
    name: trino
    method: sparse-edge
    pairs: both
    baseline_m: 0.25
    resolution: [320, 240]
    height_m: 1.25
    tilt_deg: 2.0
  - kind: kinect
  - kind: tof
  - kind: lidar2d
ground_truth: lidar
evaluation:
  model: grid
  cell_m: 0.15
  occupied_fraction: 0.1
  match_radius_m: 0.25
vehicle:
  speed_mps: 2.78
  braking_distance_m: 5.0
  width_m: 1.0
  height_m: 2.0
"""


def test_contract_example_validates_as_spelled(tmp_path):
    sc = load_scenario(_write(tmp_path, CONTRACT_EXAMPLE))
    t = sc.sensors[0]
    assert (t.name, t.baseline_m, t.resolution, t.mount_height_m, t.tilt_deg) == \
        ("trino", 0.25, (320, 240), 1.25, 2.0)
    assert sc.vehicle.height_m == 2.0 and sc.environment.wall_texture == "brick"
    # CONTRACT's `height_m` is the mount the sensor is built at
    from bumperlab.sensors import make_sensor

    T = make_sensor("trino", t).T_vehicle_sensor
    assert abs(float(T[2, 3]) - 1.25) < 1e-9


def test_sensor_height_key_spellings(tmp_path):
    for key in ("height_m", "mount_height_m"):
        sc = parse_scenario({"version": 1, "name": "t", "sensors": [{"kind": "tof", key: 1.5}]})
        assert sc.sensors[0].mount_height_m == 1.5
        assert resolved_dict(sc)["sensors"][0]["height_m"] == 1.5
        assert "mount_height_m" not in resolved_dict(sc)["sensors"][0]
    p = _write(tmp_path, _sensor("kind: tof, height_m: 1.0, mount_height_m: 1.0"))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert str(exc.value) == (f"{p}: sensors[0]: height_m and mount_height_m are one key (the "
                              "mount's height above the floor, metres) given twice; give "
                              "height_m only")
    p = _write(tmp_path, _sensor("kind: tof, height_m: 6"))
    with pytest.raises(ScenarioError, match=r"sensors\[0\]\.height_m: must be less than or "
                                            r"equal to 5 \(got 6\)"):
        load_scenario(p)


def test_resolved_names_every_sensor_and_reads_back_the_same():
    sc = parse_scenario({"version": 1, "name": "t",
                         "sensors": [{"kind": "trinocular"}, {"kind": "tof", "name": "front"},
                                     {"kind": "lidar2d", "height_m": 0.3}]})
    d = resolved_dict(sc)
    assert [s["name"] for s in d["sensors"]] == ["trinocular", "front", "lidar2d"]
    again = parse_scenario(d)
    assert resolved_dict(again) == d
    assert [again.sensor_name(i) for i in range(3)] == ["trinocular", "front", "lidar2d"]
    assert again.sensors[2].mount_height_m == 0.3


def test_rig_placement_defaults_and_bounds():
    """Defaults: the paper4 rig, black, face-on 5 m ahead on the axis; the
    distance must exceed 0.3 m (and be at most 30 m), the yaw lie in ±180°."""
    from bumperlab.scenario import RigPlacement

    assert RigPlacement().model_dump() == {"model": "paper4", "distance_m": 5.0,
                                           "lateral_m": 0.0, "yaw_deg": 0.0,
                                           "surface": "black"}
    base = {"version": 1, "name": "r", "sensors": [{"kind": "tof"}]}
    rig = parse_scenario({**base, "rig": {"distance_m": 0.31, "lateral_m": -0.4, "yaw_deg": 30,
                                          "surface": "white"}}).rig
    assert isinstance(rig, RigPlacement)
    assert (rig.distance_m, rig.lateral_m, rig.yaw_deg, rig.surface) == (0.31, -0.4, 30.0, "white")
    assert parse_scenario({**base, "rig": {"distance_m": 30}}).rig.distance_m == 30.0
    for key, value, rule in (("distance_m", 0.3, "greater than 0.3"),
                             ("distance_m", 30.5, "less than or equal to 30"),
                             ("yaw_deg", -181, "greater than or equal to -180")):
        with pytest.raises(ScenarioError, match=rf"rig\.{key}: must be {rule}"):
            parse_scenario({**base, "rig": {key: value}})
