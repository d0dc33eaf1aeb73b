"""Absurd input is bad input: one line, exit 2, nothing written, never a hang
(issue 12, the low items)."""

import os
import subprocess
import sys

import pytest

from bumperlab.errors import ScenarioError
from bumperlab.scenario import parse_scenario

OK = "version: 1\nname: ok\nsensors: [{kind: lidar2d, subrays: 1}]\nground_truth: exact\n"


def _bumperlab(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def _one_line(r):
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr[-2000:]
    return lines[0]


def test_deep_nesting_is_one_line(tmp_path):
    p = tmp_path / "deep.yaml"
    p.write_text(OK + "rig: " + "[" * 1000 + "]" * 1000 + "\n")
    line = _one_line(_bumperlab("validate", p))
    assert line == (f"bumperlab: error: {p}: broken YAML at line 5, column 69: nested deeper "
                    "than 64 levels of lists and mappings")
    p.write_text(OK + "rig: " + "{a: " * 1000 + "1" + "}" * 1000 + "\n")
    assert "nested deeper than 64 levels" in _one_line(_bumperlab("validate", p))


@pytest.mark.parametrize("kind", ["loop", "long"])
def test_a_symlink_loop_or_an_over_long_out_is_one_line(tmp_path, kind):
    p = tmp_path / "ok.yaml"
    p.write_text(OK)
    if kind == "loop":
        os.symlink(tmp_path / "b", tmp_path / "a")
        os.symlink(tmp_path / "a", tmp_path / "b")
        out, why = tmp_path / "a" / "out", "Too many levels of symbolic links"
    else:
        out, why = tmp_path / ("x" * 300) / "out", "File name too long"
    line = _one_line(_bumperlab("run", p, "--out", out))
    assert line.startswith("bumperlab: error: ") and f"--out cannot be used ({why})" in line
    assert sorted(x.name for x in tmp_path.iterdir()) == sorted(
        ["ok.yaml"] + (["a", "b"] if kind == "loop" else []))


@pytest.mark.parametrize("text, message", [
    ("vehicle: {truck_reaction_s: 1e308}",
     "vehicle.truck_reaction_s: must be less than or equal to 10 (got 1e+308)"),
    ("vehicle: {measuring_error_m: 1e308}", "vehicle.measuring_error_m: must be less than or "
                                            "equal to 5 (got 1e+308)"),
    ("vehicle: {speed_mps: 20, truck_reaction_s: 10}",
     "vehicle: the stopping distance S is 225.8 m before the sensor's reaction time, more "
     "than the 100 m a truck could need"),
])
def test_absurd_vehicle_values_are_refused_before_the_work(tmp_path, text, message):
    p = tmp_path / "s.yaml"
    p.write_text(OK + text + "\n")
    line = _one_line(_bumperlab("run", p, "--out", tmp_path / "out"))
    assert line.startswith(f"bumperlab: error: {p}: ") and message in line, line
    assert sorted(x.name for x in tmp_path.iterdir()) == ["s.yaml"]


@pytest.mark.parametrize("sensor, key, bound", [
    ("lidar2d", "frame_rate_hz", None), ("trinocular", "focal_px", 20000),
    ("stereo", "exposure", 1000), ("stereo", "gamma", 10), ("stereo", "noise_b", 1e6),
    ("stereo", "max_distance_m", 100), ("kinect", "max_range_m", 100),
    ("tof", "modulation_hz", 1e9), ("tof", "amplitude_threshold", 1),
    ("lidar2d", "max_range_m", 500), ("lidar2d", "range_sigma_m", 1),
    ("lidar2d", "detection_threshold", 1), ("lidar2d", "pulse_length_m", 10)])
def test_every_number_key_has_a_bound_a_truck_could_have(sensor, key, bound):
    # the longest focal length matches only from 8 m on: its disparities from
    # 100 m in to min_distance_m must fit the matchers' 512
    partner = {"min_distance_m": 8.0} if key == "focal_px" else {}

    def parse(value):
        return parse_scenario({"version": 1, "name": "t",
                               "sensors": [{"kind": sensor, key: value, **partner}]})

    with pytest.raises(ScenarioError) as exc:
        parse(1e-300 if bound is None else 1e300)
    side = "greater than or equal to 0.1" if bound is None else "less than or equal to "
    assert f"sensors[0].{key}: must be {side}" in str(exc.value), str(exc.value)
    if key in ("max_range_m", "max_distance_m"):
        return                              # its minimum is the bound's partner
    assert getattr(parse(0.1 if bound is None else bound).sensors[0], key) == \
        (0.1 if bound is None else bound)   # the bound itself is taken


def test_a_bad_value_is_shown_cut_to_80_characters():
    big = "x" * 10_000_000
    with pytest.raises(ScenarioError) as exc:
        parse_scenario({"version": 1, "name": "t", "sensors": [{"kind": "tof"}],
                        "rig": {"model": big}, big: 1})
    msg = str(exc.value)
    assert len(msg) < 600, len(msg)
    assert "rig.model: must be one of 'paper4', " in msg
    assert f"(got '{'x' * 79}... (10,000,002 characters))" in msg
    assert f"{'x' * 80}... (10,000,000 characters): unknown key" in msg


def test_a_long_bad_value_in_a_file_is_cut_through_the_cli(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(OK + f"rig: {{model: {'y' * 900_000}}}\n")
    line = _one_line(_bumperlab("validate", p))
    assert len(line) < 400 and line.endswith("... (900,002 characters))"), line[:400]


def test_dev_zero_and_a_fifo_are_refused_at_once(tmp_path):
    line = _one_line(_bumperlab("validate", "/dev/zero", timeout=30))
    assert line == ("bumperlab: error: /dev/zero: cannot read the file (a device, not a "
                    "regular file); expected a YAML scenario")
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    line = _one_line(_bumperlab("validate", fifo, timeout=30))
    assert line == (f"bumperlab: error: {fifo}: cannot read the file (a FIFO, not a regular "
                    "file); expected a YAML scenario")
    line = _one_line(_bumperlab("run", fifo, "--out", tmp_path / "out", timeout=30))
    assert "a FIFO, not a regular file" in line
    assert sorted(x.name for x in tmp_path.iterdir()) == ["fifo.yaml"]


def test_a_scenario_larger_than_1_mb_is_refused(tmp_path):
    p = tmp_path / "big.yaml"
    p.write_text(OK + "# padding\n" * 110_000)
    line = _one_line(_bumperlab("validate", p))
    assert line == (f"bumperlab: error: {p}: the file is larger than 1,048,576 bytes; "
                    "expected a YAML scenario")
