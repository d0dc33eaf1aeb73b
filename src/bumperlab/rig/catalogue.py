"""The rig catalogue: the thesis' test apparatus and the standards' rigs.

:func:`build_rig` places a model in the world. The rig's own frame has its
origin at the centre of the rig's FRONT plane (the side facing the sensor) on
the floor, x away from the sensor, y left, z up; ``T_world_rig`` is the
translation (``distance_m``, ``lateral_m``, 0) then a turn ``yaw_rad`` about z.
So ``distance_m`` is the sensor origin (world x = 0) to the front plane.
Models: ``paper4`` and ``paper3`` (a 1.8 m cube portal with the thesis'
items A–J, a retro-reflector for the lidar ground truth), the standards'
pieces (``en1525``, ``iso3691-4``, ``b56.5-2012``, :mod:`bumperlab.rig.standards`)
and a EUR ``pallet``. Every item's size and place: ``docs/rigs.md``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bumperlab.errors import InputError
from bumperlab.geometry import make_pose, rot_z
from bumperlab.rig._checks import check_finite, check_surface
from bumperlab.rig.catenary import catenary_path
from bumperlab.rig.items import Rig, RigItem
from bumperlab.rig.pallet import PALLET_SIZE_M, pallet_parts
from bumperlab.rig.primitives import Box, Tube, pose_tuple
from bumperlab.registry import RIG_MODELS
from bumperlab.rig.standards import (DEFAULT_PATH_WIDTH_M, FLAT_TARGET, LYING_HUMAN,
                                     STANDING_HUMAN, scene_placements)

#: Every model :func:`build_rig` knows ("none" = an empty scene): the
#: registry's names (a view, so a registered model is one too).
MODELS = RIG_MODELS

#: Height of the 2D lidar's scan plane above the floor (SPEC §1), metres.
LIDAR_HEIGHT_M = 0.2
#: Square section of the frame's and items' bars, metres.
BAR_M = 0.025
#: Outer size of the frame: width (y), height (z), depth (x), metres.
FRAME_SIZE_M = (1.8, 1.8, 1.0)
#: Reflector strip: thickness (x), width (y), height (z), metres.
REFLECTOR_SIZE_M = (0.003, 0.2, 0.1)
#: Clear gap between the left front upright and the reflector strip, metres.
REFLECTOR_GAP_M = 0.05
#: Clearance between items, and between the standards' rows, metres.
ITEM_CLEARANCE_M = 0.3

# -- paper4 dimensions (SPEC §2) and the layout chosen here ------------------
CABLE_F_DIAMETER_M = 0.013
CABLE_J_DIAMETER_M = 0.005
HOSE_DIAMETER_M = 0.012            # Paper III's hanging hose
PAPER3_LYING_DIAMETER_M = 0.19     # Paper III's real build
LADDER_ANGLE_RAD = np.deg2rad(70.0)
TINE_SIZE_M = (0.1, 1.0, 0.04)     # width (x), length (y, across the path), thickness (z)
# the tine's height: below the laser, and seen from a 0.9 m mount at 3–7 m
# above the lying cylinder A's silhouette (at 0.10 m the two touched in the
# image, and dark on dark, A's top edge was lost)
TINE_Z_M = 0.14                    # tine centre height
TINE_X_M = 1.50                    # tine centre, behind the back plane
TINE_TIP_Y_M = -0.10               # the tip; the tine comes from the left (+y) side
HANGING_BOTTOM_Z_M = 0.55          # lowest point of F, G, H
F_SUPPORT_Y_M = 0.30
GH_Y_M = 0.65
I_Z_M = 1.50

#: Where each paper rig's items sit, in words (for :func:`describe` and the table).
LAYOUT_NOTES = {
    "paper4": {
        "A": "lying on the floor across the path, centre (0.45, 0.50) m",
        "B": "standing on the floor, centre (0.45, -0.15) m",
        "C": "upright on the floor facing the sensor (0°), centre (0.45, -0.60) m",
        "D": "back plane, foot at y 0.45 m, leaning left onto the back-left upright",
        "E": "a tine across the path behind the back plane, centre x 1.50 m, "
             "z 0.12-0.16 m, from y +0.90 to the tip at -0.10 m",
        "F": "U-shaped catenary from the front top bar at y ±0.30 m, lowest 0.55 m",
        "G": "hangs from the front top bar at y +0.65 m down to 0.55 m",
        "H": "hangs from the front top bar at y -0.65 m down to 0.55 m",
        "I": "back plane between the back uprights, 1.50 m high",
        "J": "front plane between the front uprights, 0.20 m high (the lidar's plane)",
        "frame": "1.8 m wide x 1.8 m tall x 1.0 m deep portal of 25 mm bars",
        "reflector": "front plane, left of the left front upright, centre 0.20 m high",
        "mount": "bracket from the left front upright, above the reflector",
    },
    "paper3": {
        "A": "lying on the floor across the path, centre (0.45, 0.35) m",
        "B": "standing on the floor, centre (0.45, -0.40) m",
        "D": "back plane, foot at y -0.45 m, leaning right onto the back-right upright",
        "E": "front plane between the front uprights, 0.35 m high",
        "F": "hangs straight down from the front top bar at y 0 m to 0.70 m (free end)",
        "frame": "the paper4 portal (Paper III's 25 mm wooden frame)",
        "reflector": "as paper4 (added so the lidar ground truth works)",
        "mount": "as paper4",
    },
    "pallet": {
        "pallet": "lying on the floor across the path (1200 mm along y), front edge at x 0",
        "reflector": "on a post 0.3 m left of the pallet, centre 0.20 m high",
        "mount": "a 25 mm post on a 200 x 200 mm foot plate, behind the strip",
    },
}


def rig_pose(*, distance_m: float, lateral_m: float = 0.0, yaw_rad: float = 0.0) -> np.ndarray:
    """``T_world_rig``: translation (distance, lateral, 0), then yaw about z.

    Parameters
    ----------
    distance_m, lateral_m : float
        Position of the rig frame's origin (its front plane's centre on the
        floor) in the world frame, metres.
    yaw_rad : float
        Turn of the rig about the vertical through that origin, radians.

    Returns
    -------
    T_world_rig : (4, 4) float
    """
    return make_pose(rot_z(yaw_rad), (distance_m, lateral_m, 0.0))


def _bar(p0, p1, side: float = BAR_M) -> Box:
    """A square bar whose centre line runs from ``p0`` to ``p1``; one pair of
    faces looks along x (at the sensor) unless the bar itself runs along x."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    ez = axis / length
    ref = np.array([1.0, 0.0, 0.0]) if abs(ez[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    ex = ref - (ref @ ez) * ez
    ex /= np.linalg.norm(ex)
    R = np.stack([ex, np.cross(ez, ex), ez], axis=1)
    return Box(pose_tuple(make_pose(R, (p0 + p1) / 2.0)), (side, side, length))


def _box(centre, size) -> Box:
    """An axis-aligned box (rig frame)."""
    return Box(pose_tuple(make_pose(translation=centre)), tuple(map(float, size)))


def _tube(path, diameter: float) -> Tube:
    return Tube(tuple(tuple(map(float, p)) for p in np.asarray(path, float)), diameter / 2.0)


def _leaning_bar(foot_y: float, wall_y: float, x: float, angle_rad: float) -> Box:
    """A bar standing on the floor at ``foot_y`` and leaning at ``angle_rad``
    (to the floor) onto a wall at ``wall_y``, in the plane x = ``x``; its
    lower foot edge just touches the floor."""
    z0 = 0.5 * BAR_M * np.cos(angle_rad)
    rise = abs(wall_y - foot_y) * np.tan(angle_rad)
    return _bar((x, foot_y, z0), (x, wall_y, z0 + rise))


def _frame_parts() -> list[Box]:
    """The cube portal's bars (rig frame)."""
    w, h, d = FRAME_SIZE_M
    b = BAR_M
    yo, xf, xb, zt = w / 2 - b / 2, b / 2, d - b / 2, h - b / 2
    parts = [_box((x, s * yo, h / 2), (b, b, h)) for x in (xf, xb) for s in (1, -1)]
    parts += [_box((x, 0.0, zt), (b, w - 2 * b, b)) for x in (xf, xb)]          # top, across
    parts += [_box((d / 2, s * yo, z), (d - 2 * b, b, b)) for s in (1, -1)
              for z in (zt, b / 2)]                                           # sides: top, floor
    return parts


def _reflector(y_centre: float) -> tuple[RigItem, tuple]:
    """The strip with its face in the front plane (x = 0) at the lidar's height."""
    t, wy, hz = REFLECTOR_SIZE_M
    item = RigItem("reflector", "retro-reflector for the lidar ground truth (offset D)",
                   (_box((t / 2, y_centre, LIDAR_HEIGHT_M), REFLECTOR_SIZE_M),),
                   surface="retroreflector", evaluated=False)
    return item, (0.0, float(y_centre), LIDAR_HEIGHT_M)


def _paper_frame() -> tuple[list[RigItem], tuple]:
    """Frame (with the reflector's bracket) and reflector of the paper rigs."""
    t, wy, hz = REFLECTOR_SIZE_M
    y_outer = FRAME_SIZE_M[0] / 2
    y_ref = y_outer + REFLECTOR_GAP_M + wy / 2
    z_bracket = LIDAR_HEIGHT_M + hz / 2 + BAR_M / 2     # just above the strip
    bracket = _bar((t + BAR_M / 2, y_outer, z_bracket), (t + BAR_M / 2, y_ref + wy / 2, z_bracket))
    frame = RigItem("frame", "test rig frame, 25 mm bars", tuple(_frame_parts()),
                    surface="frame", evaluated=False)
    mount = RigItem("mount", "bracket of the reflector", (bracket,), surface="frame",
                    evaluated=False)
    reflector, offset = _reflector(y_ref)
    return [frame, mount, reflector], offset


def _lying_surface(surface: str) -> str:
    return "glossy-black" if surface == "black" else surface


def _on_floor(x: float, y: float) -> np.ndarray:
    return make_pose(translation=(x, y, 0.0))


def _paper4_items(surface: str) -> list[RigItem]:
    b = BAR_M
    xf, xb = b / 2, FRAME_SIZE_M[2] - b / 2
    y_in = FRAME_SIZE_M[0] / 2 - b                   # inner face of the uprights
    z_top = FRAME_SIZE_M[1] - b / 2                  # centre line of the top bars
    tine_y = TINE_TIP_Y_M + TINE_SIZE_M[1] / 2
    f_path = catenary_path((xf, F_SUPPORT_Y_M, z_top), (xf, -F_SUPPORT_Y_M, z_top),
                           lowest_z=HANGING_BOTTOM_Z_M + CABLE_F_DIAMETER_M / 2, n=65)

    def item(name, description, parts, item_surface=surface):
        return RigItem(name, description, tuple(parts), surface=item_surface)

    return [
        item("A", "lying human, EN 1525 test piece", [LYING_HUMAN.part(_on_floor(0.45, 0.50))]),
        item("B", "standing human, EN 1525 test piece",
             [STANDING_HUMAN.part(_on_floor(0.45, -0.15))]),
        item("C", "flat target 500 x 100 mm (NIST, Bostelman), 0°",
             [FLAT_TARGET.part(_on_floor(0.45, -0.60))]),
        item("D", "ladder: slanting bar, 70° to the floor",
             [_leaning_bar(0.45, y_in, xb, LADDER_ANGLE_RAD)]),
        item("E", "forks on a forklift coming from the side: a tine across the path",
             [_box((TINE_X_M, tine_y, TINE_Z_M), TINE_SIZE_M)]),
        item("F", "hanging cable Ø13 mm (catenary from the top bar)",
             [_tube(f_path, CABLE_F_DIAMETER_M)]),
        item("G", "vertical bar", [_bar((xf, GH_Y_M, HANGING_BOTTOM_Z_M),
                                        (xf, GH_Y_M, z_top - b / 2))]),
        item("H", "vertical bar", [_bar((xf, -GH_Y_M, HANGING_BOTTOM_Z_M),
                                        (xf, -GH_Y_M, z_top - b / 2))]),
        item("I", "horizontal bar", [_bar((xb, -y_in, I_Z_M), (xb, y_in, I_Z_M))]),
        item("J", "thin cable at the 2D laser's height",
             [_tube([(xf, -y_in, LIDAR_HEIGHT_M), (xf, y_in, LIDAR_HEIGHT_M)],
                    CABLE_J_DIAMETER_M)]),
    ]


def _paper3_items(surface: str) -> list[RigItem]:
    b = BAR_M
    xf, xb = b / 2, FRAME_SIZE_M[2] - b / 2
    y_in = FRAME_SIZE_M[0] / 2 - b
    z_top = FRAME_SIZE_M[1] - b / 2
    d = PAPER3_LYING_DIAMETER_M
    lying = replace(LYING_HUMAN, size_m=(d, LYING_HUMAN.size_m[1], d))
    hose = catenary_path((xf, 0.0, z_top), lowest_z=0.70, n=2)

    def item(name, description, parts, item_surface=surface):
        return RigItem(name, description, tuple(parts), surface=item_surface)

    return [
        item("A", "lying human, EN 1525 test piece (190 mm as built)",
             [lying.part(_on_floor(0.45, 0.35))], _lying_surface(surface)),
        item("B", "standing human, EN 1525 test piece",
             [STANDING_HUMAN.part(_on_floor(0.45, -0.40))]),
        item("D", "ladder: slanting spar, 70° to the floor",
             [_leaning_bar(-0.45, -y_in, xb, LADDER_ANGLE_RAD)]),
        item("E", "forks: horizontal spar", [_bar((xf, -y_in, 0.35), (xf, y_in, 0.35))]),
        item("F", "hanging hose Ø12 mm", [_tube(hose, HOSE_DIAMETER_M)]),
    ]


def _standard_items(model: str, surface: str, path_width_m: float) -> tuple[list[RigItem], tuple]:
    """The standard's cases in rows, plus the reflector on its stand (rig frame)."""
    cases = scene_placements(model, distance_m=0.0, path_width_m=path_width_m,
                             surface=surface, row_gap_m=ITEM_CLEARANCE_M)
    stand, offset = _reflector_on_stand(max(float(c.bounds()[1, 1]) for c in cases))
    return cases + stand, offset


def _pallet_items(surface: str) -> tuple[list[RigItem], tuple]:
    """The EUR pallet lying across the path, plus the reflector on its stand."""
    pallet = RigItem("pallet", "EUR pallet (EN 13698-1) lying across the path",
                     tuple(pallet_parts()), surface=surface)
    stand, offset = _reflector_on_stand(PALLET_SIZE_M[1] / 2)
    return [pallet] + stand, offset


def _reflector_on_stand(y_max: float) -> tuple[list[RigItem], tuple]:
    """The reflector on its post, 0.3 m left of ``y_max`` (rig frame), for the
    rigs without a frame; returns the items and the reflector's offset."""
    t, wy, hz = REFLECTOR_SIZE_M
    y_ref = y_max + ITEM_CLEARANCE_M + wy / 2
    reflector, offset = _reflector(y_ref)
    post_top = LIDAR_HEIGHT_M + hz / 2
    stand = RigItem("mount", "stand of the reflector", (
        _box((t + BAR_M / 2, y_ref, post_top / 2), (BAR_M, BAR_M, post_top)),
        _box((t + 0.1, y_ref, 0.005), (0.2, 0.2, 0.01)),
    ), surface="frame", evaluated=False)
    return [stand, reflector], offset


# -- the models, registered in bumperlab.registry.RIG_MODELS: (surface, path width) -> items
def paper4_items(surface: str, path_width_m: float) -> tuple[list[RigItem], tuple]:
    """Paper IV's rig: items A–J, the frame and the reflector (rig frame), offset D."""
    frame, offset = _paper_frame()
    return _paper4_items(surface) + frame, offset


def paper3_items(surface: str, path_width_m: float) -> tuple[list[RigItem], tuple]:
    """Paper III's rig: its items, the frame and the reflector (rig frame), offset D."""
    frame, offset = _paper_frame()
    return _paper3_items(surface) + frame, offset


def en1525_items(surface: str, path_width_m: float) -> tuple[list[RigItem], tuple]:
    """EN 1525's pieces on the path's centre line, the reflector on its stand."""
    return _standard_items("en1525", surface, path_width_m)


def iso3691_4_items(surface: str, path_width_m: float) -> tuple[list[RigItem], tuple]:
    """ISO 3691-4's pieces at the centre and each end of the path, the reflector."""
    return _standard_items("iso3691-4", surface, path_width_m)


def b56_5_items(surface: str, path_width_m: float) -> tuple[list[RigItem], tuple]:
    """B56.5-2012's pieces, 0° and 45°, centre and ends of the path, the reflector."""
    return _standard_items("b56.5-2012", surface, path_width_m)


def pallet_items(surface: str, path_width_m: float) -> tuple[list[RigItem], tuple]:
    """A EUR pallet lying across the path and the reflector on its stand."""
    return _pallet_items(surface)


def build_rig(model: str, *, distance_m: float, lateral_m: float = 0.0, yaw_rad: float = 0.0,
              surface: str = "black",
              path_width_m: float = DEFAULT_PATH_WIDTH_M) -> Rig | None:
    """Place a rig of the catalogue in the world.

    Parameters
    ----------
    model : str
        A name of :data:`~bumperlab.registry.RIG_MODELS`.
    distance_m : float
        Sensor origin (world x = 0) to the rig's front plane, metres, >= 0.
    lateral_m : float
        Lateral position (world y) of the front plane's centre, metres.
    yaw_rad : float
        Turn of the rig about the vertical through its front plane's centre,
        radians (positive: to the left).
    surface : {"black", "grey", "white"}
        Surface class of the test items (see the module notes for the
        exceptions).
    path_width_m : float
        The vehicle's path width, metres; used by the standards' rigs only
        (B56.5: vehicle width + 0.5 m).

    Returns
    -------
    Rig or None
        Every item (frame, reflector included) in the world frame; None for
        ``"none"``.

    Raises
    ------
    InputError
        Unknown model or surface; a distance, offset or angle that is not a
        finite number (or a negative distance).

    Examples
    --------
    >>> rig = build_rig("paper4", distance_m=5.0)
    >>> [it.name for it in rig.test_items]
    ['A', 'B', 'C', 'D', 'E', 'F', 'G', 'H', 'I', 'J']
    >>> float(rig.item("frame").bounds()[0, 0])
    5.0
    """
    if model not in RIG_MODELS:
        raise InputError(RIG_MODELS.unknown(model))
    d = check_finite(distance_m, "distance_m", minimum=0.0)
    y = check_finite(lateral_m, "lateral_m")
    psi = check_finite(yaw_rad, "yaw_rad")
    check_surface(surface)
    width = check_finite(path_width_m, "path_width_m", minimum=1e-3)
    make = RIG_MODELS[model]
    if make is None:      # "none": an empty scene
        return None
    items, offset = make(surface, width)
    T = rig_pose(distance_m=d, lateral_m=y, yaw_rad=psi)
    return Rig(model=model, items=tuple(it.transformed(T) for it in items),
               T_world_rig=pose_tuple(T), reflector_offset=offset)
