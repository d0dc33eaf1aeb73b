"""The EUR pallet test piece (EN 13698-1: 1200 x 800 x 144 mm) lying across the path."""

import numpy as np
import pytest

from bumperlab.rig.catalogue import build_rig
from bumperlab.rig.table import describe, model_items, rig_table
from bumperlab.scenario import parse_scenario


def _bounds(parts):
    return (np.min([p.bounds()[0] for p in parts], axis=0),
            np.max([p.bounds()[1] for p in parts], axis=0))


def test_the_pallet_has_the_eur_pallets_geometry():
    rig = build_rig("pallet", distance_m=3.0)
    pallet = rig.item("pallet")
    assert [it.name for it in rig.test_items] == ["pallet"] and pallet.evaluated
    lo, hi = _bounds(pallet.parts)
    np.testing.assert_allclose(lo, [3.0, -0.6, 0.0], atol=1e-9)      # front edge at distance_m
    np.testing.assert_allclose(hi, [3.8, 0.6, 0.144], atol=1e-9)     # 1200 mm across (y)
    sizes = sorted(tuple(round(1000 * v, 2) for v in p.size) for p in pallet.parts)
    # 3 bottom boards, 9 blocks (6 of 100, 3 of 145 deep; 78 high), 3 stringer
    # boards and 5 top boards (3 of 145, 2 of 100 wide), boards 22 mm
    assert len(sizes) == 20
    assert sizes.count((100.0, 145.0, 78.0)) == 6 and sizes.count((145.0, 145.0, 78.0)) == 3
    assert sizes.count((800.0, 145.0, 22.0)) == 3
    assert sizes.count((145.0, 1200.0, 22.0)) == 4 and sizes.count((100.0, 1200.0, 22.0)) == 4
    # the layers stack: 22 + 78 + 22 + 22 mm
    tops = sorted({round(1000 * float(p.bounds()[1, 2]), 3) for p in pallet.parts})
    assert tops == [22.0, 100.0, 122.0, 144.0]
    # the fork openings in front: 382.5 mm between the blocks' sides
    blocks = sorted((p for p in pallet.parts if abs(p.size[2] - 0.078) < 1e-9
                     and abs(float(p.bounds()[0, 0]) - 3.0) < 1e-9),
                    key=lambda p: float(p.bounds()[0, 1]))
    gaps = [float(b.bounds()[0, 1] - a.bounds()[1, 1]) for a, b in zip(blocks, blocks[1:])]
    np.testing.assert_allclose(gaps, [0.3825, 0.3825], atol=1e-9)


def test_the_pallet_honours_lateral_yaw_and_surface():
    rig = build_rig("pallet", distance_m=4.0, lateral_m=0.3, yaw_rad=np.pi / 2, surface="white")
    pallet = rig.item("pallet")
    assert pallet.surface == "white"
    lo, hi = _bounds(pallet.parts)
    # turned 90° left about the front edge's centre (4.0, 0.3): 800 mm now along y
    np.testing.assert_allclose(lo[:2], [3.4, 0.3], atol=1e-9)
    np.testing.assert_allclose(hi[:2], [4.6, 1.1], atol=1e-9)


def test_the_lidar_ground_truth_has_a_reflector_beside_the_pallet():
    rig = build_rig("pallet", distance_m=5.0)
    strip = rig.item("reflector")
    assert strip.surface == "retroreflector" and not strip.evaluated
    lo, hi = strip.bounds()
    assert lo[1] >= 0.6 + 0.3 - 1e-9                                 # 0.3 m left of the pallet
    assert lo[2] < 0.2 < hi[2]                                       # at the lidar's height
    assert not rig.item("mount").evaluated


def test_the_catalogue_lists_and_the_scenario_accepts_the_pallet():
    sc = parse_scenario({"version": 1, "name": "p", "rig": {"model": "pallet", "distance_m": 3},
                         "sensors": [{"kind": "trinocular"}]}, source="test")
    assert sc.rig.model == "pallet"
    row = next(r for r in rig_table() if r["item"].startswith("EUR pallet"))
    assert row["pallet"].startswith("pallet: 800 x 1200 x 144 mm overall, 20 boxes")
    assert row["paper4"] == "-"
    assert [it["name"] for it in model_items("pallet")] == ["pallet", "mount", "reflector"]
    assert "EN 13698-1" in describe("pallet")


@pytest.mark.parametrize("surface", ["black", "grey"])
def test_the_pallet_is_built_for_every_surface(surface):
    assert build_rig("pallet", distance_m=3.0, surface=surface).item("pallet").surface == surface
