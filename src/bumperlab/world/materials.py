"""Materials: the rig's surface classes and the environments' surfaces.

Albedos are diffuse reflectances (0-1) in the visible band and in the near
infrared around 850 nm, where the Kinect, TOF cameras and the 2D lidar work.

Choices (plausible values, documented here once):

- **black** matte paint: visible 0.04, below the 6 % that ANSI/ITSDF B56.5
  asks of its test pieces (IEC 61496-3 goes down to 1.8 %). Black paints are
  often less black in the near infrared (only carbon-black pigment absorbs
  there; organic blacks and iron oxides reflect): 0.10 at 850 nm.
- **glossy-black**: the same pigment under a clear coat: a Blinn-Phong
  highlight and a mirror reflection with Fresnel R0 = 0.04 (a refractive
  index of 1.5): the thesis' "glassy" lying cylinder, whose reflections gave
  the dense matcher texture.
- **grey** 0.35 / 0.40, **white** 0.80 / 0.85 (paints, a little brighter in
  the near infrared).
- **retroreflector**: engineering-grade retro-reflective sheeting, R_A about
  130 cd/(lx m^2); a white Lambertian surface has R_A = 1/pi, so the gain
  towards the source is ~400. Its diffuse look is a light grey. Only active
  sensors (lidar, TOF, Kinect), whose source sits next to the receiver, see
  the gain (:attr:`Material.retro`).
- **frame**: black-painted steel, satin: 0.05 / 0.12 with a weak highlight.

Environment surfaces: painted and raw walls per texture (the texture scales
the albedo about its mean), floors per texture (optionally glossy: a mirror
term), ceilings, benches, racks, machines, pipes, boxes.
"""

from __future__ import annotations

from bumperlab.rig.items import SURFACES
from bumperlab.world.scene import Material
from bumperlab.world.textures import DEFAULT_SCALE_M

_SURFACE_MATERIALS = {
    "black": Material("rig-black", albedo=0.04, ir_albedo=0.10),
    "glossy-black": Material("rig-glossy-black", albedo=0.04, ir_albedo=0.10,
                             specular=0.5, shininess=80.0, mirror=0.04),
    "grey": Material("rig-grey", albedo=0.35, ir_albedo=0.40),
    "white": Material("rig-white", albedo=0.80, ir_albedo=0.85),
    "retroreflector": Material("rig-retroreflector", albedo=0.5, ir_albedo=0.5,
                               retro=400.0),
    "frame": Material("rig-frame", albedo=0.05, ir_albedo=0.12, specular=0.15,
                      shininess=20.0),
}

#: wall texture -> (visible albedo, near-infrared albedo) of the untextured
#: mean: brick (red brick, brighter in the NIR), gravel-rendered wall, a grass
#: mural (vegetation is bright in the NIR), bare concrete, white-ish paint.
_WALLS = {"brick": (0.40, 0.55), "gravel": (0.45, 0.45), "grass": (0.30, 0.50),
          "concrete": (0.50, 0.50), "plain": (0.70, 0.75)}

#: floor texture -> (visible, near-infrared): grey concrete, light ceramic
#: tiles, painted (epoxy) floor.
_FLOORS = {"concrete": (0.35, 0.35), "tiles": (0.50, 0.50), "plain": (0.40, 0.45)}

_ENVIRONMENT = {
    "ceiling": Material("ceiling", albedo=0.70, ir_albedo=0.75),
    "wood": Material("wood", albedo=0.45, ir_albedo=0.60, texture="concrete",
                     texture_scale_m=0.4),
    "steel": Material("steel", albedo=0.35, ir_albedo=0.35, specular=0.4, shininess=40.0),
    "rack-orange": Material("rack-orange", albedo=0.40, ir_albedo=0.60, specular=0.2,
                            shininess=30.0),
    "rack-blue": Material("rack-blue", albedo=0.15, ir_albedo=0.40, specular=0.2,
                          shininess=30.0),
    "cardboard": Material("cardboard", albedo=0.45, ir_albedo=0.55, texture="gravel",
                          texture_scale_m=2.0),
    "machine": Material("machine", albedo=0.30, ir_albedo=0.35, specular=0.3,
                        shininess=25.0),
    "pipe": Material("pipe", albedo=0.50, ir_albedo=0.50, specular=0.5, shininess=50.0),
    "pipe-dark": Material("pipe-dark", albedo=0.12, ir_albedo=0.15, specular=0.3,
                          shininess=30.0),
    "door": Material("door", albedo=0.25, ir_albedo=0.35, specular=0.1, shininess=20.0),
    "red-paint": Material("red-paint", albedo=0.20, ir_albedo=0.60, specular=0.3,
                          shininess=40.0),
    "window": Material("window", albedo=0.08, ir_albedo=0.08, specular=0.6,
                       shininess=200.0, mirror=0.04),
    "concrete-pillar": Material("concrete-pillar", albedo=0.50, ir_albedo=0.50,
                                texture="concrete", texture_scale_m=1.0),
}

#: Names :func:`environment_material` knows.
ENVIRONMENT_MATERIALS = tuple(_ENVIRONMENT)


def material_for_surface(surface: str) -> Material:
    """The material of a rig surface class.

    Parameters
    ----------
    surface : str
        One of :data:`bumperlab.rig.items.SURFACES`.

    Returns
    -------
    Material
    """
    try:
        return _SURFACE_MATERIALS[surface]
    except KeyError:
        raise ValueError(f"unknown rig surface {surface!r}; known: "
                         f"{', '.join(SURFACES)}") from None


def wall_material(texture: str) -> Material:
    """A matte wall finished with ``texture``.

    Parameters
    ----------
    texture : {"brick", "gravel", "grass", "concrete", "plain"}

    Returns
    -------
    Material
        Named ``wall-<texture>``; visible and near-infrared albedo of the
        untextured mean (``plain``: 0.70 / 0.75); the texture (none for
        ``plain``) at its :data:`~bumperlab.world.textures.DEFAULT_SCALE_M`.

    Raises
    ------
    ValueError
        Unknown texture.
    """
    if texture not in _WALLS:
        raise ValueError(f"unknown wall texture {texture!r}; known: {', '.join(_WALLS)}")
    vis, ir = _WALLS[texture]
    return Material(f"wall-{texture}", albedo=vis, ir_albedo=ir,
                    texture=None if texture == "plain" else texture,
                    texture_scale_m=DEFAULT_SCALE_M[texture])


def floor_material(texture: str, *, mirror: float = 0.0) -> Material:
    """A floor finished with ``texture`` (``concrete``, ``tiles``, ``plain``).

    Parameters
    ----------
    texture : str
    mirror : float
        Fresnel reflectance at normal incidence of a glossy finish (0 = matte;
        0.03 for a polished or sealed floor): it reflects the scene, strongly
        at the grazing angles a low camera sees the floor under.

    Returns
    -------
    Material
        Named ``floor-<texture>`` (``-glossy`` added when ``mirror > 0``,
        with a specular lobe of weight 0.3 and shininess 200).

    Raises
    ------
    ValueError
        Unknown texture.
    """
    if texture not in _FLOORS:
        raise ValueError(f"unknown floor texture {texture!r}; known: {', '.join(_FLOORS)}")
    vis, ir = _FLOORS[texture]
    glossy = mirror > 0
    return Material(f"floor-{texture}" + ("-glossy" if glossy else ""), albedo=vis,
                    ir_albedo=ir, specular=0.3 if glossy else 0.0,
                    shininess=200.0 if glossy else 30.0, mirror=float(mirror),
                    texture=None if texture == "plain" else texture,
                    texture_scale_m=DEFAULT_SCALE_M[texture])


def environment_material(name: str) -> Material:
    """A named environment material.

    Parameters
    ----------
    name : str
        One of :data:`ENVIRONMENT_MATERIALS` (``ceiling``, ``wood``, ``steel``, ...).

    Returns
    -------
    Material

    Raises
    ------
    ValueError
        Unknown name.
    """
    try:
        return _ENVIRONMENT[name]
    except KeyError:
        raise ValueError(f"unknown environment material {name!r}; known: "
                         f"{', '.join(_ENVIRONMENT)}") from None
