"""The environment presets around the test rig (:data:`~bumperlab.registry.ENVIRONMENT_PRESETS`).

Layout rules every preset keeps (world frame, REP 103, metres):

- The sensor sits at the origin looking along +x; the rig's front plane is
  between x = 3 and 7 m, the rig 1.8 m wide. Nothing but the floor occupies
  the truck's path x in [-1, 9.5], |y| < 1.5, z < 2.2, except the corridor's
  walls and their fittings at |y| >= 1.4.
- The floor is the plane z = 0 (the top of a 0.1 m slab).
- ``wall_texture="none"`` builds no walls (open space); floors, ceilings,
  furniture and lamps stay. ``"plain"`` is a uniformly painted wall.

Light (see :mod:`bumperlab.world.shading` for the units): each preset's lamps
and ambient give a vertical surface at the rig an irradiance of about 1.0-1.3
(so a white wall there reads ~1.0), except the basement (~0.3, dim).
``illumination`` multiplies every lamp and the ambient terms. ``daylight``
adds sunlight through windows: :data:`DAYLIGHT_AMBIENT` in the visible and
:data:`DAYLIGHT_AMBIENT_IR` in the near infrared.

Near-infrared units: ``ambient_ir`` is an irradiance in the same units as a
:class:`PointLight` (intensity / r^2). Reference: a Kinect-class projector
(~60 mW at 830 nm over 57 x 43 degrees) is an emitter of intensity 1.0, i.e.
its pattern's mean irradiance is 1.0 at 1 m and 0.06 at 4 m. Indoor LED and
fluorescent light has almost no 850 nm content (``ambient_ir`` 0.01);
incandescent bulbs have a lot (basement 0.1); daylight near windows, ~1 W/m^2
in a 20 nm filter band against ~0.1 W/m^2 for the projector's mean at 1 m,
is 5.0: the pattern is lost in the background beyond about 1 m.

Furniture sizes in the workshop and the open hall (boxes on shelves) are
drawn once from a generator with a fixed seed per preset: the layout is a
property of the preset, the same for every scenario.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np
import trimesh

from bumperlab.registry import ENVIRONMENT_PRESETS
from bumperlab.rig.primitives import Cylinder
from bumperlab.world.drop_off import apply_drop_off
from bumperlab.world.materials import environment_material, floor_material, wall_material
from bumperlab.world.scene import PointLight, SceneObject

#: Preset names, as the scenario file spells them (the registry's; a view).
PRESETS = ENVIRONMENT_PRESETS

#: Visible ambient irradiance daylight adds (not scaled by ``illumination``).
DAYLIGHT_AMBIENT = 0.6
#: Near-infrared ambient irradiance daylight adds (see the module notes).
DAYLIGHT_AMBIENT_IR = 5.0

#: Mesh tolerance for environment cylinders (pipes, pillars): 2 mm.
_ENV_TOLERANCE_M = 2e-3


@dataclass(frozen=True)
class Preset:
    """One environment preset: how to build it and its defaults.

    Attributes
    ----------
    build : callable
        ``(walls, floor) -> (objects, lights, ambient, ambient_ir)``: walls a
        :class:`~bumperlab.world.scene.Material` or None (no walls), floor a
        Material; objects in the world frame with the layout rules above.
    wall_texture, floor_texture : str
        Textures used when the scenario names none.
    floor_mirror : float
        The floor's specular share (a glossy floor mirrors the scene).
    """

    build: Callable
    wall_texture: str
    floor_texture: str
    floor_mirror: float = 0.0


class EnvironmentParts(NamedTuple):
    """What :func:`build_environment` returns (unpacks as a 4-tuple).

    Attributes
    ----------
    objects : list of SceneObject
        Room, furniture and fittings, world frame, owner ``"background"``.
    lights : list of PointLight
        The lamps (intensity: irradiance at 1 m, scene units).
    ambient : float
        Visible ambient irradiance, the same units.
    ambient_ir : float
        Near-infrared ambient irradiance, the same units.
    """

    objects: list
    lights: list
    ambient: float
    ambient_ir: float


# -- geometry helpers ----------------------------------------------------------
def _box(lo, hi, material: str | object) -> SceneObject:
    """An axis-aligned box from its two corners (metres)."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    mat = environment_material(material) if isinstance(material, str) else material
    mesh = trimesh.creation.box(extents=hi - lo,
                                transform=trimesh.transformations.translation_matrix((lo + hi) / 2))
    return SceneObject(mesh, mat)


def _cylinder(p0, p1, radius: float, material: str) -> SceneObject:
    """A cylinder between two end points (metres)."""
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    prim = Cylinder(tuple((p0 + p1) / 2), tuple(axis / length), float(radius), length)
    return SceneObject(prim.to_mesh(_ENV_TOLERANCE_M), environment_material(material))


def _room(lo, hi, *, walls, floor, ceiling=True, thickness=0.1):
    """Floor slab, four walls (inner faces at ``lo``/``hi``) and a ceiling.

    ``walls`` is a wall Material or None (no walls); ``floor`` a Material.
    """
    (x0, y0, _), (x1, y1, z1) = lo, hi
    t = thickness
    out = [_box((x0 - t, y0 - t, -t), (x1 + t, y1 + t, 0.0), floor)]
    if walls is not None:
        out += [_box((x0 - t, y0 - t, 0), (x1 + t, y0, z1), walls),
                _box((x0 - t, y1, 0), (x1 + t, y1 + t, z1), walls),
                _box((x0 - t, y0, 0), (x0, y1, z1), walls),
                _box((x1, y0, 0), (x1 + t, y1, z1), walls)]
    if ceiling:
        out.append(_box((x0 - t, y0 - t, z1), (x1 + t, y1 + t, z1 + t), "ceiling"))
    return out


def _rack(x0, x1, y0, y1, levels, *, rng, upright="rack-blue", beam="rack-orange",
          fill=0.7):
    """A shelving / pallet rack filling the box [x0,x1]x[y0,y1], boxes on it.

    The long side is the one along which uprights repeat (every ~2.5 m).
    """
    out = []
    along_x = (x1 - x0) >= (y1 - y0)
    a0, a1 = (x0, x1) if along_x else (y0, y1)
    b0, b1 = (y0, y1) if along_x else (x0, x1)
    n_bays = max(1, int(round((a1 - a0) / 2.5)))
    posts = np.linspace(a0, a1 - 0.08, n_bays + 1)
    top = levels[-1] + 0.6

    def rect(a_lo, a_hi, b_lo, b_hi, z_lo, z_hi, mat):
        if along_x:
            return _box((a_lo, b_lo, z_lo), (a_hi, b_hi, z_hi), mat)
        return _box((b_lo, a_lo, z_lo), (b_hi, a_hi, z_hi), mat)

    for a in posts:
        for b in (b0, b1 - 0.08):
            out.append(rect(a, a + 0.08, b, b + 0.08, 0.0, top, upright))
    for z in levels:
        out.append(rect(a0, a1, b0, b0 + 0.05, z - 0.1, z, beam))
        out.append(rect(a0, a1, b1 - 0.05, b1, z - 0.1, z, beam))
        out.append(rect(a0, a1, b0 + 0.05, b1 - 0.05, z - 0.03, z, "wood"))
        # boxes on this level
        a = a0 + 0.1
        while a < a1 - 0.3:
            w = rng.uniform(0.25, 0.8)
            if a + w > a1 - 0.1:
                break
            if rng.random() < fill:
                depth = (b1 - b0) * rng.uniform(0.5, 0.9)
                h = rng.uniform(0.2, 0.5)
                mat = "cardboard" if rng.random() < 0.75 else ("machine" if rng.random() < 0.5
                                                               else "red-paint")
                out.append(rect(a, a + w, b0 + 0.06, b0 + 0.06 + depth, z, z + h, mat))
            a += w + rng.uniform(0.05, 0.2)
    return out


def _bench(x0, x1, y0, y1, *, height=0.9):
    """A work bench: wooden top, steel legs, a lower shelf."""
    out = [_box((x0, y0, height - 0.05), (x1, y1, height), "wood"),
           _box((x0 + 0.05, y0 + 0.05, 0.15), (x1 - 0.05, y1 - 0.05, 0.18), "wood")]
    for x in (x0 + 0.02, x1 - 0.07):
        for y in (y0 + 0.02, y1 - 0.07):
            out.append(_box((x, y, 0.0), (x + 0.05, y + 0.05, height - 0.05), "steel"))
    return out


def _rng(preset: str) -> np.random.Generator:
    return np.random.default_rng(zlib.crc32(("bumperlab-layout-" + preset).encode()))


# -- presets -------------------------------------------------------------------
def _corridor(walls, floor):
    """A long corridor: walls at y = +-1.45, glossy floor, lamps on one side.

    The lamps hang on the right half of the ceiling (y = -0.7): the rig's
    left side is lit at a grazing angle and its shadows fall on the left wall
    and the floor, as in the thesis' corridor (bad light on the left side).
    """
    x0, x1, w, h = -6.0, 40.0, 1.45, 2.8
    out = _room((x0, -w, 0), (x1, w, h), walls=walls, floor=floor)
    if walls is not None:
        for s in (-1, 1):  # skirting boards
            out.append(_box((x0, s * w - (0.03 if s > 0 else 0), 0),
                            (x1, s * w + (0.03 if s < 0 else 0), 0.1), "door"))
        for x, s in ((12.0, 1), (17.0, -1), (24.0, 1), (31.0, -1), (3.2, 1)):
            y_in, y_out = s * (w - 0.03), s * w
            out.append(_box((x, min(y_in, y_out), 0), (x + 0.9, max(y_in, y_out), 2.05),
                            "door"))
        out.append(_box((10.3, -w, 1.0), (10.7, -w + 0.2, 1.6), "red-paint"))
        out.append(_box((14.0, w - 0.15, 0.15), (15.0, w, 0.75), "steel"))
        out.append(_box((6.5, w - 0.04, 1.1), (7.7, w, 1.8), "wood"))  # notice board
    lights = [PointLight((x, -0.7, 2.7), 7.0) for x in (1.5, 6.0, 11.0, 18.0)]
    return out, lights, 0.30, 0.01


def _workshop(walls, floor):
    """A workshop corner: back wall at x = 12, side wall at y = +6.

    Benches with a pegboard against the back wall (11.2-12 m), racks along
    the side wall, machines to the right and behind the rig (9.8-12 m).
    """
    rng = _rng("workshop")
    out = _room((-8.0, -14.0, 0), (12.0, 6.0, 6.0), walls=walls, floor=floor)
    for y0, y1 in ((-3.5, -0.5), (0.5, 3.5)):
        out += _bench(11.2, 12.0, y0, y1)
        out.append(_box((11.97, y0 + 0.2, 1.1), (12.0, y1 - 0.2, 1.9), "wood"))  # pegboard
        for k in range(6):  # tools on the pegboard
            y = y0 + 0.4 + k * (y1 - y0 - 0.8) / 5
            out.append(_box((11.94, y, 1.3 + 0.1 * (k % 3)), (11.97, y + 0.04,
                                                              1.6 + 0.1 * (k % 2)), "steel"))
        out.append(_box((11.4, y0 + 0.3, 0.9), (11.65, y0 + 0.5, 1.05), "steel"))  # vise
        out.append(_box((11.3, y1 - 0.9, 0.9), (11.8, y1 - 0.4, 1.15), "red-paint"))
        out.append(_cylinder((11.6, y0 + 1.5, 0.9), (11.6, y0 + 1.5, 1.15), 0.06, "pipe"))
    out += _rack(2.0, 10.0, 5.4, 6.0, (0.1, 0.8, 1.5, 2.2), rng=rng)
    out += _rack(11.4, 12.0, -9.0, -5.0, (0.1, 0.9, 1.7), rng=rng)
    # lathe
    out.append(_box((9.8, -6.8, 0.0), (10.6, -4.4, 0.9), "machine"))
    out.append(_box((9.9, -6.8, 0.9), (10.5, -6.2, 1.4), "machine"))
    out.append(_cylinder((10.2, -6.2, 1.15), (10.2, -5.9, 1.15), 0.12, "steel"))
    out.append(_cylinder((10.2, -5.9, 1.15), (10.2, -4.8, 1.15), 0.03, "steel"))
    # drill press
    out.append(_box((10.2, 4.2, 0.0), (10.8, 4.8, 0.1), "machine"))
    out.append(_cylinder((10.5, 4.7, 0.1), (10.5, 4.7, 1.8), 0.05, "steel"))
    out.append(_box((10.3, 4.3, 1.45), (10.75, 4.8, 1.8), "machine"))
    out.append(_box((10.3, 4.2, 0.75), (10.7, 4.6, 0.8), "steel"))
    # milling machine, pallet with boxes
    out.append(_box((6.5, -4.5, 0.0), (7.5, -3.5, 1.6), "machine"))
    out.append(_box((6.7, -4.3, 1.6), (7.3, -3.7, 2.1), "machine"))
    out.append(_box((4.4, 2.8, 0.0), (5.6, 4.0, 0.15), "wood"))
    out.append(_box((4.5, 2.9, 0.15), (5.1, 3.5, 0.75), "cardboard"))
    out.append(_box((5.1, 3.0, 0.15), (5.5, 3.9, 0.55), "cardboard"))
    lights = [PointLight(p, 24.0) for p in ((1.0, -2.0, 5.5), (6.0, 1.5, 5.5),
                                            (10.0, -4.0, 5.5))]
    return out, lights, 0.35, 0.01


def _basement(walls, floor):
    """A low basement corridor: ceiling at 2.45 m, pipes on ceiling and walls,
    two bare bulbs, dim."""
    x0, x1, w, h = -4.0, 14.0, 2.0, 2.45
    out = _room((x0, -w, 0), (x1, w, h), walls=walls, floor=floor)
    for y, r in ((-1.3, 0.08), (-0.9, 0.04), (0.4, 0.1), (1.2, 0.05)):
        out.append(_cylinder((x0, y, h - r - 0.02), (x1, y, h - r - 0.02), r,
                             "pipe" if r < 0.09 else "pipe-dark"))
    out.append(_box((x0, -0.6, 2.25), (x1, 0.1, h), "steel"))  # duct
    for y, z, r in ((1.9, 0.5, 0.05), (1.9, 1.4, 0.05), (-1.92, 0.9, 0.03)):
        out.append(_cylinder((x0, y, z), (x1, y, z), r, "pipe-dark"))
    out.append(_cylinder((3.0, 1.88, 0.0), (3.0, 1.88, h), 0.06, "pipe"))
    out.append(_cylinder((8.0, -1.9, 0.0), (8.0, -1.9, h), 0.08, "pipe-dark"))
    out.append(_cylinder((11.5, -1.2, 0.0), (11.5, -1.2, 1.8), 0.5, "steel"))  # tank
    out.append(_box((13.6, 0.5, 0.3), (x1, 1.5, 1.9), "machine"))  # cabinet
    out += _rack(10.0, 13.0, 1.5, 1.95, (0.3, 1.0, 1.7), rng=_rng("basement"),
                 upright="steel", beam="steel", fill=0.5)
    lights = [PointLight((2.0, 0.0, 2.2), 2.0), PointLight((9.0, 0.3, 2.2), 2.0)]
    return out, lights, 0.06, 0.1


def _open_hall(walls, floor):
    """A large hall (42 x 32 x 8 m): pillars, racks at 12, 18 and 25 m, box
    stacks, windows in the far walls; a varied background at many depths."""
    rng = _rng("open-hall")
    x0, x1, w, h = -10.0, 32.0, 16.0, 8.0
    out = _room((x0, -w, 0), (x1, w, h), walls=walls, floor=floor)
    if walls is not None:
        for y in (-12.0, -4.0, 4.0):
            out.append(_box((x1 - 0.03, y, 3.0), (x1, y + 7.0, 6.5), "window"))
        for x in (0.0, 10.0, 20.0):
            out.append(_box((x, w - 0.03, 3.0), (x + 7.0, w, 6.5), "window"))
    for x in (6.0, 14.0, 22.0, 30.0):
        for y in (-6.0, 6.0):
            out.append(_box((x - 0.25, y - 0.25, 0), (x + 0.25, y + 0.25, h), "concrete-pillar"))
    for x in (14.0, 22.0):
        out.append(_box((x - 0.25, -0.25, 0), (x + 0.25, 0.25, h), "concrete-pillar"))
    out += _rack(12.0, 13.1, -11.0, -3.0, (0.1, 1.6, 3.1), rng=rng, fill=0.8)
    out += _rack(18.0, 19.1, 2.0, 10.0, (0.1, 1.6, 3.1), rng=rng, fill=0.8)
    out += _rack(25.0, 26.1, -6.0, 6.0, (0.1, 1.6, 3.1, 4.6), rng=rng, fill=0.6)
    out.append(_box((10.2, -1.0, 0.0), (11.4, 0.2, 1.2), "cardboard"))
    out.append(_box((10.4, -0.8, 1.2), (11.0, -0.1, 1.7), "cardboard"))
    out.append(_box((4.0, 3.0, 0.0), (5.0, 4.0, 0.9), "cardboard"))
    out.append(_box((15.0, -2.2, 0.0), (17.2, -0.9, 1.1), "rack-orange"))  # a parked truck
    out.append(_box((15.2, -2.1, 1.1), (16.0, -1.0, 2.1), "machine"))
    lights = [PointLight(p, 70.0) for p in ((2.0, 0.0, 7.5), (12.0, -6.0, 7.5),
                                            (12.0, 6.0, 7.5), (24.0, 0.0, 7.5))]
    return out, lights, 0.40, 0.01


def _pallet_rack(x0, x1, y0, y1, *, rng, beams=(1.5, 3.0, 4.5), bay=2.7, fill=0.8):
    """A pallet rack along x in [x0, x1] x [y0, y1]: uprights every ``bay``
    metres, a pair of beams at each level, and EUR pallets (0.8 m along the
    beam) with a load of boxes on the floor and on every beam level."""
    out, n = [], max(1, int(round((x1 - x0) / bay)))
    posts = np.linspace(x0, x1 - 0.1, n + 1)
    for x in posts:
        for y in (y0, y1 - 0.1):
            out.append(_box((x, y, 0.0), (x + 0.1, y + 0.1, beams[-1] + 0.8), "rack-blue"))
    for z in beams:
        for y in (y0, y1 - 0.06):
            out.append(_box((x0, y, z - 0.12), (x1, y + 0.06, z), "rack-orange"))
    for xa, xb in zip(posts[:-1] + 0.1, posts[1:]):
        for z in (0.0, *beams):
            for k in range(3):           # three pallet places a bay
                if rng.random() >= fill:
                    continue
                c = xa + (k + 0.5) * (xb - xa) / 3
                out.append(_box((c - 0.4, y0 + 0.05, z), (c + 0.4, y1 - 0.05, z + 0.144), "wood"))
                top = z + 0.144 + rng.uniform(0.7, 1.15)
                out.append(_box((c - 0.38, y0 + 0.08, z + 0.144), (c + 0.38, y1 - 0.08, top),
                                "cardboard" if rng.random() < 0.8 else "red-paint"))
    return out


def _warehouse(walls, floor):
    """A warehouse aisle, the periodic background IEC TS 61496-4-3 tests a
    stereo device against: pallet racks on both sides of the path (inner
    faces at y = +-1.6, uprights every 2.7 m, beams at three levels, loaded
    pallets), a cross aisle at x = 10-13 m, a rack across the aisle's end at
    x = 22 m, high-bay lamps over the aisle."""
    rng = _rng("warehouse")
    out = _room((-8.0, -12.0, 0), (30.0, 12.0, 7.5), walls=walls, floor=floor)
    for y0, y1 in ((1.6, 2.7), (-2.7, -1.6)):
        out += _pallet_rack(-6.0, 10.0, y0, y1, rng=rng)
        out += _pallet_rack(13.0, 21.1, y0, y1, rng=rng)
    end = _pallet_rack(-6.0, 6.0, 22.0, 23.1, rng=rng)     # built along x, then turned
    turn = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], float)
    for o in end:
        mesh = o.mesh.copy()
        mesh.apply_transform(turn)           # (x, y) -> (y, x): a mirror, faces flipped
        mesh.invert()
        out.append(SceneObject(mesh, o.material))
    lights = [PointLight((x, 0.0, 7.0), 60.0) for x in (-2.0, 4.0, 10.0, 16.0)]
    return out, lights, 0.35, 0.01


CORRIDOR = Preset(_corridor, "plain", "tiles", floor_mirror=0.03)
WORKSHOP = Preset(_workshop, "brick", "concrete")
BASEMENT = Preset(_basement, "concrete", "concrete")
OPEN_HALL = Preset(_open_hall, "concrete", "concrete", floor_mirror=0.015)
WAREHOUSE = Preset(_warehouse, "concrete", "concrete")


def build_environment(preset: str, *, wall_texture: str | None = None,
                      floor_texture: str | None = None, illumination: float = 1.0,
                      daylight: bool = False, drop_off_m: float | None = None
                      ) -> EnvironmentParts:
    """The background of a scene: room, furniture, lamps and ambient light.

    Parameters
    ----------
    preset : str
        A name of :data:`~bumperlab.registry.ENVIRONMENT_PRESETS`.
    wall_texture : {"brick", "gravel", "grass", "concrete", "plain", "none"}, optional
        ``"none"`` builds no walls; default: the preset's (:class:`Preset`).
    floor_texture : {"concrete", "tiles", "plain"}, optional
        Default: the preset's. The corridor's floor is glossy whatever its
        texture.
    illumination : float
        Multiplies every lamp's intensity and the ambient terms.
    daylight : bool
        Add sunlight through windows (:data:`DAYLIGHT_AMBIENT`,
        :data:`DAYLIGHT_AMBIENT_IR`).
    drop_off_m : float, optional
        The floor ends at this x, metres, a lower ground 1.2 m below beyond
        (:func:`bumperlab.world.drop_off.apply_drop_off`); None: no edge.

    Returns
    -------
    EnvironmentParts
        ``(objects, lights, ambient, ambient_ir)``: SceneObjects (owner
        ``"background"``), PointLights, visible and near-infrared ambient
        irradiance.
    """
    if preset not in ENVIRONMENT_PRESETS:
        raise ValueError(ENVIRONMENT_PRESETS.unknown(preset))
    if not illumination > 0:
        raise ValueError(f"illumination must be positive, got {illumination!r}")
    spec = ENVIRONMENT_PRESETS[preset]
    wall_texture = spec.wall_texture if wall_texture is None else wall_texture
    floor_texture = spec.floor_texture if floor_texture is None else floor_texture
    walls = None if wall_texture == "none" else wall_material(wall_texture)
    floor = floor_material(floor_texture, mirror=spec.floor_mirror)
    objects, lights, ambient, ambient_ir = spec.build(walls, floor)
    if drop_off_m is not None:
        objects = apply_drop_off(objects, floor=floor, walls=walls, drop_off_m=drop_off_m)
    lights = [PointLight(lp.position, lp.intensity * illumination) for lp in lights]
    ambient *= illumination
    ambient_ir *= illumination
    if daylight:
        ambient += DAYLIGHT_AMBIENT
        ambient_ir += DAYLIGHT_AMBIENT_IR
    return EnvironmentParts(objects, lights, float(ambient), float(ambient_ir))
