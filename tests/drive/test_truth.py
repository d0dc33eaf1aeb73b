"""The rig's surfaces in the path, from the ground truth (bumperlab.drive.truth)."""

import pytest

from bumperlab.drive.truth import PathSurfaces, path_surfaces
from bumperlab.rig.catalogue import build_rig
from bumperlab.scenario import Vehicle


def test_the_pallet_front_is_the_nearest_surface():
    rig = build_rig("pallet", distance_m=3.0, lateral_m=0.0, yaw_rad=0.0, surface="black",
                    path_width_m=1.5)
    s = path_surfaces(rig, Vehicle(), from_x_m=0.5, path_width_m=1.5)
    assert s.path_x_m == pytest.approx(3.0, abs=0.005)
    assert s.body_x_m == pytest.approx(3.0, abs=0.005)


def test_a_rig_beside_the_path_is_not_in_it_and_the_margin_is_not_the_body():
    vehicle = Vehicle()
    beside = build_rig("pallet", distance_m=3.0, lateral_m=2.0, yaw_rad=0.0, surface="black",
                       path_width_m=1.5)
    # the pallet (1.2 m wide) spans y 1.4..2.6: outside a 1.5 m path
    assert path_surfaces(beside, vehicle, from_x_m=0.0, path_width_m=1.5) == PathSurfaces(None,
                                                                                          None)
    # y 0.6..1.8: inside a 1.5 m path (|y| <= 0.75), beside the 1 m body
    margin = build_rig("pallet", distance_m=3.0, lateral_m=1.2, yaw_rad=0.0, surface="black",
                       path_width_m=1.5)
    s = path_surfaces(margin, vehicle, from_x_m=0.0, path_width_m=1.5)
    assert s.path_x_m == pytest.approx(3.0, abs=0.005) and s.body_x_m is None


def test_an_empty_scene_has_no_surface():
    assert path_surfaces(None, Vehicle(), from_x_m=0.0, path_width_m=1.5) == PathSurfaces(None,
                                                                                         None)
