"""Adding a stereo method is one module and one registration (CONTRIBUTING.md).

The toy method of ``tests/toy_plugin/bumperlab_toy.py`` (OpenCV's block
matcher, a few lines) is registered once and then runs through
``bumperlab run`` (and the campaign summary of its results), through
``bumperlab stereo-eval``, and as a plugin found through its entry point.
"""

import importlib.util
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bumperlab
from bumperlab import cli
from bumperlab.campaign.summary import summarise_results
from bumperlab.registry import STEREO_METHODS
from bumperlab.stereo import Method, match_pair, per_pair, register_method

TOY_DIR = Path(__file__).parents[1] / "toy_plugin"
SRC = Path(bumperlab.__file__).parents[1]

SCENARIO = """version: 1
name: toy-method
seed: 3
environment: {preset: workshop}
rig: {model: paper4, distance_m: 3.0}
sensors:
  - {kind: trinocular, name: toy, method: METHOD, resolution: [320, 240], focal_px: 250.0,
     rays_per_pixel: 1}
ground_truth: exact
"""


def _toy_module():
    spec = importlib.util.spec_from_file_location("bumperlab_toy", TOY_DIR / "bumperlab_toy.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def toy():
    """The toy registered as ``toy-bm`` (one line), with a count of its pair matches."""
    module = _toy_module()
    calls = []

    def counted(ref, tgt, **kw):
        calls.append(ref.shape)
        return module.block_match(ref, tgt, **kw)

    register_method("toy-bm", Method(per_pair(counted, module.DEFAULTS), module.DEFAULTS))
    yield calls
    STEREO_METHODS.unregister("toy-bm")


@pytest.fixture
def restore_sigterm():
    # cli.main installs its own SIGTERM handler; give the test worker its own back
    old = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, old)


def _main(args):
    with pytest.raises(SystemExit) as exc:
        cli.main([str(a) for a in args])
    return exc.value.code


def test_a_name_is_valid_in_a_scenario_once_registered(tmp_path, capsys, restore_sigterm):
    scenario = tmp_path / "toy.yaml"
    scenario.write_text(SCENARIO.replace("METHOD", "toy-bm"))
    assert _main(["validate", scenario]) == 2
    err = capsys.readouterr().err
    assert "sensors[0].method: must be one of 'sparse-edge'" in err and "(got 'toy-bm')" in err
    register_method("toy-bm", "bumperlab_toy:METHOD")     # lazy: nothing imported yet
    try:
        assert _main(["validate", scenario]) == 0
        assert "method: toy-bm" in capsys.readouterr().out
    finally:
        STEREO_METHODS.unregister("toy-bm")


def test_the_toy_method_runs_through_run_and_the_campaign_summary(toy, tmp_path, capsys,
                                                                   restore_sigterm):
    scenario = tmp_path / "toy.yaml"
    scenario.write_text(SCENARIO.replace("METHOD", "toy-bm"))
    out = tmp_path / "out"
    assert _main(["run", scenario, "--out", out]) == 0, capsys.readouterr().err
    # both pairs went through the toy: Left–Right 240x320, Up–Left in its
    # working frame, 320x240
    assert sorted(set(toy)) == [(240, 320), (320, 240)]
    res = json.loads((out / "results.json").read_text())
    sensor = res["sensors"]["toy"]
    assert sensor["kind"] == "trinocular" and sensor["points"] > 500
    rates = {k: o["tpr"] for k, o in sensor["objects"].items() if o["tpr"] is not None}
    assert rates and all(0.0 <= r <= 1.0 for r in rates.values())
    assert max(rates.values()) > 0.5         # a block matcher sees the rig at 3 m
    assert all(0.0 <= o["fpr"] <= 1.0 for o in sensor["objects"].values()
               if o["fpr"] is not None)
    rows = summarise_results([res])["rows"]
    assert {r["object"] for r in rows if r["sensor"] == "toy"} == set(sensor["objects"])
    assert all(r["n_scenes"] == 1 and r["distance_m"] == 3.0 for r in rows)


def test_the_toy_method_through_stereo_eval_is_the_opencv_reference(toy, capsys,
                                                                    restore_sigterm):
    assert _main(["stereo-eval", "--methods", "toy-bm,opencv-bm", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)["methods"]
    toy_r, bm = res["toy-bm"], res["opencv-bm"]
    assert 0.0 <= toy_r["bad2"] <= 1.0 and 0.3 < toy_r["density"] <= 1.0
    assert "matches" not in toy_r            # not a point matcher
    # the same matcher, block and range on the same pair: the same scores
    assert (toy_r["bad2"], toy_r["density"]) == (bm["bad2"], bm["density"])
    assert toy                                # and it did run


def test_the_toy_method_on_one_pair_recovers_a_planted_shift(toy):
    from bumperlab.stereo.synthetic import planted_pair

    left, right, truth = planted_pair((80, 120), disparity=9, seed=5)
    d = match_pair("toy-bm", left, right, min_disparity=0, num_disparities=16)
    ok = np.isfinite(d)
    assert ok.mean() > 0.3 and np.median(np.abs(d[ok] - 9)) <= 0.5


def test_an_installed_plugin_registers_its_method_through_an_entry_point(tmp_path):
    site = tmp_path / "site"
    dist = site / "bumperlab_toy-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: bumperlab-toy\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        "[bumperlab.stereo_methods]\ntoy-plugin = bumperlab_toy:METHOD\n")
    scenario = tmp_path / "toy.yaml"
    scenario.write_text(SCENARIO.replace("METHOD", "toy-plugin"))

    def bumperlab_cli(*args, plugin=True):
        path = [str(site), str(TOY_DIR)] if plugin else []
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([*path, str(SRC)])}
        return subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                              env=env, capture_output=True, text=True, timeout=300)

    r = bumperlab_cli("validate", scenario)
    assert r.returncode == 0, r.stderr
    assert "method: toy-plugin" in r.stdout
    r = bumperlab_cli("validate", scenario, plugin=False)
    assert r.returncode == 2 and "(got 'toy-plugin')" in r.stderr
    r = bumperlab_cli("stereo-eval", "--methods", "toy-plugin", "--json")
    assert r.returncode == 0, r.stderr
    scores = json.loads(r.stdout)["methods"]["toy-plugin"]
    assert 0.0 <= scores["bad2"] <= 1.0 and 0.3 < scores["density"] <= 1.0
