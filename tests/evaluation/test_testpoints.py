"""Test points: the visible surface, the negative-point formula, free space,
per-beam offsets, the positives' tolerance boxes."""

import numpy as np
import pytest

from bumperlab.evaluation.cells import cell_keys
from bumperlab.evaluation.grid import OccupancyGrid
from bumperlab.evaluation.testpoints import beam_offsets, generate_test_points, negative_points
from bumperlab.evaluation.visible import beam_directions, sampling_steps, visible_surface
from bumperlab.rig.items import RigItem
from bumperlab.rig.primitives import Box, Tube, pose_tuple

ORIGIN = np.array([0.0, 0.0, 0.5])     # as the session rig of conftest.py
RES = (0.003, 0.003)


def _tps(items, seed=0, **kw):
    return generate_test_points(items, ORIGIN, angular_resolution=RES,
                                rng=np.random.default_rng(seed), **kw)


def test_negatives_lie_on_the_beam_at_range_minus_u():
    o = np.array([1.0, -2.0, 0.5])                  # not the world origin
    p = np.random.default_rng(0).uniform([3, -3, 0], [8, 3, 2], size=(500, 3))
    neg, valid = negative_points(p, o, rng=np.random.default_rng(42))
    u = np.random.default_rng(42).uniform(0.3, 1.0, size=500)   # the same draw
    assert valid.all()
    r = np.linalg.norm(p - o, axis=1)
    np.testing.assert_allclose(np.linalg.norm(neg - o, axis=1), r - u, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(p - neg, axis=1), u, atol=1e-12)
    # on the beam: collinear with o and p, between them
    np.testing.assert_allclose(np.cross(neg - o, p - o), 0.0, atol=1e-9)
    assert ((u >= 0.3) & (u <= 1.0)).all()
    # the |p|-based variant would miss the beam for an origin off the world origin
    naive = o + ((np.linalg.norm(p, axis=1) - u) / np.linalg.norm(p, axis=1))[:, None] * (p - o)
    assert np.abs(np.linalg.norm(naive - o, axis=1) - (r - u)).max() > 0.05


def test_a_negative_behind_the_sensor_is_invalid():
    o = np.zeros(3)
    neg, valid = negative_points(np.array([[0.2, 0.0, 0.0], [5.0, 0.0, 0.0]]), o,
                                 rng=np.random.default_rng(0))
    np.testing.assert_array_equal(valid, [False, True])


def test_beams_form_the_lattice_of_the_angular_resolution():
    targets = np.array([[3.0, -0.5, 0.0], [3.0, 0.5, 1.5]])
    d = beam_directions(ORIGIN, targets, angular_resolution=(0.004, 0.002))
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    el = np.arcsin(d[:, 2])
    az = np.arctan2(d[:, 1], d[:, 0])
    np.testing.assert_allclose(el / 0.002, np.round(el / 0.002), atol=1e-6)
    np.testing.assert_allclose(np.diff(np.unique(np.round(az, 9))), 0.004, atol=1e-9)
    rel = targets - ORIGIN
    t_az = np.arctan2(rel[:, 1], rel[:, 0])
    t_el = np.arctan2(rel[:, 2], np.hypot(rel[:, 0], rel[:, 1]))
    assert az.min() < t_az.min() and az.max() > t_az.max()
    assert el.min() < t_el.min() and el.max() > t_el.max()


def test_visible_points_lie_on_their_items(truth):
    surf = visible_surface(truth.rig.items, ORIGIN, angular_resolution=RES)
    for k, it in enumerate(truth.rig.items):
        mine = surf.points[surf.item == k]
        assert len(mine) > 0
        assert it.distance(mine).max() < 1e-3           # mesh within 0.3 mm of the shape


def test_visible_count_follows_the_angular_resolution(truth):
    coarse = visible_surface(truth.rig.items, ORIGIN, angular_resolution=RES)
    fine = visible_surface(truth.rig.items, ORIGIN, angular_resolution=(RES[0] / 2, RES[1] / 2))
    a = truth.rig.items.index(truth.rig.item("A"))
    ratio = np.count_nonzero(fine.item == a) / np.count_nonzero(coarse.item == a)
    assert 3.7 < ratio < 4.3                              # 4x the beams per steradian


def test_occluded_item_has_no_visible_points():
    plate = RigItem("P", "plate", (Box(pose_tuple(_at(3.0, 0.0, 0.5)), (0.02, 1.0, 1.0)),))
    hidden = RigItem("H", "hidden", (Box(pose_tuple(_at(3.5, 0.0, 0.5)), (0.05, 0.05, 0.05)),))
    tps = _tps((plate, hidden))
    assert tps.names == ("P", "H")
    assert tps.n_visible[0] > 1000 and tps.n_visible[1] == 0
    assert tps.n_positive()[1] == 0 and tps.n_negative()[1] == 0


def _at(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def test_every_visible_point_of_an_item_is_a_positive(truth):
    tps = _tps(truth.rig.items)
    surf = tps.surface
    assert tps.names == ("A", "B", "C", "F", "G")       # the frame is not evaluated
    for k, name in enumerate(tps.names):
        full = truth.rig.items.index(truth.rig.item(name))
        np.testing.assert_array_equal(tps.positives[tps.positive_item == k],
                                      surf.points[surf.item == full])
        assert tps.n_positive()[k] == tps.n_visible[k] > 0
    # every positive is an occupied place of the ground truth's own model
    own = OccupancyGrid.from_cloud(surf.cloud(), angular_resolution=RES, surface=surf.points)
    assert own.occupied_near(tps.positives, tps.positive_tolerance).all()
    assert own.occupied(tps.positives).mean() > 0.99     # most without the box
    np.testing.assert_array_equal(tps.n_positive(), tps.n_visible)


def test_the_old_model_factory_is_accepted_and_ignored(truth):
    a = _tps(truth.rig.items)
    b = _tps(truth.rig.items, model_factory=lambda c: OccupancyGrid.from_cloud(
        c, angular_resolution=RES))
    np.testing.assert_array_equal(a.positives, b.positives)
    np.testing.assert_array_equal(a.negatives, b.negatives)


def test_negatives_are_in_free_space_and_close_to_their_beam(truth):
    tps = _tps(truth.rig.items)
    neg = tps.negatives
    assert len(neg) > 0.9 * tps.n_visible.sum()
    dist = np.min([it.distance(neg) for it in truth.rig.items], axis=0)
    assert dist.min() >= 0.075
    assert not np.isin(cell_keys(neg, 0.15), cell_keys(tps.surface.points, 0.15)).any()
    # each negative is 0.3–1 m in front of its item along the beam
    for k, name in enumerate(tps.names):
        mine = neg[tps.negative_item == k]
        assert truth.rig.item(name).distance(mine).min() >= 0.075
        assert truth.rig.item(name).distance(mine).max() <= 1.0 + 1e-9


def test_negatives_near_another_item_are_dropped():
    # a post 0.5 m in front of a wide plate, beside the beams to the plate's
    # middle: some negatives of the plate would land next to the post
    plate = RigItem("P", "plate", (Box(pose_tuple(_at(3.0, 0.0, 0.5)), (0.02, 1.0, 1.0)),))
    post = RigItem("Q", "post", (Box(pose_tuple(_at(2.5, 0.3, 0.5)), (0.05, 0.05, 1.0)),))
    tps = _tps((plate, post))
    plate_neg = tps.negatives[tps.negative_item == 0]
    assert len(plate_neg) < 0.95 * tps.n_visible[0]
    assert post.distance(plate_neg).min() >= 0.075


def test_same_seed_same_points(truth):
    def make(seed):
        return _tps(truth.rig.items, seed)

    a, b, c = make(7), make(7), make(8)
    np.testing.assert_array_equal(a.negatives, b.negatives)
    np.testing.assert_array_equal(a.positives, b.positives)
    np.testing.assert_array_equal(a.negative_item, b.negative_item)
    assert not np.array_equal(a.negatives, c.negatives)


def test_beam_indices_name_the_lattice_angles():
    targets = np.array([[3.0, -0.5, 0.0], [3.0, 0.5, 1.5]])
    d, idx = beam_directions(ORIGIN, targets, angular_resolution=(0.004, 0.002),
                             return_index=True)
    np.testing.assert_allclose(np.arctan2(d[:, 1], d[:, 0]), idx[:, 0] * 0.004, atol=1e-12)
    np.testing.assert_allclose(np.arcsin(d[:, 2]), idx[:, 1] * 0.002, atol=1e-12)
    # other targets, same origin: the shared beams keep their indices
    d2, idx2 = beam_directions(ORIGIN, targets + [0.0, 0.3, 0.0],
                               angular_resolution=(0.004, 0.002), return_index=True)
    both = {tuple(r) for r in idx} & {tuple(r) for r in idx2}
    assert len(both) > 100
    a = {tuple(r): v for r, v in zip(idx, d)}
    b = {tuple(r): v for r, v in zip(idx2, d2)}
    for key in list(both)[:50]:
        np.testing.assert_allclose(a[key], b[key], atol=1e-12)


def test_beam_offsets_are_uniform_and_fixed_per_beam_and_seed():
    idx = np.stack(np.meshgrid(np.arange(-200, 200), np.arange(-100, 100)), -1).reshape(-1, 2)
    u = beam_offsets(idx, 123)
    assert ((u >= 0.3) & (u < 1.0)).all()
    counts, _ = np.histogram(u, bins=7, range=(0.3, 1.0))
    assert np.abs(counts / len(u) - 1 / 7).max() < 0.01          # uniform
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 0.02           # neighbours independent
    np.testing.assert_array_equal(beam_offsets(idx[::-1], 123), u[::-1])   # per beam
    assert not np.isin(beam_offsets(idx, 124), u).any()           # another seed, other draws
    lo_hi = beam_offsets(idx[:10], 5, offset_range=(0.5, 0.5))
    np.testing.assert_array_equal(lo_hi, 0.5)


def test_negatives_take_the_offsets_given():
    p = np.array([[4.0, 0.0, 0.5], [3.0, 1.0, 0.5]])
    neg, ok = negative_points(p, ORIGIN, offsets=np.array([0.5, 0.25]))
    np.testing.assert_allclose(np.linalg.norm(p - neg, axis=1), [0.5, 0.25])
    assert ok.all()
    with pytest.raises(ValueError, match="offsets"):
        negative_points(p, ORIGIN, offsets=np.array([0.5]))
    with pytest.raises(ValueError, match="rng"):
        negative_points(p, ORIGIN)


def test_the_generator_gives_one_draw_and_shared_beams_keep_their_negatives(truth):
    """A 2 mm shift of the rig keeps each shared beam's offset u."""
    def moved(dx, dy):
        T = np.eye(4)
        T[:3, 3] = (dx, dy, 0.0)
        return tuple(it.transformed(T) for it in truth.rig.items)

    rngs = [np.random.default_rng(5), np.random.default_rng(5)]
    a = generate_test_points(truth.rig.items, ORIGIN, angular_resolution=RES, rng=rngs[0])
    b = generate_test_points(moved(0.002, 0.002), ORIGIN, angular_resolution=RES, rng=rngs[1])
    assert rngs[0].random() == rngs[1].random()        # same state after, whatever the rig
    seed = int(np.random.default_rng(5).integers(0, np.iinfo(np.int64).max, dtype=np.int64))
    for t in (a, b):    # each negative is u(beam) in front of its surface point
        surf = t.surface
        on = np.isin(surf.item, [truth.rig.items.index(truth.rig.item(n)) for n in t.names])
        u = beam_offsets(surf.beam_index[on], seed)
        neg, _ = negative_points(surf.points[on], ORIGIN, offsets=u)
        assert np.isin(t.negatives.view([("", float)] * 3), neg.view([("", float)] * 3)).all()


def test_sampling_steps_follow_the_lattice_on_the_surface():
    plate = RigItem("P", "plate", (Box(pose_tuple(_at(3.0, 0.0, 0.5)), (0.02, 1.0, 1.0)),))
    wire = RigItem("W", "6 mm wire", (Tube(((3.0, 0.8, 0.2), (3.0, 0.8, 0.8)), 0.003),))
    surf = visible_surface((plate, wire), ORIGIN, angular_resolution=RES)
    steps = sampling_steps(surf, angular_resolution=RES)
    face = steps[surf.item == 0]
    r = 2.99
    # a plate facing the sensor: about one beam spacing across, nothing in depth
    # (beyond the slight obliquity off the axis)
    assert np.median(face[:, 1]) == pytest.approx(r * RES[0], rel=0.05)
    assert np.median(face[:, 2]) == pytest.approx(r * RES[1], rel=0.05)
    assert np.median(face[:, 0]) < 0.2 * r * RES[0]
    # a wire thinner than a step, hit by one column: the beam spacing across it
    w = steps[surf.item == 1]
    assert len(w) > 10
    assert np.median(w[:, 1]) == pytest.approx(r * RES[0], rel=0.05)
    assert (steps <= 0.15).all()
    tps = _tps((plate, wire))
    assert (tps.positive_tolerance >= 0.01).all()      # at least the truth's 1 cm
    assert (tps.positive_tolerance <= 0.15).all()


def test_each_negative_names_the_visible_sample_whose_beam_made_it(truth):
    tps = _tps(truth.rig.items)
    src = tps.surface.points[tps.negative_source]
    assert len(tps.negative_source) == len(tps.negatives) > 100
    u = np.linalg.norm(src - tps.negatives, axis=1)
    assert ((u >= 0.3 - 1e-9) & (u <= 1.0 + 1e-9)).all()     # 0.3-1 m nearer ...
    np.testing.assert_allclose(np.cross(tps.negatives - ORIGIN, src - ORIGIN), 0.0,
                               atol=1e-9)                    # ... on the same beam
    # and from the item the negative is counted for
    names = np.array(tps.surface.names)[tps.surface.item[tps.negative_source]]
    assert (names == np.array(tps.names)[tps.negative_item]).all()
