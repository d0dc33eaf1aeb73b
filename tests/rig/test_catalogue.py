"""The rig catalogue: dimensions (SPEC §2), layout, pose, reflector, visibility."""

import itertools

import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.geometry import invert_pose, transform_points
from bumperlab.rig.catalogue import (FRAME_SIZE_M, LIDAR_HEIGHT_M, MODELS, build_rig,
                                     rig_pose)
from bumperlab.rig.primitives import Box, Cylinder, Tube
from bumperlab.scenario import RIG_MODELS

MM = 1e-3


@pytest.fixture(scope="module")
def paper4():
    return build_rig("paper4", distance_m=0.0)


@pytest.fixture(scope="module")
def paper3():
    return build_rig("paper3", distance_m=0.0)


def _only(item):
    assert len(item.parts) == 1
    return item.parts[0]


def _axis_angle_to_floor(part):
    """Angle of a cylinder's axis or a bar's long axis to the floor, degrees."""
    if isinstance(part, Cylinder):
        a = np.asarray(part.axis, float)
    else:
        R = np.asarray(part.pose)[:3, :3]
        a = R[:, int(np.argmax(part.size))]
    a = a / np.linalg.norm(a)
    return np.degrees(np.arcsin(abs(a[2])))


def _bar_section(part):
    return sorted(part.size)[:2]


def test_models_match_the_scenario_schema():
    assert set(MODELS) == set(RIG_MODELS)


def test_none_is_an_empty_scene_and_unknown_models_are_refused():
    assert build_rig("none", distance_m=5.0) is None
    with pytest.raises(InputError, match="paper5"):
        build_rig("paper5", distance_m=5.0)


@pytest.mark.parametrize("kwargs", [dict(distance_m=-1.0), dict(distance_m=np.nan),
                                    dict(distance_m=5.0, lateral_m=np.inf),
                                    dict(distance_m=5.0, yaw_rad="left"),
                                    dict(distance_m=5.0, surface="pink"),
                                    dict(distance_m=5.0, surface="glossy-black"),
                                    dict(distance_m=5.0, path_width_m=0.0)])
def test_bad_placements_are_refused(kwargs):
    with pytest.raises(InputError):
        build_rig("paper4", **kwargs)


def test_paper4_has_every_item_of_spec(paper4):
    assert [it.name for it in paper4.test_items] == list("ABCDEFGHIJ")
    assert {it.name for it in paper4.items} - set("ABCDEFGHIJ") == {"frame", "mount",
                                                                        "reflector"}
    assert not any(paper4.item(n).evaluated for n in ("frame", "mount", "reflector"))


def test_paper4_human_pieces_have_the_en1525_sizes(paper4):
    a, b = _only(paper4.item("A")), _only(paper4.item("B"))
    assert (2 * a.radius, a.length) == pytest.approx((0.200, 0.600))
    assert (2 * b.radius, b.length) == pytest.approx((0.070, 0.400))
    assert _axis_angle_to_floor(a) == pytest.approx(0.0, abs=1e-9)      # lying
    assert _axis_angle_to_floor(b) == pytest.approx(90.0)               # standing
    for part in (a, b):
        assert part.bounds()[0, 2] == pytest.approx(0.0, abs=1e-12)     # on the floor
    assert abs(np.asarray(a.axis) @ [0, 1, 0]) == pytest.approx(1.0)    # across the path


def test_paper4_flat_target_is_500_by_100_mm_facing_the_sensor(paper4):
    c = _only(paper4.item("C"))
    assert isinstance(c, Box)
    assert sorted(c.size) == pytest.approx([0.01, 0.1, 0.5])
    normal = np.asarray(c.pose)[:3, int(np.argmin(c.size))]
    assert abs(normal[0]) == pytest.approx(1.0)                         # 0° to the path


def test_paper4_ladder_is_a_25mm_bar_steeper_than_45_degrees(paper4):
    d = _only(paper4.item("D"))
    assert _bar_section(d) == pytest.approx([0.025, 0.025])
    assert 45.0 < _axis_angle_to_floor(d) < 85.0
    assert d.bounds()[0, 2] == pytest.approx(0.0, abs=1e-9)             # stands on the floor


def test_paper4_forks_are_low_horizontal_tines_across_the_path(paper4):
    # the thesis' forks "coming from the side in the image": horizontal edges
    # only the vertical pair can match
    lo, hi = _only(paper4.item("E")).bounds()
    assert hi[1] - lo[1] == pytest.approx(1.0)                            # 1 m along y
    assert (hi[0] - lo[0], hi[2] - lo[2]) == pytest.approx((0.1, 0.04))
    assert 0.05 < lo[2] and hi[2] < LIDAR_HEIGHT_M                        # under the laser
    assert lo[0] > 1.0                                                    # behind the back plane


def test_paper4_hanging_cable_is_13mm_from_the_top_bar(paper4):
    f = _only(paper4.item("F"))
    assert isinstance(f, Tube) and 2 * f.radius == pytest.approx(0.013)
    path = np.asarray(f.path)
    top_bar_z = FRAME_SIZE_M[1] - 0.0125
    np.testing.assert_allclose(path[[0, -1], 2], top_bar_z)             # both ends in the bar
    assert f.bounds()[0, 2] == pytest.approx(0.55, abs=0.5 * MM)         # lowest surface point
    seg = np.diff(path, axis=0)
    slope = np.degrees(np.arctan2(np.abs(seg[:, 2]), np.linalg.norm(seg[:, :2], axis=1)))
    assert slope.max() > 80 and slope.min() < 10                          # legs and a bottom


def test_paper4_bars_and_thin_cable(paper4):
    for name in "GH":
        g = _only(paper4.item(name))
        assert _bar_section(g) == pytest.approx([0.025, 0.025])
        assert _axis_angle_to_floor(g) == pytest.approx(90.0)
    i = _only(paper4.item("I"))
    assert _bar_section(i) == pytest.approx([0.025, 0.025])
    assert _axis_angle_to_floor(i) == pytest.approx(0.0, abs=1e-9)
    j = _only(paper4.item("J"))
    assert isinstance(j, Tube) and 2 * j.radius <= 0.006
    np.testing.assert_allclose(np.asarray(j.path)[:, 2], LIDAR_HEIGHT_M)
    assert np.ptp(np.asarray(j.path)[:, 1]) == pytest.approx(1.75)       # across the frame


def test_frame_is_1800mm_square_of_25mm_bars_with_legs_on_the_floor(paper4):
    frame = paper4.item("frame")
    lo, hi = frame.bounds()
    assert (hi[1] - lo[1], hi[2] - lo[2]) == pytest.approx((1.8, 1.8))
    assert hi[0] - lo[0] == pytest.approx(FRAME_SIZE_M[2])
    assert lo[0] == pytest.approx(0.0) and lo[2] == pytest.approx(0.0)
    for part in frame.parts:
        assert _bar_section(part) == pytest.approx([0.025, 0.025])
    # both front uprights reach the floor and pass through the lidar's plane
    legs = [p for p in frame.parts if p.bounds()[1, 2] - p.bounds()[0, 2] > 1.7
            and p.bounds()[0, 0] < 0.03]
    assert len(legs) == 2
    ys = sorted(float(p.bounds().mean(axis=0)[1]) for p in legs)
    assert ys == pytest.approx([-0.8875, 0.8875])
    assert all(p.bounds()[0, 2] == pytest.approx(0.0) for p in legs)


def test_paper3_items_and_sizes(paper3):
    assert [it.name for it in paper3.test_items] == list("ABDEF")
    a = _only(paper3.item("A"))
    assert (2 * a.radius, a.length) == pytest.approx((0.190, 0.600))    # as built
    f = _only(paper3.item("F"))
    assert 2 * f.radius == pytest.approx(0.012)
    assert _axis_angle_to_floor(_only(paper3.item("E"))) == pytest.approx(0.0, abs=1e-9)
    assert 45 < _axis_angle_to_floor(_only(paper3.item("D"))) < 85
    path = np.asarray(f.path)
    np.testing.assert_allclose(path[:, :2] - path[0, :2], 0.0, atol=1e-12)   # hangs plumb


def _min_separation(rc, a, b, rng, n=6000):
    """Surface-to-surface distance from mesh samples and exact distances."""
    def sample(item):
        return rc.sample_surface(item.to_mesh(), n, rng)
    return min(b.distance(sample(a)).min(), a.distance(sample(b)).min())


@pytest.mark.parametrize("model", ["paper4", "paper3"])
def test_items_are_at_least_300mm_apart(rc, model):
    rig = build_rig(model, distance_m=5.0)
    rng = np.random.default_rng(7)
    for a, b in itertools.combinations(rig.test_items, 2):
        assert _min_separation(rc, a, b, rng) >= 0.3, (a.name, b.name)


def test_separation_check_can_fail(rc):
    """The same check flags two items placed 0.2 m apart."""
    rig = build_rig("paper4", distance_m=5.0)
    a = rig.item("B")
    shifted = a.transformed(np.array([[1, 0, 0, 0], [0, 1, 0, 0.27], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    assert _min_separation(rc, a, shifted, np.random.default_rng(0)) == pytest.approx(0.2,
                                                                        abs=2e-3)


@pytest.mark.parametrize("model", ["paper4", "paper3", "en1525", "b56.5-2012", "iso3691-4",
                                   "pallet"])
def test_front_plane_lies_at_distance_m(model):
    rig = build_rig(model, distance_m=4.2)
    fronts = [it.bounds()[0, 0] for it in rig.items]
    assert min(fronts) == pytest.approx(4.2, abs=1e-9)
    np.testing.assert_allclose(np.asarray(rig.T_world_rig), rig_pose(distance_m=4.2))


def test_pose_translates_then_yaws_about_the_front_centre():
    base = build_rig("paper4", distance_m=0.0)
    yaw = np.deg2rad(20.0)
    rig = build_rig("paper4", distance_m=6.0, lateral_m=-0.5, yaw_rad=yaw)
    T = np.asarray(rig.T_world_rig)
    np.testing.assert_allclose(T[:3, 3], [6.0, -0.5, 0.0])
    np.testing.assert_allclose(T[:2, 0], [np.cos(yaw), np.sin(yaw)])
    rng = np.random.default_rng(3)
    pts_rig = rng.uniform([-0.2, -1.2, 0.0], [2.0, 1.2, 1.9], size=(500, 3))
    pts_world = transform_points(T, pts_rig)
    for a, b in zip(base.items, rig.items):
        np.testing.assert_allclose(b.distance(pts_world), a.distance(pts_rig), atol=1e-12)
    # the front plane's centre is the frame's origin: the legs straddle it
    legs_rig = transform_points(invert_pose(T), np.array([[6.0, -0.5, 0.0]]))
    np.testing.assert_allclose(legs_rig, [[0.0, 0.0, 0.0]], atol=1e-12)


def test_reflector_sits_at_lidar_height_outside_the_frame(paper4):
    refl = paper4.item("reflector")
    assert refl.surface == "retroreflector"
    lo, hi = refl.bounds()
    assert (lo[2] + hi[2]) / 2 == pytest.approx(LIDAR_HEIGHT_M)
    assert hi[1] - lo[1] >= 0.15                                         # wide enough
    assert lo[1] > FRAME_SIZE_M[0] / 2 + 0.02                            # clear of the leg
    assert lo[0] == pytest.approx(0.0)                                   # face in the front plane
    np.testing.assert_allclose(paper4.reflector_offset,
                               [lo[0], (lo[1] + hi[1]) / 2, LIDAR_HEIGHT_M])


def test_reflector_position_follows_the_pose():
    rig = build_rig("paper4", distance_m=7.0, lateral_m=0.3, yaw_rad=0.1)
    lo, hi = build_rig("paper4", distance_m=0.0).item("reflector").bounds()
    face = transform_points(np.asarray(rig.T_world_rig), [[0.0, (lo[1] + hi[1]) / 2, 0.2]])[0]
    np.testing.assert_allclose(rig.reflector_position, face)


def _scan(rc, rig, step_deg):
    """Rays in the lidar's plane from the world origin: hits and owners."""
    angles = np.deg2rad(np.arange(-30.0, 30.0, step_deg))
    d = np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
    o = np.tile([0.0, 0.0, LIDAR_HEIGHT_M], (len(d), 1))
    return rc.scene_of(rig.items).cast_owner(o, d)


@pytest.mark.parametrize("resolution_deg, beams", [(0.5, 3), (0.25, 6)])
def test_lidar_beams_hit_the_reflector_at_7m(rc, resolution_deg, beams):
    _, owner = _scan(rc, build_rig("paper4", distance_m=7.0), resolution_deg)
    assert (owner == "reflector").sum() >= beams


@pytest.mark.parametrize("model", ["paper4", "paper3"])
def test_nothing_hides_the_front_legs_from_the_lidar_plane(rc, model):
    """A fine fan in the scan plane reaches both front legs' whole front faces."""
    rig = build_rig(model, distance_m=7.0)
    hits, owner = _scan(rc, rig, 0.01)
    front = (owner == "frame") & (np.abs(hits.points[:, 0] - 7.0) < 1e-3)
    for y_leg in (0.8875, -0.8875):
        on_face = np.abs(hits.points[front, 1] - y_leg) <= 0.0125
        assert np.ptp(hits.points[front, 1][on_face]) > 0.02   # most of its 25 mm width


def test_surfaces():
    black = build_rig("paper4", distance_m=3.0)
    # Paper IV's items are all non-reflective (SPEC §2), the lying cylinder too
    assert {black.item(n).surface for n in "ABCDEFGHIJ"} == {"black"}
    assert black.item("frame").surface == "frame"
    grey = build_rig("paper4", distance_m=3.0, surface="grey")
    assert {it.surface for it in grey.test_items} == {"grey"}
    assert build_rig("paper3", distance_m=3.0).item("A").surface == "glossy-black"


def test_the_same_call_builds_the_same_rig():
    a = build_rig("paper4", distance_m=5.0, lateral_m=0.2, yaw_rad=0.05)
    b = build_rig("paper4", distance_m=5.0, lateral_m=0.2, yaw_rad=0.05)
    assert [it.to_dict() for it in a.items] == [it.to_dict() for it in b.items]


def _visible_fraction(rc, item, scene_full, origin, rng):
    mesh = item.to_mesh()
    p = rc.sample_surface(mesh, 3000, rng)
    o, d = rc.rays_at(origin, p)
    r = np.linalg.norm(p - origin, axis=1)
    alone = np.abs(rc.scene_of([item]).cast(o, d).distance - r) < 1e-3   # faces the sensor
    full = alone & (np.abs(scene_full.cast(o, d).distance - r) < 1e-3)
    return full.sum() / alone.sum()


@pytest.mark.parametrize("model, least", [("paper4", 0.7), ("paper3", 0.7), ("b56.5-2012", 0.5),
                                          ("iso3691-4", 0.5)])
@pytest.mark.parametrize("height_m", [0.3, 0.9, 1.5])
def test_items_are_mostly_visible_from_in_front(rc, model, least, height_m):
    """Items do not hide one another: most of each item's sensor-facing surface
    is seen from a sensor 5 m in front, low (0.3 m), at the sensors' default
    mount (0.9 m) or high (1.5 m). Except paper4's forks E from a low sensor:
    the lying cylinder A in front hides most of the tine (the layout's known
    trade-off, see the catalogue), though never all of it."""
    rig = build_rig(model, distance_m=5.0)
    full = rc.scene_of(rig.items)
    origin = np.array([0.0, 0.0, height_m])
    rng = np.random.default_rng(11)
    for it in rig.test_items:
        seen = _visible_fraction(rc, it, full, origin, rng)
        if model == "paper4" and it.name == "E" and height_m < 0.5:
            assert 0.2 < seen < 0.5
        else:
            assert seen >= least, it.name
