"""CLI: bad input → exit 2, one line on stderr, no traceback, nothing written."""

import subprocess
import sys

import pytest

from test_scenario import BAD  # noqa: E402  (tests/ is on sys.path via conftest)


def _bumperlab(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=120)


@pytest.mark.parametrize("command", ["render", "detect", "run"])
@pytest.mark.parametrize("case", ["broken-yaml", "zero-baseline", "unknown-kind", "nan-distance"])
def test_bad_scenario_exit_2_nothing_written(tmp_path, command, case):
    text, expected = BAD[case]
    p = tmp_path / "bad.yaml"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    out = tmp_path / "out"
    r = _bumperlab(command, p, "--out", out)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert str(p) in lines[0] and expected in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["bad.yaml"]


def test_validate_prints_resolved(tmp_path):
    p = tmp_path / "ok.yaml"
    p.write_text("version: 1\nname: ok\nsensors: [{kind: tof}]\n")
    r = _bumperlab("validate", p)
    assert r.returncode == 0
    assert "modulation_hz: 20000000.0" in r.stdout


def test_help_for_every_command():
    for cmd in ["render", "detect", "run", "demo", "stereo-eval", "bench", "rigs", "validate"]:
        r = _bumperlab(cmd, "--help")
        assert r.returncode == 0 and "Usage" in r.stdout, cmd


def test_unknown_dataset_exit_2():
    r = _bumperlab("stereo-eval", "--dataset", "kitti")
    assert r.returncode == 2 and "unknown dataset" in r.stderr


def test_foreign_out_folder_refused(tmp_path):
    p = tmp_path / "ok.yaml"
    p.write_text("version: 1\nname: ok\nsensors: [{kind: lidar2d}]\n")
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("precious")
    r = _bumperlab("render", p, "--out", foreign)
    assert r.returncode == 2 and "did not write" in r.stderr
    assert [x.name for x in foreign.iterdir()] == ["thesis.tex"]


@pytest.mark.parametrize("case", ["vehicle-below-floor-margin", "zero-stopping-distance",
                                  "tof-rays", "lidar-step", "kinect-range", "mount-x-far",
                                  "string-seed", "float-resolution", "duplicate-key"])
def test_validate_refuses_with_one_line(tmp_path, case):
    text, expected = BAD[case]
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    r = _bumperlab("validate", p)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"bumperlab: error: {p}: "), r.stderr
    assert expected in lines[0]
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_out_under_a_file_refused(tmp_path):
    p = tmp_path / "ok.yaml"
    p.write_text("version: 1\nname: ok\nsensors: [{kind: tof}]\n")
    r = _bumperlab("run", p, "--out", p / "sub")
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "which is a file" in lines[0] and str(p / "sub") in lines[0]
    assert "Traceback" not in r.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["ok.yaml"]


def test_bad_input_found_while_running_names_the_scenario(tmp_path):
    # valid keys, but at 30 m the ground-truth lidar finds no reflector: only
    # the run can tell, and its message still names the file
    p = tmp_path / "far.yaml"
    p.write_text("version: 1\nname: far\nrig: {distance_m: 30}\n"
                 "sensors: [{kind: tof, resolution: [16, 16], subrays: 1}]\n")
    out = tmp_path / "out"
    r = _bumperlab("run", p, "--out", out)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"bumperlab: error: {p}: "), r.stderr
    assert "no reflector found" in lines[0] and "Traceback" not in r.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["far.yaml"]


def test_sigterm_removes_the_staged_output(tmp_path):
    import signal
    import time

    # a few seconds of rendering, so the signal lands mid-run
    p = tmp_path / "s.yaml"
    p.write_text("version: 1\nname: s\nsensors: [{kind: trinocular}]\nground_truth: exact\n")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "bumperlab.cli", "run", str(p), "--out",
                             str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not list(tmp_path.glob(".out.*.partial")):
            assert proc.poll() is None and time.monotonic() < deadline, "no staged output seen"
            time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert [ln for ln in err.splitlines() if ln.strip()] == ["bumperlab: terminated; nothing written"]
    assert sorted(x.name for x in tmp_path.iterdir()) == ["s.yaml"]
