"""CLI: bad input → exit 2, one line on stderr, no traceback, nothing written."""

import subprocess
import sys
from pathlib import Path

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
    for cmd in ["render", "detect", "run", "drive", "demo", "stereo-eval", "bench", "rigs",
                "validate"]:
        r = _bumperlab(cmd, "--help")
        assert r.returncode == 0 and "Usage" in r.stdout, cmd


def test_unknown_dataset_exit_2():
    r = _bumperlab("stereo-eval", "--dataset", "kitti")
    assert r.returncode == 2 and "kitti: not a folder (--dataset: 'motorcycle' or a " in r.stderr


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


# -- an --out that cannot be written: bad input, for every command with --out ----

def _one_line(r):
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    return lines[0]


@pytest.mark.parametrize("command", ["render", "detect", "run", "demo"])
def test_out_in_a_folder_that_takes_no_folders_is_bad_input(tmp_path, command):
    # /proc takes no new folder, for root either (whom permission bits do not
    # stop); bumperlab runs on Linux, where /proc is always there
    assert Path("/proc/self").is_dir()
    p = tmp_path / "ok.yaml"
    p.write_text("version: 1\nname: ok\nsensors: [{kind: tof}]\n")
    for out in ("/proc/x", "/proc/bumperlab-a/b"):
        args = [command, "--quick"] if command == "demo" else [command, p]
        r = _bumperlab(*args, "--out", out)
        assert r.returncode == 2, r.stderr
        line = _one_line(r)
        assert line.startswith(f"bumperlab: error: {out}: --out cannot be written: "), line
        assert "/proc" in line.removeprefix(f"bumperlab: error: {out}:")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["ok.yaml"]


def test_out_the_root_folder_is_bad_input(tmp_path):
    p = tmp_path / "ok.yaml"
    p.write_text("version: 1\nname: ok\nsensors: [{kind: tof}]\n")
    r = _bumperlab("run", p, "--out", "/")
    assert r.returncode == 2, r.stderr
    assert _one_line(r) == ("bumperlab: error: /: --out cannot be the root folder; "
                            "give a folder inside it")


# -- usage errors: one line naming the command, status 2 -------------------------

COMMANDS = ["render", "detect", "run", "demo", "stereo-eval", "bench", "rigs", "validate"]


@pytest.mark.parametrize("args, line", [
    (["run"], "bumperlab run: missing argument SCENARIO.yaml (see bumperlab run --help)"),
    (["render"], "bumperlab render: missing argument SCENARIO.yaml (see bumperlab render --help)"),
    (["detect"], "bumperlab detect: missing argument SCENARIO.yaml (see bumperlab detect --help)"),
    (["validate"],
     "bumperlab validate: missing argument SCENARIO.yaml (see bumperlab validate --help)"),
    (["run", "x.yaml"], "bumperlab run: missing option --out DIR (see bumperlab run --help)"),
    (["validate", "x.yaml", "--out", "y"],
     "bumperlab validate: no such option --out (see bumperlab validate --help)"),
    (["bench", "--jsn"],
     "bumperlab bench: no such option --jsn (did you mean --json?) (see bumperlab bench --help)"),
    (["demo", "--out"],
     "bumperlab demo: option '--out' requires an argument (see bumperlab demo --help)"),
    (["rigs", "extra"],
     "bumperlab rigs: got unexpected extra argument(s) (extra) (see bumperlab rigs --help)"),
    (["stereo-eval", "--json=3"], "bumperlab stereo-eval: option '--json' does not take a "
                                  "value (see bumperlab stereo-eval --help)"),
    (["fly"], "bumperlab: no such command 'fly' (see bumperlab --help)"),
])
def test_usage_error_is_one_line(args, line):
    r = _bumperlab(*args)
    assert r.returncode == 2, r.stderr
    assert r.stderr.splitlines() == [line]
    assert r.stdout == ""


@pytest.mark.parametrize("command", COMMANDS)
def test_unknown_option_is_one_line_for_every_command(command):
    r = _bumperlab(command, "--frobnicate")
    assert r.returncode == 2, r.stderr
    assert r.stderr.splitlines() == [f"bumperlab {command}: no such option --frobnicate "
                                     f"(see bumperlab {command} --help)"]
    assert "╭" not in r.stderr and r.stdout == ""


def test_no_command_prints_the_help():
    r = _bumperlab()
    assert r.returncode == 2
    assert "Usage: bumperlab" in r.stdout and "validate" in r.stdout


# -- bench: the benchmarks are in the package ------------------------------------

def test_bench_scripts_are_the_packages_benchmarks():
    import importlib.util

    from bumperlab.campaign import bench

    root = Path(__file__).resolve().parents[2] / "benchmarks"
    for script, fn in (("bench_stereo", "bench_trinocular"), ("bench_render", "bench_render"),
                       ("bench_depth", "bench_depth")):
        spec = importlib.util.spec_from_file_location(f"_{script}", root / f"{script}.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        assert getattr(mod, fn) is getattr(bench, fn), script


def test_bench_names_each_figures_scene():
    from bumperlab.campaign.bench import merge_benchmarks

    trino = {"trinocular_frame_ms": 10.0, "opencv_bm_pair_ms": 5.0, "ratio": 2.0,
             "resolution": [640, 480], "num_disparities": 112, "threads": 1,
             "frame_stages_ms": {"total": 10.0}, "repeats": 25, "scene": "paper4 at 5 m"}
    render = {"frame_ms": 1500.0, "frame_cpu_ms": 1400.0, "split_ms": {}, "resolution": [320, 240],
              "repeats": 3, "scene": "paper4 at 5 m, plain"}
    depth = {"kinect_frame_ms": 400.0, "kinect_valid": 0.2, "tof_frame_ms": 100.0,
             "tof_valid": 0.9, "repeats": 3, "scene": "paper4 at 3 m"}
    out = merge_benchmarks({"trinocular": trino, "render": render, "depth": depth})
    assert out["resolution"] == [640, 480] and out["render_resolution"] == [320, 240]
    assert out["scenes"]["trinocular_frame_ms"] == out["scenes"]["opencv_bm_pair_ms"] \
        == "paper4 at 5 m"
    assert out["scenes"]["frame_ms"] == "paper4 at 5 m, plain"
    assert out["scenes"]["kinect_frame_ms"] == out["scenes"]["tof_frame_ms"] == "paper4 at 3 m"
    assert out["repeats"]["trinocular_frame_ms"] == 25 and out["repeats"]["tof_frame_ms"] == 3
    assert out["scene"] == ("trinocular_frame_ms, opencv_bm_pair_ms, ratio, frame_stages_ms: "
                            "paper4 at 5 m; frame_ms, frame_cpu_ms, split_ms: paper4 at 5 m, "
                            "plain; kinect_frame_ms, kinect_valid, tof_frame_ms, tof_valid: "
                            "paper4 at 3 m")


def test_bench_scenes_are_the_ones_rendered(monkeypatch):
    # the scene strings come from the scenes each benchmark builds
    from bumperlab.campaign import bench

    import bumperlab.rig.catalogue as catalogue

    built, real = [], catalogue.build_rig

    def build_rig(model, **kw):
        built.append((model, kw["distance_m"]))
        return real(model, **kw)

    monkeypatch.setattr(catalogue, "build_rig", build_rig)
    cap = bench._rendered_capture()
    assert built == [("paper4", bench.TRINOCULAR_DISTANCE_M)] and "left" in cap.images
    assert bench.TRINOCULAR_DISTANCE_M == 5.0 and bench.DEPTH_DISTANCE_M == 3.0
