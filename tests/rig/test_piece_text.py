"""The words and numbers the table prints: a piece's dimensions, a standard's
test cases, and one primitive's size."""

import numpy as np
import pytest

from bumperlab.rig.primitives import Box, Cylinder, Tube, pose_tuple
from bumperlab.rig.standards import (FLAT_TARGET, LYING_HUMAN, MACHINERY_PLATE, STANDARDS,
                                     STANDING_HUMAN, Standard, TestPiece)
from bumperlab.rig.table import part_dimensions


def test_dimensions_text_in_whole_millimetres():
    assert LYING_HUMAN.dimensions_text() == "Ø200 x 600 mm"
    assert STANDING_HUMAN.dimensions_text() == "Ø70 x 400 mm"
    assert MACHINERY_PLATE.dimensions_text() == "500 x 500 mm plate, 10 mm thick"
    assert FLAT_TARGET.dimensions_text() == "100 x 500 mm plate, 10 mm thick"
    odd = TestPiece("x", "x", "standing-cylinder", (0.0504, 0.0504, 0.2996))
    assert odd.dimensions_text() == "Ø50 x 300 mm"


def test_standard_test_cases_add_the_turned_pieces_angles():
    assert STANDARDS["en1525"].test_cases == "anywhere on the path (modelled: the centre line)"
    assert STANDARDS["b56.5-2012"].test_cases == (
        "centre and each end of the path; lying and plate at 0° and 45° to the path")
    custom = Standard("s", "t", (STANDING_HUMAN,), ("centre",), "black", "here")
    assert custom.test_cases == "here"


def test_part_dimensions_of_each_primitive():
    cyl = part_dimensions(Cylinder((1.0, 2.0, 0.5), (0, 0, 1), 0.035, 0.4))
    assert cyl == {"shape": "cylinder", "centre_m": [1.0, 2.0, 0.5], "diameter_m": 0.07,
                   "length_m": 0.4}
    tube = part_dimensions(Tube(((0, 0, 0), (0, 0.3, 0), (0, 0.3, 0.4)), 0.0065))
    assert tube["shape"] == "tube" and tube["diameter_m"] == 0.013
    assert tube["length_m"] == pytest.approx(0.7)                   # 0.3 + 0.4 along the line
    assert tube["centre_m"] == pytest.approx([0.0, 0.15, 0.2])
    T = np.eye(4)
    T[:3, 3] = (3.0, -1.0, 0.25)
    box = part_dimensions(Box(pose_tuple(T), (0.01, 0.5, 0.5)))
    assert box == {"shape": "box", "centre_m": [3.0, -1.0, 0.25], "size_m": [0.01, 0.5, 0.5]}
