"""evaluate_sensor end to end: oracle, empty, random, shifted, NDT, seeds, stability, errors."""

import json

import numpy as np
import pytest

from bumperlab.evaluation import evaluate_sensor, summarise, visible_surface
from bumperlab.evaluation.cells import cell_keys
from bumperlab.geometry import PointCloud
from bumperlab.rig.items import RigItem
from bumperlab.rig.primitives import Box, Tube, pose_tuple
from bumperlab.scenario import Evaluation
from bumperlab.world.scene import Material, Scene, SceneObject

ORIGIN = np.array([0.0, 0.0, 0.5])     # as the session rig of conftest.py
RES = (0.003, 0.003)
CONTRACT_KEYS = {"tp", "fn", "fp", "tn", "tpr", "fpr", "matched_points"}


def _independent_oracle(items, offset=0.5):
    """The GT surface cast on a lattice shifted by ``offset`` steps (one number
    or (azimuth, elevation)), without the evaluator's own beam code: a
    different, equally dense, perfect sensor."""
    off_az, off_el = np.broadcast_to(np.asarray(offset, float), (2,))
    az = (np.arange(-120, 121) + off_az) * RES[0]
    el = (np.arange(-70, 160) + off_el) * RES[1]
    e, a = np.meshgrid(el, az, indexing="ij")
    d = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], -1).reshape(-1, 3)
    scene = Scene.from_objects([SceneObject(it.to_mesh(), Material("m", 1.0, 1.0))
                                for it in items])
    hits = scene.cast(np.broadcast_to(ORIGIN, d.shape), d)
    return PointCloud(hits.points[hits.hit], ORIGIN)


@pytest.mark.parametrize("model", ["grid", "ndt"])
def test_the_oracle_is_perfect(run, oracle, model):
    ev = run(oracle, model=model)
    assert list(ev.objects) == ["A", "B", "C", "F", "G"]
    for name, row in ev.objects.items():
        assert set(row) == CONTRACT_KEYS
        assert row["tpr"] == 1.0 and row["fn"] == 0, name
        assert row["fpr"] == 0.0 and row["fp"] == 0, name
        assert row["tp"] == ev.n_positive[name] == ev.n_visible[name] > 0
        assert row["tn"] == ev.n_negative[name] > 0.9 * ev.n_visible[name]
        assert row["matched_points"] == ev.n_visible[name]
    assert ev.n_false_points == 0 and ev.point_matched.all()


@pytest.mark.parametrize("model", ["grid", "ndt"])
@pytest.mark.parametrize("offset", [0.5, (0.5, 0.0), (0.0, 0.5), (0.25, 0.75)])
def test_a_perfect_sensor_sampling_off_the_lattice_is_perfect(run, items, model, offset):
    # beams half a step (or any part of one) off the evaluator's lattice: the
    # counts per cell differ by a few points, slivers of surface change cells
    ev = run(_independent_oracle(items, offset), model=model)
    assert list(ev.objects) == ["A", "B", "C", "F", "G"]
    for name, row in ev.objects.items():          # the 13 mm cable F included
        assert row["tpr"] == 1.0 and row["fpr"] == 0.0, (name, row)
        assert row["tp"] == ev.n_visible[name] > 0
    assert ev.n_false_points == 0


def test_ndt_agrees_with_the_grid_on_the_oracle(run, oracle, items):
    for cloud in (oracle, _independent_oracle(items)):
        grid, ndt = run(cloud, model="grid"), run(cloud, model="ndt")
        for name in grid.objects:
            assert grid.objects[name]["tpr"] == ndt.objects[name]["tpr"] == 1.0, name
            assert grid.objects[name]["fpr"] == ndt.objects[name]["fpr"] == 0.0, name
            assert grid.n_positive[name] == ndt.n_positive[name]     # the same positives


@pytest.mark.parametrize("model", ["grid", "ndt"])
def test_an_empty_cloud_sees_nothing(run, model):
    ev = run(PointCloud(np.zeros((0, 3)), ORIGIN), model=model)
    assert list(ev.objects) == ["A", "B", "C", "F", "G"]
    for row in ev.objects.values():
        assert row["tpr"] == 0.0 and row["fpr"] == 0.0 and row["matched_points"] == 0
        assert row["fn"] > 0 and row["tn"] > 0


def test_uniform_random_points_raise_the_fpr(run, oracle):
    rng = np.random.default_rng(11)
    cloud = PointCloud(rng.uniform([2.2, -1.1, 0.0], [3.4, 1.1, 2.0], size=(100_000, 3)), ORIGIN)
    ev, ref = run(cloud), run(oracle)
    for name, row in ev.objects.items():
        assert row["fpr"] > ref.objects[name]["fpr"] + 0.3, name
    assert ev.n_false_points > 0.3 * len(cloud)


@pytest.mark.parametrize("model", ["grid", "ndt"])
def test_points_half_a_metre_behind_the_items_miss(run, oracle, model):
    v = oracle.points - ORIGIN
    behind = oracle.points + 0.5 * v / np.linalg.norm(v, axis=1, keepdims=True)
    ev = run(PointCloud(behind, ORIGIN), model=model)
    for name, row in ev.objects.items():
        assert row["tpr"] <= 0.02, name
        assert row["fpr"] == 0.0, name
    assert ev.n_false_points == len(behind)


def test_sensor_noise_of_a_centimetre_is_absorbed(run, oracle):
    noisy = oracle.points + np.random.default_rng(2).normal(0, 0.01, oracle.points.shape)
    ev = run(PointCloud(noisy, ORIGIN))
    for name, row in ev.objects.items():
        assert row["tpr"] >= 0.95 and row["fpr"] <= 0.02, name


def test_same_seed_same_numbers(run, oracle):
    rng = np.random.default_rng(3)
    noisy = PointCloud(oracle.points + rng.normal(0, 0.05, oracle.points.shape), ORIGIN)
    a, b, c = run(noisy, seed=5), run(noisy, seed=5), run(noisy, seed=6)
    assert a.to_dict() == b.to_dict()
    np.testing.assert_array_equal(a.test_points.negatives, b.test_points.negatives)
    np.testing.assert_array_equal(a.negative_occupied, b.negative_occupied)
    assert not np.array_equal(a.test_points.negatives, c.test_points.negatives)


def test_results_block_is_contract_json(run, oracle):
    d = run(oracle).to_dict()
    back = json.loads(json.dumps(d))
    assert back == d
    for row in back.values():
        assert set(row) == CONTRACT_KEYS
        assert all(isinstance(row[k], int) for k in ("tp", "fn", "fp", "tn", "matched_points"))


def _at(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return pose_tuple(T)


def test_hidden_items_are_omitted_and_thin_ones_are_judged(run, truth_factory):
    plate = RigItem("P", "plate", (Box(_at(3.0, 0.0, 0.5), (0.02, 1.0, 1.0)),))
    hidden = RigItem("H", "behind the plate", (Box(_at(3.5, 0.0, 0.5), (0.05, 0.05, 0.05)),))
    wire = RigItem("W", "6 mm wire", (Tube(((3.0, 0.8, 0.2), (3.0, 0.8, 1.2)), 0.003),))
    truth = truth_factory((plate, hidden, wire))
    surf = visible_surface(truth.rig.items, ORIGIN, angular_resolution=RES)
    oracle = surf.cloud()
    for model in ("grid", "ndt"):
        ev = run(oracle, gt=truth, model=model)
        assert list(ev.objects) == ["P", "W"]                 # H is not in view
        assert ev.objects["P"]["tpr"] == 1.0
        w = ev.objects["W"]
        # every visible point of the wire (6 mm < 0.1 of a cell) is a positive
        assert ev.n_visible["W"] == ev.n_positive["W"] > 20
        assert w["tpr"] == 1.0 and w["fpr"] == 0.0 and w["tn"] > 0, (model, w)
    no_wire = PointCloud(oracle.points[surf.item != 2], ORIGIN)
    ev = run(no_wire, gt=truth)
    assert ev.objects["W"]["tpr"] == 0.0 and ev.objects["W"]["fn"] == ev.n_visible["W"]
    assert ev.objects["P"]["tpr"] == 1.0
    assert json.loads(json.dumps(ev.to_dict()))["W"]["tpr"] == 0.0


def test_the_cable_perfect_empty_and_missed(run, truth, oracle):
    """The 13 mm cable F: 1 for a perfect sensor, 0 for an empty one, and 0 for
    one that sees everything but the cable, though the cable's top shares a
    cell with the frame's top bar."""
    surf = visible_surface(truth.rig.items, ORIGIN, angular_resolution=RES)
    f = truth.rig.items.index(truth.rig.item("F"))
    frame = truth.rig.items.index(truth.rig.item("frame"))
    shared = np.intersect1d(cell_keys(surf.points[surf.item == f], 0.15),
                            cell_keys(surf.points[surf.item == frame], 0.15))
    assert len(shared) >= 1                         # the cable hangs from the bar
    perfect, empty = run(oracle), run(PointCloud(np.zeros((0, 3)), ORIGIN))
    missed = run(PointCloud(surf.points[surf.item != f], ORIGIN))
    assert perfect.objects["F"]["tpr"] == 1.0 and perfect.objects["F"]["tp"] > 50
    assert empty.objects["F"]["tpr"] == 0.0 and empty.objects["F"]["fn"] > 50
    assert missed.objects["F"]["tpr"] == 0.0 and missed.objects["F"]["fpr"] == 0.0
    for name in ("A", "B", "C", "G"):
        assert missed.objects[name]["tpr"] == 1.0 and missed.objects[name]["fpr"] == 0.0
    # NDT too
    ndt = run(PointCloud(surf.points[surf.item != f], ORIGIN), model="ndt")
    assert ndt.objects["F"]["tpr"] == 0.0


def _moved(items, dx, dy):
    T = np.eye(4)
    T[:3, 3] = (dx, dy, 0.0)
    return tuple(it.transformed(T) for it in items)


def _noisy(cloud, seed=4):
    """The oracle with 1 cm Gaussian noise, half of it dropped, and clutter."""
    rng = np.random.default_rng(seed)
    p = cloud.points + rng.normal(0.0, 0.01, cloud.points.shape)
    p = p[rng.random(len(p)) < 0.5]
    # the clutter box starts on a cell face (x = 15 cells): cells half in it
    # hold about as many points as a thin item's free-space threshold, and a
    # 2 mm shift moves that threshold by a third (the 25 mm bar G spans 3 or 4
    # samples of 8.4 mm), which would test the clutter's edge, not the shift
    clutter = rng.uniform([2.25, -1.1, 0.0], [3.4, 1.1, 2.0], size=(60_000, 3))
    return PointCloud(np.vstack([p, clutter]), ORIGIN)


#: The session rig, and the same rig 37.5 mm nearer: the bar G's front face
#: then lies on the cell face x = 3.0 m (as the paper4 rig's front plane at 3 m).
RIG_OFFSETS = {"session": 0.0, "on-a-cell-face": -0.0375}


@pytest.mark.parametrize("sensor", ["oracle", "noisy"])
@pytest.mark.parametrize("rig", sorted(RIG_OFFSETS))
@pytest.mark.parametrize("shift", [(0.002, 0.002), (-0.002, -0.002)])
def test_a_2_mm_shift_of_the_ground_truth_changes_no_rate_by_more_than_0_05(
        run, items, truth_factory, sensor, rig, shift):
    placed = _moved(items, RIG_OFFSETS[rig], 0.0)
    exact = truth_factory(placed)
    cloud = visible_surface(placed, ORIGIN, angular_resolution=RES).cloud()
    if sensor == "noisy":
        cloud = _noisy(cloud)
    a = run(cloud, gt=exact, seed=9)
    b = run(cloud, gt=truth_factory(_moved(placed, *shift)), seed=9)
    assert list(a.objects) == list(b.objects) == ["A", "B", "C", "F", "G"]
    for name in a.objects:
        for key in ("tpr", "fpr"):
            assert abs(a.objects[name][key] - b.objects[name][key]) <= 0.05, (name, key)
    if sensor == "oracle":
        assert all(r["tpr"] == 1.0 and r["fpr"] == 0.0 for r in b.objects.values())
    else:
        fpr = [r["fpr"] for r in a.objects.values()]
        assert max(fpr) > 0.1          # the clutter does make false positives


def test_pose_uncertainty_is_reported(run, oracle, items, truth_factory):
    cov = np.diag([1e-4, 4e-4, 1e-6])
    ev = run(oracle, gt=truth_factory(items, covariance=cov))
    pts = ev.test_points.surface.points
    lever = np.hypot(pts[:, 0] - 3.0, pts[:, 1]).max()
    assert ev.truth_sigma_m == pytest.approx(np.sqrt(5e-4 + 1e-6 * lever ** 2))
    assert ev.uncertainty_absorbed                      # 3·0.022 m < 0.075 m
    loose = run(oracle, gt=truth_factory(items, covariance=np.diag([4e-3, 4e-3, 0.0])))
    assert not loose.uncertainty_absorbed
    assert run(oracle).truth_sigma_m == 0.0
    assert ev.to_dict() == run(oracle).to_dict()        # reported, not dilated


def test_summary_over_scenes(run, oracle):
    def noisy(seed):
        rng = np.random.default_rng(seed)
        return PointCloud(oracle.points + rng.normal(0, 0.04, oracle.points.shape), ORIGIN)

    scenes = [run(noisy(s), seed=s) for s in range(3)]
    s = summarise(scenes)
    assert set(s) == {"A", "B", "C", "F", "G"}
    tprs = [sc.objects["A"]["tpr"] for sc in scenes]
    assert s["A"]["n_scenes"] == 3
    assert s["A"]["tpr_mean"] == pytest.approx(np.mean(tprs))
    assert s["A"]["tpr_std"] == pytest.approx(np.std(tprs))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_cloud_is_refused(run, oracle, bad):
    pts = oracle.points.copy()
    pts[10, 1] = bad
    with pytest.raises(ValueError, match="not finite"):
        run(PointCloud(pts, ORIGIN))
    with pytest.raises(ValueError, match="origin"):
        run(PointCloud(oracle.points, [0.0, bad, 0.5]))


def test_bad_arguments_are_refused(truth, oracle):
    with pytest.raises(ValueError, match="angular_resolution"):
        evaluate_sensor(oracle, truth, angular_resolution=(0.0, 0.003), settings=Evaluation(),
                        rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        evaluate_sensor(oracle, truth, angular_resolution=RES, settings=Evaluation(), rng=0)
    with pytest.raises(ValueError, match="PointCloud"):
        evaluate_sensor(oracle.points, truth, angular_resolution=RES, settings=Evaluation(),
                        rng=np.random.default_rng(0))


def test_a_ghost_in_front_of_a_thin_item_is_as_false_as_one_in_front_of_a_big_one(run, truth):
    """Positives and negatives are judged against the same maximum: a sensor
    that returns 30 % of every item's samples and, as densely, a ghost copy of
    them 0.5 m nearer gets the same false positive rate for the cable F and
    the bar G as for the cylinders and the plate (judged against a full
    face-on cell, the thin items' ghosts used to give FPR 0)."""
    surf = visible_surface(truth.rig.items, ORIGIN, angular_resolution=RES)
    keep = np.random.default_rng(3).random(len(surf.points)) < 0.3
    real = surf.points[keep]
    r = np.linalg.norm(real - ORIGIN, axis=1, keepdims=True)
    ghost = ORIGIN + (real - ORIGIN) * (r - 0.5) / r
    ev = run(PointCloud(np.vstack([real, ghost]), ORIGIN), seed=1)
    fpr = {name: row["fpr"] for name, row in ev.objects.items()}
    assert all(row["tpr"] == 1.0 for row in ev.objects.values())
    big = np.mean([fpr[name] for name in ("A", "B", "C")])
    assert big > 0.1
    for name in ("F", "G"):
        assert abs(fpr[name] - big) < 0.1, (name, fpr)
    # without the ghost, no false positives at all
    clean = run(PointCloud(real, ORIGIN), seed=1)
    assert all(row["fpr"] == 0.0 for row in clean.objects.values())


def test_the_thesis_rule_misses_a_perfectly_seen_cable_the_item_rule_finds(run, truth):
    """Under the thesis' rule (face-on count for every cell) a perfect sensor
    still misses the 13 mm cable: it fills 9 % of a 0.15 m cell's face, under
    the 0.1 threshold (the thesis' own D-F pattern), once the sampling is fine
    enough that its samples say so (1 mrad: 4.3 columns in 49); the item rule
    caps the cell by the cable's own samples and finds it. Both are reported,
    ``objects`` follows the setting."""
    fine = (0.001, 0.001)
    oracle = visible_surface(truth.rig.items, ORIGIN, angular_resolution=fine).cloud()
    item = run(oracle, res=fine)
    thesis = run(oracle, res=fine, occupancy="thesis")
    by = item.objects_by_occupancy
    assert by["item"]["F"]["tpr"] == 1.0 and by["thesis"]["F"]["tpr"] < 0.5
    assert by["thesis"]["A"]["tpr"] > 0.9          # a big item fills its cells either way
    assert item.objects == by["item"] and thesis.objects == by["thesis"]
    assert thesis.objects_by_occupancy == by and thesis.occupancy == "thesis"
    # an empty cloud finds nothing under either rule
    empty = run(PointCloud(np.zeros((0, 3)), ORIGIN), res=fine).objects_by_occupancy
    assert all(row["tpr"] == 0.0 for rule in empty.values() for row in rule.values())
