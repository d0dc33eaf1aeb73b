"""Issue 12, item 6, through the CLI: a loading-dock edge in the stop zone is never CLEAR."""

import json
import subprocess
import sys

import pytest


def _scenario(tmp_path, preset, *, rig="{model: none}", drop=3.0, seed=0,
              sensors="{kind: trinocular}, {kind: kinect}, {kind: tof}"):
    p = tmp_path / f"{preset}-{seed}.yaml"
    p.write_text(f"version: 1\nname: dock-{preset}\nseed: {seed}\nenvironment: {{preset: "
                 f"{preset}, drop_off_m: {drop}}}\nrig: {rig}\nsensors: [{sensors}]\n")
    return p


def _run(*args):
    return subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=600)


def test_a_drop_off_at_3_m_is_not_clear(tmp_path):
    """Empty corridor, the floor ends at 3 m (default truck: stop zone to
    6.3 m). The trinocular bumper sees the lower ground through where the
    floor should be, the Kinect gets no return from floor it must see: both
    STOP and name the drop-off (baafd19: CLEAR and SLOW for its 4 m range).
    The TOF's returns of the far lower ground wrap around (7.5 m unambiguous
    range) to phantoms near the truck: STOP for those (as on baafd19)."""
    r = _run("run", _scenario(tmp_path, "corridor"), "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    for name in ("trinocular", "kinect"):
        bumper = res["sensors"][name]["bumper"]
        assert bumper["decision"] == "stop", (name, bumper)
        assert "floor missing/drop-off at x ≈ 3." in bumper["reason"], (name, bumper)
        assert 3.0 <= bumper["nearest_obstacle_m"] <= 3.3
    assert res["sensors"]["tof"]["bumper"]["decision"] == "stop"
    assert res["bumper"]["decision"] == "stop"


@pytest.mark.parametrize("seed", [1, 2])
def test_the_trinocular_sees_the_drop_off_on_other_noise_draws(tmp_path, seed):
    """The same corridor dock (edge at 3 m) with the seeds 1 and 2 (other
    camera noise, other RANSAC draws): the trinocular still STOPs for the
    drop-off near 3 m. It sees the lower ground only along a few of its edges
    (57 and 29 rays onto it; 15 make a gap), each a narrow line of crossings
    (9490ae0's rule, which wanted 3 of 6 strips across the path: CLEAR for
    both; baafd19: no drop_off_m, exit 2)."""
    r = _run("run", _scenario(tmp_path, "corridor", seed=seed, sensors="{kind: trinocular}"),
             "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    bumper = json.loads((tmp_path / "o" / "results.json").read_text())[
        "sensors"]["trinocular"]["bumper"]
    assert bumper["decision"] == "stop", bumper
    assert "floor missing/drop-off at x ≈ 3." in bumper["reason"], bumper
    assert 3.0 <= bumper["nearest_obstacle_m"] <= 3.3


def test_a_drop_off_in_the_open_hall_stops_the_trinocular_bumper(tmp_path):
    """The open hall's concrete shows stereo almost no floor: what it sees is
    the lower ground far below, most of its points. STOP (for the mount's
    calibration: a floor wholly below the expected one cannot be told from a
    drop seen with no floor before it; baafd19: the same)."""
    p = _scenario(tmp_path, "open-hall", sensors="{kind: trinocular}")
    r = _run("run", p, "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    assert res["sensors"]["trinocular"]["bumper"]["decision"] == "stop"


def test_a_rig_beyond_the_edge_is_refused(tmp_path):
    p = _scenario(tmp_path, "workshop", rig="{model: paper4, distance_m: 5.0}", drop=4.0,
                  sensors="{kind: kinect}")
    r = _run("render", p, "--out", tmp_path / "o")
    assert r.returncode == 2
    (line,) = r.stderr.strip().splitlines()
    assert line.startswith(f"bumperlab: error: {p}: rig: the paper4 rig reaches to x = ")
    assert line.endswith(" m, beyond environment.drop_off_m (4 m): it must stand on the floor "
                         "before the edge")
    assert not (tmp_path / "o").exists()


def test_the_trinocular_alone_says_slow_where_it_does_not_see_the_floor(tmp_path):
    """Workshop, the floor ends at 3 m, the trinocular alone: the sparse-edge
    matcher sees neither the concrete floor nor the ground beyond the edge, so
    no rule of the point cloud fires (75e6dd7: CLEAR). The floor check of the
    images does see the floor, to the band that holds the edge (bands of 0.5 m
    ending at the stop zone's end, 6.31 m): SLOW, naming the distance."""
    p = _scenario(tmp_path, "workshop", sensors="{kind: trinocular}")
    r = _run("run", p, "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "o" / "results.json").read_text())
    bumper = res["sensors"]["trinocular"]["bumper"]
    assert bumper["decision"] == "slow", bumper
    assert bumper["reason"].startswith("floor seen only to x ≈ 3.31 m of the stop zone "
                                       "(to x = 6.31 m)"), bumper
    assert res["bumper"]["decision"] == "slow"
