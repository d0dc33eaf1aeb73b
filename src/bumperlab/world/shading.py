"""Shading: what radiance a camera pixel's ray brings back.

The model, per hit (all lamps are isotropic points, :class:`PointLight`):

    L = (1 - F) * rho * (E_ambient + sum_k V_k I_k cos_k / r_k^2)
        + sum_k V_k specular * max(n.h_k, 0)^shininess * I_k / r_k^2
        + F * L_mirror

- ``rho``: the albedo with the material's world-space texture
  (:func:`albedo_at`), mip-filtered to the ray footprint when the caller
  gives the angle between rays;
- ``V_k``: hard shadows. One occlusion ray (Embree's any-hit query) goes from
  the hit, offset off the surface by :data:`SURFACE_OFFSET_M`, to each of the
  :data:`MAX_SHADOW_LAMPS` lamps that contribute most to that hit, if a lamp
  brings at least :data:`SHADOW_MIN_FRACTION` of the hit's radiance; weaker
  lamps light it unshadowed. Hits a lamp does not face get nothing from it
  and need no ray. This bounds the cost at two shadow rays per camera ray,
  whatever the number of lamps; the shadows that matter (the rig's, under
  the nearest lamps) are exact.
- Blinn-Phong highlight for glossy materials (``h_k`` the half vector between
  the directions to the lamp and to the viewer);
- ``F``: Schlick's Fresnel reflectance ``R0 + (1 - R0)(1 - cos_i)^5`` with
  ``R0 = Material.mirror``. For mirror materials (glossy floors, clear-coated
  paint) one reflected ray is cast; its hit is shaded by the same model
  without shadows and without a further bounce (``L_mirror``; a ray that
  leaves the scene brings 0). A low camera sees the floor at grazing
  incidence, where ``F`` is large: the rig appears mirrored in a glossy
  corridor floor, as in the thesis.

Units: linear radiance in scene units, where a white (albedo 0.8) wall under
the nominal light of an environment (irradiance ~1.25) gives ~1.0. The camera
model applies exposure, gamma and noise.

Not modelled in the visible band: retro-reflection (the lamps are far from the
cameras; active sensors read ``Material.retro`` themselves), inter-reflection
beyond the one mirror bounce, soft shadows.
"""

from __future__ import annotations

import numba
import numpy as np

from bumperlab.world import embree
from bumperlab.world.pointers import address, data_pointer
from bumperlab.world.scene import Hits, Scene, map_ray_chunks
from bumperlab.world.textures import texture_at, texture_atlas

#: Shadow and reflection rays start this far off the surface (metres): far
#: above Embree's float32 error (a few micrometres in our scenes), far below
#: the thinnest rig item (a 13 mm cable).
SURFACE_OFFSET_M = 1e-4

#: Shadow rays per hit at most (to the strongest lamps; the kernels hold 2).
MAX_SHADOW_LAMPS = 2

#: A lamp gets a shadow ray only if it brings at least this share of the
#: hit's radiance.
SHADOW_MIN_FRACTION = 0.03

#: Near-infrared texture contrast relative to the visible one: pigments and
#: mortar differ less at 850 nm than in the visible, so a wall's pattern is
#: fainter for an infrared camera.
IR_TEXTURE_CONTRAST = 0.5

#: The footprint used for mip filtering never grows beyond this many times the
#: head-on footprint (grazing floor rays).
_MAX_FOOTPRINT_STRETCH = 8.0

# columns of the per-scene material table
_ALBEDO, _IR, _SPEC, _SHIN, _MIRROR, _TSCALE, _TEX = range(7)
_COLUMNS = 7
_PACKET = 8 * embree.RAY_WORDS      # words of one packet in the scratch space


def _tables(scene: Scene):
    """Material table and texture atlas of a scene, built once per scene."""
    cached = scene._cache.get("shading")
    if cached is None:
        names = tuple(sorted({m.texture for m in scene.materials
                              if m.texture not in (None, "plain")}))
        mat = np.zeros((len(scene.materials) + 1, _COLUMNS))
        mat[:, _TEX] = -1
        for k, m in enumerate(scene.materials):
            mat[k, :6] = (m.albedo, m.ir_albedo, m.specular, m.shininess, m.mirror,
                          m.texture_scale_m)
            if m.texture in names:
                mat[k, _TEX] = names.index(m.texture)
        cached = (mat, texture_atlas(names))
        scene._cache["shading"] = cached
    return cached


@numba.njit(cache=True, inline="always")
def _rho(mat, data, offsets, sizes, levels, m, col, contrast, px, py, pz, nx, ny, nz,
         footprint):
    # raw pointers (mat: _COLUMNS per material; texture_at for the rest)
    rho = mat[m * _COLUMNS + col]
    tex = int(mat[m * _COLUMNS + _TEX])
    if tex >= 0:
        rho *= texture_at(data, offsets, sizes, levels, tex, px, py, pz, nx, ny, nz,
                          mat[m * _COLUMNS + _TSCALE], footprint, contrast)
    return min(max(rho, 0.0), 1.0)


@numba.njit(cache=True, nogil=True)
def _albedo_kernel(points, normals, material, mat, data, offsets, sizes, footprint, col,
                   contrast):
    n = points.shape[0]
    out = np.zeros(n)
    mp, dp, op, sp = (data_pointer(mat), data_pointer(data), data_pointer(offsets),
                      data_pointer(sizes))
    for i in range(n):
        m = material[i]
        if m < 0:
            continue
        f = 0.0
        if footprint.shape[0] > 0:
            f = footprint[i] if footprint.shape[0] > 1 else footprint[0]
        out[i] = _rho(mp, dp, op, sp, offsets.shape[1], m, col, contrast, points[i, 0],
                      points[i, 1], points[i, 2], normals[i, 0], normals[i, 1],
                      normals[i, 2], f)
    return out


def albedo_at(scene: Scene, hits: Hits, band: str = "visible", *,
              footprint_m=None) -> np.ndarray:
    """Diffuse reflectance at each hit, textures applied.

    Parameters
    ----------
    scene : Scene
    hits : Hits
    band : {"visible", "ir"}
        ``"ir"`` uses the near-infrared albedo and the texture at
        :data:`IR_TEXTURE_CONTRAST`.
    footprint_m : float or (n,) float, optional
        Width of each ray's footprint on the surface, metres (mip filtering of
        textures; none when omitted).

    Returns
    -------
    albedo : (n,) float
        In [0, 1]; 0 where nothing was hit.
    """
    if band not in ("visible", "ir"):
        raise ValueError(f"band must be 'visible' or 'ir', got {band!r}")
    n = len(hits.material)
    if n == 0 or not scene.materials:
        return np.zeros(n)
    mat, (data, offsets, sizes) = _tables(scene)
    if footprint_m is None:
        fp = np.zeros(0)
    elif np.ndim(footprint_m) == 0:
        fp = np.full(1, float(footprint_m))
    else:
        fp = np.ascontiguousarray(footprint_m, np.float64).reshape(n)
    col, contrast = (_ALBEDO, 1.0) if band == "visible" else (_IR, IR_TEXTURE_CONTRAST)
    material = hits.material.astype(np.int64)

    def run(sl):
        return _albedo_kernel(hits.points[sl], hits.normals[sl], material[sl], mat, data,
                              offsets, sizes, fp if len(fp) <= 1 else fp[sl], col, contrast)

    return np.concatenate(map_ray_chunks(run, n))


# -- shading kernels -----------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _power(x, exponent):
    """``x ** exponent``; by squaring when the exponent is a whole number
    below 1024 (every material's shininess: a few multiplications, not a
    ``pow`` call; the same to ~1e-15)."""
    n = int(exponent)
    if n != exponent or n < 0 or n >= 1024:
        return x ** exponent
    out = 1.0
    while n:
        if n & 1:
            out *= x
        x *= x
        n >>= 1
    return out


@numba.njit(cache=True, nogil=True, fastmath=True)
def _light(points, normals, dirs, material, distance, mat, data, offsets, sizes,
           pixel_angle, lamp_pos, lamp_int, ambient, max_shadow, min_fraction, reflections,
           occluded8, handle, shift, scale, offset, words, mask):
    """Radiance of each hit without its mirror term, and its Fresnel weight.

    Per hit: the ambient and every lamp (diffuse + highlight); the (up to)
    two lamps that bring most get a shadow ray if they bring at least
    ``min_fraction`` of the total. Hits go in groups of 8, and each lamp that
    a hit of the group tests gets one packet (lane j: hit j) for Embree's
    ``rtcOccluded8`` (address ``occluded8``, scene ``handle``): the rays of a
    packet run to one lamp from neighbouring points. Scratch: ``words`` and
    ``mask`` from :func:`embree.scratch` for ``len(lamp_pos)`` packets."""
    m = points.shape[0]
    nl = lamp_pos.shape[0]
    out = np.empty(m)
    fres = np.zeros(m)
    slot_lamp = np.zeros((8, 2), np.int64)
    slot_w = np.zeros((8, 2))
    count = np.zeros(8, np.int64)
    lamp_used = np.zeros(nl, np.bool_)
    used = np.zeros(nl, np.int64)
    n_used = 0
    fp, vp = embree.packets(words, mask, nl)
    mp, dp, op, sp = (data_pointer(mat), data_pointer(data), data_pointer(offsets),
                      data_pointer(sizes))
    levels = offsets.shape[1]
    for g in range(0, m, 8):
        gn = min(8, m - g)
        for j in range(gn):
            i = g + j
            k_m = material[i]
            nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
            vx, vy, vz = dirs[i, 0], dirs[i, 1], dirs[i, 2]
            px, py, pz = points[i, 0], points[i, 1], points[i, 2]
            cos_i = min(max(-(vx * nx + vy * ny + vz * nz), 0.0), 1.0)
            f = 0.0
            if pixel_angle > 0.0:
                f = distance[i] * pixel_angle * min(1.0 / max(cos_i, 1e-6),
                                                    _MAX_FOOTPRINT_STRETCH)
            r = _rho(mp, dp, op, sp, levels, k_m, _ALBEDO, 1.0, px, py, pz, nx, ny, nz, f)
            r0 = mat[k_m, _MIRROR]
            fr = 0.0
            if reflections and r0 > 0.0:
                c5 = 1.0 - cos_i
                fr = r0 + (1.0 - r0) * (c5 * c5) * (c5 * c5) * c5
            fres[i] = fr
            ks = mat[k_m, _SPEC]
            shin = mat[k_m, _SHIN]
            kd = (1.0 - fr) * r
            total = kd * ambient
            b1, b2 = -1, -1
            w1, w2 = 0.0, 0.0
            for k in range(nl):
                dx = lamp_pos[k, 0] - px
                dy = lamp_pos[k, 1] - py
                dz = lamp_pos[k, 2] - pz
                r2 = dx * dx + dy * dy + dz * dz
                inv = 1.0 / np.sqrt(r2)
                cos = (dx * nx + dy * ny + dz * nz) * inv
                if cos <= 0.0 or lamp_int[k] <= 0.0:
                    continue
                e = lamp_int[k] * inv * inv
                wk = kd * e * cos
                if ks > 0.0:
                    hx, hy, hz = dx * inv - vx, dy * inv - vy, dz * inv - vz
                    hn2 = hx * hx + hy * hy + hz * hz
                    if hn2 > 0.0:
                        nh = (hx * nx + hy * ny + hz * nz) / np.sqrt(hn2)
                        if nh > 0.0:
                            wk += ks * _power(nh, shin) * e
                total += wk
                if wk > w1:
                    b2, w2 = b1, w1
                    b1, w1 = k, wk
                elif wk > w2:
                    b2, w2 = k, wk
            c = 0
            slot_w[j, 0] = 0.0
            slot_w[j, 1] = 0.0
            if max_shadow >= 1 and b1 >= 0 and w1 >= min_fraction * total:
                slot_lamp[j, 0] = b1
                slot_w[j, 0] = w1
                c = 1
                if max_shadow >= 2 and b2 >= 0 and w2 >= min_fraction * total:
                    slot_lamp[j, 1] = b2
                    slot_w[j, 1] = w2
                    c = 2
            count[j] = c
            out[i] = total - slot_w[j, 0] - slot_w[j, 1]
            if c == 0:
                continue
            # shadow rays from just off the surface: lane j of each lamp's packet
            ox = points[i, 0] + offset * normals[i, 0]
            oy = points[i, 1] + offset * normals[i, 1]
            oz = points[i, 2] + offset * normals[i, 2]
            ex = np.float32((ox - shift[0]) * scale)
            ey = np.float32((oy - shift[1]) * scale)
            ez = np.float32((oz - shift[2]) * scale)
            for s in range(c):
                k = slot_lamp[j, s]
                dx = lamp_pos[k, 0] - ox
                dy = lamp_pos[k, 1] - oy
                dz = lamp_pos[k, 2] - oz
                r = np.sqrt(dx * dx + dy * dy + dz * dz)
                inv = 1.0 / r     # (float32 directions: as dx / r)
                embree.set_lane(fp, k * _PACKET + j, ex, ey, ez, np.float32(dx * inv),
                                np.float32(dy * inv), np.float32(dz * inv),
                                np.float32((r - offset) * scale))
                vp[8 * k + j] = -1
                if not lamp_used[k]:
                    lamp_used[k] = True
                    used[n_used] = k
                    n_used += 1
        for u in range(n_used):
            k = used[u]
            embree.occluded8(occluded8, handle, address(fp) + 4 * k * _PACKET,
                             address(vp) + 32 * k)
        for j in range(gn):
            for s in range(count[j]):
                if fp[slot_lamp[j, s] * _PACKET + j + 8 * embree.TFAR] >= 0:   # got through
                    out[g + j] += slot_w[j, s]
        for u in range(n_used):
            k = used[u]
            lamp_used[k] = False
            for j in range(8):
                vp[8 * k + j] = 0
        n_used = 0
    return out, fres


@numba.njit(cache=True)
def _mirror_rays(points, normals, dirs, fres, offset):
    """Indices of the hits with a mirror term and their reflected rays."""
    m = points.shape[0]
    n = 0
    for i in range(m):
        if fres[i] > 0.0:
            n += 1
    idx = np.empty(n, np.int64)
    org = np.empty((n, 3))
    refl = np.empty((n, 3))
    j = 0
    for i in range(m):
        if fres[i] <= 0.0:
            continue
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        c = -(dirs[i, 0] * nx + dirs[i, 1] * ny + dirs[i, 2] * nz)
        rx = dirs[i, 0] + 2.0 * c * nx
        ry = dirs[i, 1] + 2.0 * c * ny
        rz = dirs[i, 2] + 2.0 * c * nz
        inv = 1.0 / np.sqrt(rx * rx + ry * ry + rz * rz)
        idx[j] = i
        org[j, 0] = points[i, 0] + offset * nx
        org[j, 1] = points[i, 1] + offset * ny
        org[j, 2] = points[i, 2] + offset * nz
        refl[j, 0] = rx * inv
        refl[j, 1] = ry * inv
        refl[j, 2] = rz * inv
        j += 1
    return idx, org, refl


# -- shading -------------------------------------------------------------------
def _shade(scene: Scene, points, normals, dirs, material, distance, *, pixel_angle_rad,
           shadows: bool, reflections: bool) -> np.ndarray:
    """Radiance of hits given as packed arrays (every entry a hit)."""
    m = len(points)
    if m == 0:
        return np.zeros(0)
    mat, (data, offsets, sizes) = _tables(scene)
    lamp_pos = np.array([lp.position for lp in scene.lights], float).reshape(-1, 3)
    lamp_int = np.array([lp.intensity for lp in scene.lights], float)
    shift, scale = scene.embree_frame
    out, fres = _light(points, normals, dirs, material, distance, mat, data, offsets, sizes,
                       float(pixel_angle_rad or 0.0), lamp_pos, lamp_int, float(scene.ambient),
                       MAX_SHADOW_LAMPS if shadows else 0, SHADOW_MIN_FRACTION, reflections,
                       scene._embree.occluded8, scene._embree.handle, shift, scale,
                       SURFACE_OFFSET_M, *embree.scratch(len(lamp_pos)))
    if reflections and fres.any():
        mirror, org, refl = _mirror_rays(points, normals, dirs, fres, SURFACE_OFFSET_M)
        h2 = scene.cast(org, refl)
        l2 = _shade_hits(scene, h2, refl, distance[mirror], pixel_angle_rad=pixel_angle_rad,
                         shadows=False, reflections=False)
        out[mirror] += fres[mirror] * l2
    return out


def shade_visible(scene: Scene, hits: Hits, directions: np.ndarray, *,
                  pixel_angle_rad: float | None = None, shadows: bool = True,
                  reflections: bool = True) -> np.ndarray:
    """Visible radiance returned along each ray (linear units; 1 ≈ a white
    wall under the nominal light).

    Parameters
    ----------
    scene : Scene
    hits : Hits
        The rays' first hits.
    directions : (n, 3) float
        The unit ray directions (from the camera into the scene).
    pixel_angle_rad : float, optional
        Angle between neighbouring rays, radians: filters textures to the
        rays' footprint (mip-mapping) so that a fine texture far away does not
        alias; unfiltered when omitted.
    shadows : bool
        Cast shadow rays to the lamps (hard shadows); False lights every
        surface that faces a lamp.
    reflections : bool
        Add the one mirror bounce of mirror materials (glossy floors).

    Returns
    -------
    radiance : (n,) float
        0 where nothing was hit.
    """
    directions = np.asarray(directions, float).reshape(-1, 3)
    if len(directions) != len(hits.material):
        raise ValueError(f"{len(directions)} directions for {len(hits.material)} hits")

    def run(sl):
        part = Hits(hits.distance[sl], hits.points[sl], hits.normals[sl], hits.material[sl])
        return _shade_hits(scene, part, directions[sl], 0.0, pixel_angle_rad=pixel_angle_rad,
                           shadows=shadows, reflections=reflections)

    return np.concatenate(map_ray_chunks(run, len(directions)))


def _shade_hits(scene, hits, directions, travelled, *, pixel_angle_rad, shadows,
                reflections):
    """Pack the hits (when some rays missed) and shade them; ``travelled`` is
    the path length before these rays (for the texture footprint)."""
    hit = hits.hit
    out = np.zeros(len(hit))
    idx = np.flatnonzero(hit)
    if len(idx) == 0:
        return out
    if len(idx) == len(hit):  # every ray hit: no packing
        return _shade(scene, hits.points, hits.normals, np.ascontiguousarray(directions),
                      hits.material, hits.distance + travelled if np.any(travelled)
                      else hits.distance, pixel_angle_rad=pixel_angle_rad, shadows=shadows,
                      reflections=reflections)
    travelled = travelled[idx] if np.ndim(travelled) else travelled
    out[idx] = _shade(scene, hits.points[idx], hits.normals[idx], directions[idx],
                      hits.material[idx].astype(np.int64), hits.distance[idx] + travelled,
                      pixel_angle_rad=pixel_angle_rad, shadows=shadows,
                      reflections=reflections)
    return out
