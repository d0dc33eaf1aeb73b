"""The EUR pallet (EN 13698-1): a low, wide obstacle lying across the path.

A pallet left on the floor is what a floor fit most easily takes for the
floor: 144 mm high, 1.2 m wide and 0.8 m deep, its top deck a plane that can
hold more of a camera's points than the floor in front of it. Modelled with
boxes, close to the real build (EN 13698-1; EPAL), in the rig frame (x depth
away from the sensor, y left, z up; origin at the centre of the front edge on
the floor), lying with its 1200 mm side across the path (along y):

===============  =====  ===============================  ========================
part             count  size x (depth) x y x z, mm        where
===============  =====  ===============================  ========================
bottom boards    3      100 / 145 / 100 x 1200 x 22       along y, under the block
                                                          rows; z 0 … 22
blocks           9      100 / 145 / 100 x 145 x 78        3 rows of 3; the fork
                                                          openings are 382.5 mm
                                                          (front) and 227.5 mm
                                                          (side); z 22 … 100
stringer boards  3      800 x 145 x 22                    along x, on each column
                                                          of blocks; z 100 … 122
top boards       5      145 / 100 / 145 / 100 / 145       along y, 41.25 mm gaps;
                        x 1200 x 22                       z 122 … 144
===============  =====  ===============================  ========================

22 + 78 + 22 + 22 = 144 mm. The lidar ground truth's reflector stands on its
own post beside the pallet (as for the standards' pieces,
:func:`bumperlab.rig.catalogue.build_rig`): the pallet has no frame and lies
below the scan plane (0.2 m).
"""

from __future__ import annotations

import numpy as np

from bumperlab.geometry import make_pose
from bumperlab.rig.primitives import Box, pose_tuple

#: Overall size: depth (x, 800 mm), width across the path (y, 1200 mm), height, metres.
PALLET_SIZE_M = (0.8, 1.2, 0.144)
#: Board thickness (top, stringer and bottom boards), metres.
BOARD_M = 0.022
#: Block height, metres.
BLOCK_HEIGHT_M = 0.078
#: Widths of the five top boards, front to back, metres.
TOP_BOARDS_M = (0.145, 0.100, 0.145, 0.100, 0.145)
#: Depths (x) of the three block rows and bottom boards, front to back, metres.
ROWS_M = (0.100, 0.145, 0.100)
#: Width (y) of the blocks and of the stringer boards, metres.
BLOCK_WIDTH_M = 0.145


def _box(centre, size) -> Box:
    return Box(pose_tuple(make_pose(translation=centre)), tuple(float(v) for v in size))


def _row_centres(widths, span: float) -> np.ndarray:
    """Centres of boards of ``widths`` spread over ``span`` (first and last at
    the ends, equal gaps between), metres from the start."""
    w = np.asarray(widths, float)
    gap = (span - w.sum()) / (len(w) - 1)
    starts = np.concatenate([[0.0], np.cumsum(w[:-1] + gap)])
    return starts + w / 2


def pallet_parts() -> list[Box]:
    """The pallet's 20 boxes, rig frame (front edge at x = 0, centred on y = 0).

    Returns
    -------
    list of Box
        3 bottom boards, 9 blocks, 3 stringer boards, 5 top boards; metres.

    Examples
    --------
    >>> parts = pallet_parts()
    >>> lo = np.min([p.bounds()[0] for p in parts], axis=0)
    >>> hi = np.max([p.bounds()[1] for p in parts], axis=0)
    >>> len(parts), np.round(hi - lo, 4).tolist()
    (20, [0.8, 1.2, 0.144])
    """
    depth, width, _ = PALLET_SIZE_M
    b, h = BOARD_M, BLOCK_HEIGHT_M
    row_x = _row_centres(ROWS_M, depth)
    col_y = _row_centres((BLOCK_WIDTH_M,) * 3, width) - width / 2
    parts = [_box((x, 0.0, b / 2), (dx, width, b)) for x, dx in zip(row_x, ROWS_M)]
    parts += [_box((x, y, b + h / 2), (dx, BLOCK_WIDTH_M, h))
              for x, dx in zip(row_x, ROWS_M) for y in col_y]
    parts += [_box((depth / 2, y, b + h + b / 2), (depth, BLOCK_WIDTH_M, b)) for y in col_y]
    parts += [_box((x, 0.0, 2 * b + h + b / 2), (dx, width, b))
              for x, dx in zip(_row_centres(TOP_BOARDS_M, depth), TOP_BOARDS_M)]
    return parts
