"""The safety standards' test pieces and where each standard places them.

Thesis Table 2.3 and SPEC §2: EN 1525 and ISO 3691-4 use a lying cylinder
Ø200 x 600 mm and a standing one Ø70 x 400 mm; B56.5-2012 adds a machinery
plate 500 x 500 mm, its cylinders black (< 6 %), its lying cylinder and plate
at 0° and 45°. The path runs along +x centred on y = 0, ``path_width_m`` wide
(B56.5: vehicle width + 0.5 m); "left"/"right" put a piece's centre on the
path's edge. :func:`compliance_placements` gives every case one at a time;
:func:`scene_placements` the cases that coexist in one scene. The table and
the placement rules in full: ``docs/rigs.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from bumperlab.errors import InputError
from bumperlab.geometry import make_pose, rot_z
from bumperlab.rig._checks import check_finite, check_surface
from bumperlab.rig.items import RigItem
from bumperlab.rig.primitives import Box, Cylinder, pose_tuple

#: Default path width (metres): a 1.0 m wide truck + 0.5 m (B56.5).
DEFAULT_PATH_WIDTH_M = 1.5

#: Lateral positions on the path, as fractions of the path's half width.
POSITIONS = {"centre": 0.0, "left": 1.0, "right": -1.0}

#: Plates are modelled this thick (metres).
PLATE_THICKNESS_M = 0.01


@dataclass(frozen=True)
class TestPiece:
    """One test piece of a standard.

    Attributes
    ----------
    name : str
        Short name used in item names (``lying``, ``standing``, ``plate``,
        ``flat``).
    description : str
        What it stands for.
    shape : str
        ``"lying-cylinder"`` (axis along the piece's y), ``"standing-cylinder"``
        or ``"plate"`` (upright, facing the piece's −x).
    size_m : (3,) float
        Extents in the piece's own frame at 0°: along x (towards the path's
        direction), y (across the path), z (up), metres. A lying cylinder is
        (diameter, length, diameter); a standing one (diameter, diameter,
        height); a plate (thickness, width, height).
    angles_rad : tuple of float
        Orientations to the path the standard tests (turns about z).
    surface : str or None
        Surface class the standard requires, or None for the rig's surface.
    material : str
        Colour and material the standard asks for, in its words.
    """

    __test__ = False  # not a pytest class, despite its name

    name: str
    description: str
    shape: str
    size_m: tuple
    angles_rad: tuple = (0.0,)
    surface: str | None = None
    material: str = ""

    @property
    def height_m(self) -> float:
        """Height of the piece's top above the floor, metres."""
        return float(self.size_m[2])

    def part(self, T_parent_piece) -> Cylinder | Box:
        """The piece's shape placed by ``T_parent_piece``.

        Parameters
        ----------
        T_parent_piece : (4, 4) float
            Pose of the piece's frame: origin on the floor under the piece's
            centre, x along the path, y across it, z up.

        Returns
        -------
        Cylinder or Box
        """
        T = np.asarray(T_parent_piece, float)
        dx, dy, dz = (float(v) for v in self.size_m)
        centre = T[:3, :3] @ np.array([0.0, 0.0, dz / 2.0]) + T[:3, 3]
        if self.shape == "lying-cylinder":
            axis = T[:3, :3] @ np.array([0.0, 1.0, 0.0])
            return Cylinder(tuple(map(float, centre)), tuple(map(float, axis)), dx / 2.0, dy)
        if self.shape == "standing-cylinder":
            axis = T[:3, :3] @ np.array([0.0, 0.0, 1.0])
            return Cylinder(tuple(map(float, centre)), tuple(map(float, axis)), dx / 2.0, dz)
        return Box(pose_tuple(T @ make_pose(translation=(0.0, 0.0, dz / 2.0))), (dx, dy, dz))

    def dimensions_text(self) -> str:
        """Dimensions as a person writes them.

        Returns
        -------
        str
            Whole millimetres: ``"Ø200 x 600 mm"`` (lying cylinder: diameter
            x length), ``"Ø70 x 400 mm"`` (standing: diameter x height) or
            ``"500 x 500 mm plate, 10 mm thick"`` (width x height).
        """
        mm = [round(1000.0 * float(v)) for v in self.size_m]
        if self.shape == "lying-cylinder":
            return f"Ø{mm[0]} x {mm[1]} mm"
        if self.shape == "standing-cylinder":
            return f"Ø{mm[0]} x {mm[2]} mm"
        return f"{mm[1]} x {mm[2]} mm plate, {mm[0]} mm thick"


#: EN 1525 / ISO 3691-4 / B56.5: a lying human.
LYING_HUMAN = TestPiece("lying", "lying human (cylinder lying across the path)",
                        "lying-cylinder", (0.2, 0.6, 0.2))
#: A standing human (a leg).
STANDING_HUMAN = TestPiece("standing", "standing human (upright cylinder)",
                           "standing-cylinder", (0.07, 0.07, 0.4))
#: B56.5-2012's machinery-shaped piece.
MACHINERY_PLATE = TestPiece("plate", "machinery-shaped plate (upright, facing the path)",
                            "plate", (PLATE_THICKNESS_M, 0.5, 0.5))
#: NIST's flat target (Bostelman), 100 mm wide and 500 mm tall, upright.
FLAT_TARGET = TestPiece("flat", "flat target proposed by NIST (upright plate)",
                        "plate", (PLATE_THICKNESS_M, 0.1, 0.5))

_QUARTER = (0.0, np.pi / 4.0)


@dataclass(frozen=True)
class Standard:
    """A standard's test pieces and placement rule.

    Attributes
    ----------
    name : str
        Catalogue name.
    title : str
    pieces : tuple of TestPiece
    positions : tuple of str
        Keys of :data:`POSITIONS` the standard places each piece at.
    colour : str
        Colour and material the standard asks for (Table 2.3).
    placement : str
        The standard's own words for where the pieces go (Table 2.3).
    """

    name: str
    title: str
    pieces: tuple
    positions: tuple
    colour: str
    placement: str

    @property
    def test_cases(self) -> str:
        """The placement rule with the orientations, in words."""
        turned = [p for p in self.pieces if len(p.angles_rad) > 1]
        if not turned:
            return self.placement
        angles = " and ".join(f"{round(np.rad2deg(a))}°" for a in turned[0].angles_rad)
        names = " and ".join(p.name for p in turned)
        return f"{self.placement}; {names} at {angles} to the path"


_CLOTHING = "human clothing"
_BLACK = "black, reflectance < 6 % (if optical)"

STANDARDS = {
    "en1525": Standard(
        "en1525", "EN 1525 (1997), driverless industrial trucks",
        (replace(LYING_HUMAN, material=_CLOTHING), replace(STANDING_HUMAN, material=_CLOTHING)),
        ("centre",), _CLOTHING, "anywhere on the path (modelled: the centre line)"),
    "iso3691-4": Standard(
        "iso3691-4", "ISO 3691-4 (the draft of Table 2.3; EN 1525's successor)",
        (replace(LYING_HUMAN, material=_CLOTHING), replace(STANDING_HUMAN, material=_CLOTHING)),
        ("centre", "left", "right"), _CLOTHING, "centre and each end of the path"),
    "b56.5-2012": Standard(
        "b56.5-2012", "ANSI/ITSDF B56.5-2012, guided industrial vehicles",
        (replace(LYING_HUMAN, angles_rad=_QUARTER, surface="black", material=_BLACK),
         replace(STANDING_HUMAN, surface="black", material=_BLACK),
         replace(MACHINERY_PLATE, angles_rad=_QUARTER,
                 material="reflective surface (if sonar)")),
        ("centre", "left", "right"),
        "cylinders black, reflectance < 6 % (if optical); plate reflective (if sonar)",
        "centre and each end of the path"),
}


def _standard(name: str) -> Standard:
    if name not in STANDARDS:
        raise InputError(f"unknown standard '{name}'; known: {', '.join(STANDARDS)}")
    return STANDARDS[name]


def standard_pieces(name: str) -> list[TestPiece]:
    """The test pieces of a standard.

    Parameters
    ----------
    name : {"en1525", "iso3691-4", "b56.5-2012"}

    Returns
    -------
    list of TestPiece
        With the orientations the standard tests and any surface it requires.

    Raises
    ------
    InputError
        Unknown standard.
    """
    return list(_standard(name).pieces)


def case_name(piece: TestPiece, angle_rad: float, position: str) -> str:
    """Item name of one test case.

    Parameters
    ----------
    piece : TestPiece
    angle_rad : float
        The piece's turn to the path, radians.
    position : str
        A key of :data:`POSITIONS`.

    Returns
    -------
    str
        ``<piece.name><degrees>-<position>``, the degrees rounded and left
        out at 0: ``lying-centre``, ``lying45-left``, ...
    """
    deg = int(round(np.rad2deg(angle_rad)))
    return f"{piece.name}{deg if deg else ''}-{position}"


def _check_placement(name, distance_m, path_width_m, surface):
    standard = _standard(name)
    d = check_finite(distance_m, "distance_m", minimum=0.0)
    half_width = check_finite(path_width_m, "path_width_m", minimum=1e-3) / 2.0
    check_surface(surface)
    return standard, d, half_width


def _place(piece: TestPiece, angle: float, position: str, *, front_x: float, half_width: float,
           standard: Standard, surface: str) -> RigItem:
    """One case: the piece turned by ``angle``, its nearest point at ``front_x``."""
    x_front_of_centre = piece.part(make_pose(rot_z(angle))).bounds()[0, 0]
    y = POSITIONS[position] * half_width
    T = make_pose(rot_z(angle), (front_x - x_front_of_centre, y, 0.0))
    return RigItem(name=case_name(piece, angle, position),
                   description=f"{piece.description}, {standard.name}, {position} of the path, "
                               f"{round(np.rad2deg(angle))}° to the path",
                   parts=(piece.part(T),), surface=piece.surface or surface)


def compliance_placements(name: str, *, distance_m: float,
                          path_width_m: float = DEFAULT_PATH_WIDTH_M,
                          surface: str = "black") -> list[RigItem]:
    """Every test case of a standard, each placed where the standard says.

    Parameters
    ----------
    name : {"en1525", "iso3691-4", "b56.5-2012"}
    distance_m : float
        Sensor origin (x = 0) to the front (nearest point) of each piece,
        metres, along the path (+x); >= 0.
    path_width_m : float
        Width of the vehicle's path, metres (B56.5: vehicle width + 0.5 m).
    surface : {"black", "grey", "white"}
        Surface of pieces whose standard does not fix one.

    Returns
    -------
    list of RigItem
        World frame, one per (piece, angle, position), named by
        :func:`case_name`, ``evaluated=True``. The cases are alternatives
        (one trial each) and may overlap one another.

    Raises
    ------
    InputError
        Unknown standard or surface, or a bad distance or width.

    Examples
    --------
    >>> cases = compliance_placements("iso3691-4", distance_m=5.0)
    >>> [c.name for c in cases]  # doctest: +NORMALIZE_WHITESPACE
    ['lying-centre', 'lying-left', 'lying-right',
     'standing-centre', 'standing-left', 'standing-right']
    >>> len(compliance_placements("b56.5-2012", distance_m=5.0))
    15
    """
    standard, d, half_width = _check_placement(name, distance_m, path_width_m, surface)
    return [_place(piece, angle, position, front_x=d, half_width=half_width,
                   standard=standard, surface=surface)
            for piece in standard.pieces for angle in piece.angles_rad
            for position in standard.positions]


def scene_placements(name: str, *, distance_m: float,
                     path_width_m: float = DEFAULT_PATH_WIDTH_M, surface: str = "black",
                     row_gap_m: float = 0.3) -> list[RigItem]:
    """Test cases of a standard that coexist in one scene, in rows.

    Parameters
    ----------
    name : {"en1525", "iso3691-4", "b56.5-2012"}
    distance_m : float
        Sensor origin to the front of the first row, metres; >= 0.
    path_width_m : float
        Width of the vehicle's path, metres.
    surface : {"black", "grey", "white"}
        Surface of pieces whose standard does not fix one.
    row_gap_m : float
        Clear gap between one row's back and the next row's front, metres.

    Returns
    -------
    list of RigItem
        World frame; every piece at every position of the standard, one row
        per piece (lowest first), the angles shared out as the module notes
        say. Names as :func:`case_name`.

    Raises
    ------
    InputError
        Unknown standard or surface, or a bad distance, width or gap.

    Examples
    --------
    >>> [c.name for c in scene_placements("b56.5-2012", distance_m=5.0)][:3]
    ['lying-centre', 'lying45-left', 'lying45-right']
    """
    standard, front, half_width = _check_placement(name, distance_m, path_width_m, surface)
    gap = check_finite(row_gap_m, "row_gap_m", minimum=0.0)
    items, turned = [], 0
    for piece in sorted(standard.pieces, key=lambda p: p.height_m):
        n = len(piece.angles_rad)
        row = []
        for position in standard.positions:
            k = turned if position == "centre" else turned + 1
            row.append(_place(piece, piece.angles_rad[k % n], position, front_x=front,
                              half_width=half_width, standard=standard, surface=surface))
        turned += n > 1
        items += row
        front = max(float(it.bounds()[1, 0]) for it in row) + gap
    return items
