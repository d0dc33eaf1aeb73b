"""First hits of a pinhole camera's rays, found by rasterising the triangles.

Every ray of a camera starts at its optical centre, so instead of tracing
each ray through a hierarchy (:meth:`Scene.cast`, Embree: ~100 ns a camera
ray here) each triangle is projected into the image once and tested only
against the rays of the pixels it covers (a z-buffer of ray distances).

The test is exact geometry in float64 (no fast math), per ray ``d`` and
triangle ``a, b, c`` (vertices relative to the optical centre): the ray's
line passes through the triangle iff ``d·(a×b)``, ``d·(b×c)``, ``d·(c×a)``
agree in sign; the triangle that shares an edge computes ``b×a = −(a×b)`` bit
for bit, so a ray on a shared edge finds one of the two and never slips
between them. The distance is the one :meth:`Scene.cast` computes (against
the triangle's plane, the same expression), so where both pick the same
triangle the hit is the same to the last bit. They may pick differently
only where two answers are equally right: a ray within float32 precision of
an edge, or two coplanar surfaces at one depth, where this keeps the first
triangle and Embree either (measured on the presets: 0.005-0.03 % of the
rays; docs/decisions/009-render-speed.md).

The image is cut into tiles of :data:`TILE_PX` pixels; a triangle goes into
the tiles its projected bounding box touches, skips a tile whose corner rays
show that no ray of the tile can be inside all three edges, and in each row
tests only the columns between its edges (:func:`_row_span`).
"""

from __future__ import annotations

import numba
import numpy as np

from bumperlab.world.pointers import data_pointer
from bumperlab.world.scene import Hits
from bumperlab.world.threads import map_ray_chunks

#: Tile edge, pixels.
TILE_PX = 16

#: Triangle points closer than this to the camera plane (metres) are left out
#: of a triangle's projected bounding box (they project far outside the image).
_NEAR_M = 1e-9

#: Pixels added around a projected bounding box and a tile's corner rays
#: (rounding of the projection and of the ray directions).
_MARGIN_PX = 0.01


@numba.njit(cache=True)
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@numba.njit(cache=True)
def _setup(verts, faces, face_normals, face_v0, origin, R, fx, fy, cx, cy, row0, row1,
           width):
    """Per triangle: edge normals, plane numerator, pixel bounding box (rows
    clipped to ``[row0, row1)``; ``box[f, 0] > box[f, 1]`` when unseen) and
    the edges as lines ``A u + B v + C >= 0`` of the image (pixels) inside
    which the triangle lies in front of the camera."""
    nf = faces.shape[0]
    edges = np.empty((nf, 9))
    lines = np.zeros((nf, 9))
    num = np.empty(nf)
    box = np.empty((nf, 4), np.int64)
    rel = np.empty((3, 3))
    q = np.empty((4, 3))
    ox, oy, oz = origin[0], origin[1], origin[2]
    for f in range(nf):
        nx, ny, nz = face_normals[f, 0], face_normals[f, 1], face_normals[f, 2]
        num[f] = (nx * (face_v0[f, 0] - ox) + ny * (face_v0[f, 1] - oy)
                  + nz * (face_v0[f, 2] - oz))
        box[f, 0], box[f, 1] = 1, 0
        if abs(num[f]) < 1e-12:     # plane through the optical centre: covers no pixel
            continue
        for k in range(3):
            v = faces[f, k]
            rel[k, 0] = verts[v, 0] - ox
            rel[k, 1] = verts[v, 1] - oy
            rel[k, 2] = verts[v, 2] - oz
        for k in range(3):
            a, b = k, (k + 1) % 3
            ex, ey, ez = _cross(rel[a, 0], rel[a, 1], rel[a, 2], rel[b, 0], rel[b, 1], rel[b, 2])
            edges[f, 3 * k], edges[f, 3 * k + 1], edges[f, 3 * k + 2] = ex, ey, ez
            # a ray hits in front where every edge has the sign of num
            sign = 1.0 if num[f] > 0 else -1.0
            la = sign * (ex * R[0, 0] + ey * R[1, 0] + ez * R[2, 0]) / fx
            lb = sign * (ex * R[0, 1] + ey * R[1, 1] + ez * R[2, 1]) / fy
            lines[f, 3 * k] = la
            lines[f, 3 * k + 1] = lb
            lines[f, 3 * k + 2] = (sign * (ex * R[0, 2] + ey * R[1, 2] + ez * R[2, 2])
                                   - la * cx - lb * cy)
        # optical frame, clipped in front of the camera plane
        m = 0
        umin, umax, vmin, vmax = np.inf, -np.inf, np.inf, -np.inf
        for k in range(3):
            a, b = k, (k + 1) % 3
            za = rel[a, 0] * R[0, 2] + rel[a, 1] * R[1, 2] + rel[a, 2] * R[2, 2]
            zb = rel[b, 0] * R[0, 2] + rel[b, 1] * R[1, 2] + rel[b, 2] * R[2, 2]
            pts = 0
            if za > _NEAR_M:
                for j in range(3):
                    q[pts, j] = rel[a, j]
                pts += 1
            if (za > _NEAR_M) != (zb > _NEAR_M):
                s = (_NEAR_M - za) / (zb - za)
                for j in range(3):
                    q[pts, j] = rel[a, j] + s * (rel[b, j] - rel[a, j])
                pts += 1
            for p in range(pts):
                x = q[p, 0] * R[0, 0] + q[p, 1] * R[1, 0] + q[p, 2] * R[2, 0]
                y = q[p, 0] * R[0, 1] + q[p, 1] * R[1, 1] + q[p, 2] * R[2, 1]
                z = max(q[p, 0] * R[0, 2] + q[p, 1] * R[1, 2] + q[p, 2] * R[2, 2], _NEAR_M)
                u = fx * x / z + cx
                w = fy * y / z + cy
                umin, umax = min(umin, u), max(umax, u)
                vmin, vmax = min(vmin, w), max(vmax, w)
                m += 1
        if m == 0:
            continue
        # pixel c holds rays from c - 0.5 to c + 0.5
        c_lo = max(umin - 0.5 - _MARGIN_PX, -1.0)
        c_hi = min(umax + 0.5 + _MARGIN_PX, float(width))
        r_lo = max(vmin - 0.5 - _MARGIN_PX, row0 - 1.0)
        r_hi = min(vmax + 0.5 + _MARGIN_PX, float(row1))
        box[f, 0] = max(int(np.ceil(r_lo)), row0)
        box[f, 1] = min(int(np.floor(r_hi)), row1 - 1)
        box[f, 2] = max(int(np.ceil(c_lo)), 0)
        box[f, 3] = min(int(np.floor(c_hi)), width - 1)
    return edges, num, box, lines


@numba.njit(cache=True, inline="always")
def _row_span(lines, f, r, ca, cb):
    """Columns of row ``r`` (within ``[ca, cb]``) whose pixels can hold a ray
    inside triangle ``f`` (pointer to the (f, 9) lines; any ray of the pixel
    square, with a margin): ``(first, last)``, empty when first > last."""
    v_lo = r - 0.5 - _MARGIN_PX
    v_hi = r + 0.5 + _MARGIN_PX
    u_lo, u_hi = ca - 1.0, cb + 1.0
    for k in range(3):
        la, lb, lc = lines[9 * f + 3 * k], lines[9 * f + 3 * k + 1], lines[9 * f + 3 * k + 2]
        c = lc + max(lb * v_lo, lb * v_hi)      # the row's best v for this edge
        if la > 0.0:
            u_lo = max(u_lo, -c / la)
        elif la < 0.0:
            u_hi = min(u_hi, -c / la)
        elif c < 0.0:
            return 1, 0
    if not u_lo <= u_hi:
        return 1, 0
    return (max(ca, int(np.ceil(u_lo - 0.5 - _MARGIN_PX))),
            min(cb, int(np.floor(u_hi + 0.5 + _MARGIN_PX))))


@numba.njit(cache=True)
def _corner_rays(R, fx, fy, cx, cy, r0, r1, c0, c1, out):
    """(4, 3) unnormalised world directions of a pixel rectangle's corners,
    into ``out``."""
    k = 0
    for v in (r0 - 0.5 - _MARGIN_PX, r1 + 0.5 + _MARGIN_PX):
        for u in (c0 - 0.5 - _MARGIN_PX, c1 + 0.5 + _MARGIN_PX):
            x, y = (u - cx) / fx, (v - cy) / fy
            for j in range(3):
                out[k, j] = R[j, 0] * x + R[j, 1] * y + R[j, 2]
            k += 1


@numba.njit(cache=True, inline="always")
def _misses_tile(edges, f, corners):
    """True when no ray through the tile can be inside all three edges: one
    edge is positive and another negative at all four corners (pointers to
    the (f, 9) edges and the (4, 3) corner rays)."""
    pos, neg = False, False
    for k in range(3):
        lo, hi = np.inf, -np.inf
        e = 9 * f + 3 * k
        for c in range(4):
            s = (edges[e] * corners[3 * c] + edges[e + 1] * corners[3 * c + 1]
                 + edges[e + 2] * corners[3 * c + 2])
            lo, hi = min(lo, s), max(hi, s)
        pos = pos or lo > 0.0
        neg = neg or hi < 0.0
    return pos and neg


@numba.njit(cache=True, nogil=True)
def _test_tiles(dirs, row0, row1, width, spp, R, fx, fy, cx, cy, face_normals, edges, num,
                box, lines, start, binned, corners, best_t, tri):
    """Test each tile's binned triangles against its rays: the nearest
    distance ``best_t`` and triangle ``tri`` of each ray, in place. Raw
    pointers only to the arguments (the caller keeps them alive)."""
    n_tr = (row1 - row0 + TILE_PX - 1) // TILE_PX
    n_tc = (width + TILE_PX - 1) // TILE_PX
    ep = data_pointer(edges)       # no reference counting in the loops below
    lp = data_pointer(lines)
    cp = data_pointer(corners)
    for a in range(n_tr):
        tr0 = row0 + a * TILE_PX
        tr1 = min(tr0 + TILE_PX, row1) - 1
        for b in range(n_tc):
            tc0 = b * TILE_PX
            tc1 = min(tc0 + TILE_PX, width) - 1
            _corner_rays(R, fx, fy, cx, cy, tr0, tr1, tc0, tc1, corners)
            for k in range(start[a * n_tc + b], start[a * n_tc + b + 1]):
                f = binned[k]
                if _misses_tile(ep, f, cp):
                    continue
                ra, rb = max(box[f, 0], tr0), min(box[f, 1], tr1)
                ca, cb = max(box[f, 2], tc0), min(box[f, 3], tc1)
                e = 9 * f
                nx, ny, nz = face_normals[f, 0], face_normals[f, 1], face_normals[f, 2]
                for r in range(ra, rb + 1):
                    c_first, c_last = _row_span(lp, f, r, ca, cb)
                    for i in range(((r - row0) * width + c_first) * spp,
                                   ((r - row0) * width + c_last + 1) * spp):
                        dx, dy, dz = dirs[i, 0], dirs[i, 1], dirs[i, 2]
                        s0 = ep[e] * dx + ep[e + 1] * dy + ep[e + 2] * dz
                        s1 = ep[e + 3] * dx + ep[e + 4] * dy + ep[e + 5] * dz
                        s2 = ep[e + 6] * dx + ep[e + 7] * dy + ep[e + 8] * dz
                        if not ((s0 >= 0.0 and s1 >= 0.0 and s2 >= 0.0)
                                or (s0 <= 0.0 and s1 <= 0.0 and s2 <= 0.0)):
                            continue
                        denom = nx * dx + ny * dy + nz * dz
                        if abs(denom) < 1e-12:
                            continue
                        t = num[f] / denom
                        if 0.0 < t < best_t[i]:
                            best_t[i] = t
                            tri[i] = f


@numba.njit(cache=True, nogil=True)
def _raster(dirs, row0, row1, width, spp, origin, R, fx, fy, cx, cy, verts, faces,
            face_normals, face_v0, tri_material):
    """First hits of the rays of rows ``[row0, row1)`` (``dirs`` holds just
    those, raster order, ``spp`` per pixel): the fields of :class:`Hits` and
    the hit triangle (-1: none)."""
    edges, num, box, lines = _setup(verts, faces, face_normals, face_v0, origin, R, fx, fy, cx, cy,
                             row0, row1, width)
    n = dirs.shape[0]
    best_t = np.full(n, np.inf)
    tri = np.full(n, -1, np.int64)
    # bin the triangles into tiles (in triangle order: a tie keeps the first)
    n_tr = (row1 - row0 + TILE_PX - 1) // TILE_PX
    n_tc = (width + TILE_PX - 1) // TILE_PX
    start = np.zeros(n_tr * n_tc + 1, np.int64)
    for f in range(faces.shape[0]):
        if box[f, 0] <= box[f, 1] and box[f, 2] <= box[f, 3]:
            for a in range((box[f, 0] - row0) // TILE_PX, (box[f, 1] - row0) // TILE_PX + 1):
                for b in range(box[f, 2] // TILE_PX, box[f, 3] // TILE_PX + 1):
                    start[a * n_tc + b + 1] += 1
    for k in range(n_tr * n_tc):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    binned = np.empty(start[-1], np.int64)
    for f in range(faces.shape[0]):
        if box[f, 0] <= box[f, 1] and box[f, 2] <= box[f, 3]:
            for a in range((box[f, 0] - row0) // TILE_PX, (box[f, 1] - row0) // TILE_PX + 1):
                for b in range(box[f, 2] // TILE_PX, box[f, 3] // TILE_PX + 1):
                    binned[fill[a * n_tc + b]] = f
                    fill[a * n_tc + b] += 1
    # A kernel of its own: it takes raw pointers to edges and lines, which
    # must be its arguments. numba frees a local array right after the last
    # statement that names it, so a pointer taken here would dangle.
    _test_tiles(dirs, row0, row1, width, spp, R, fx, fy, cx, cy, face_normals, edges, num,
                box, lines, start, binned, np.empty((4, 3)), best_t, tri)
    points = np.empty((n, 3))     # filled below, ray by ray (no second pass)
    normals = np.empty((n, 3))
    material = np.empty(n, np.int32)
    ox, oy, oz = origin[0], origin[1], origin[2]
    for i in range(n):
        f = tri[i]
        if f < 0:
            for a in range(3):
                points[i, a] = np.nan
                normals[i, a] = np.nan
            material[i] = -1
            continue
        tt = best_t[i]
        dx, dy, dz = dirs[i, 0], dirs[i, 1], dirs[i, 2]
        nx, ny, nz = face_normals[f, 0], face_normals[f, 1], face_normals[f, 2]
        s = -1.0 if nx * dx + ny * dy + nz * dz > 0 else 1.0
        points[i, 0] = ox + tt * dx
        points[i, 1] = oy + tt * dy
        points[i, 2] = oz + tt * dz
        normals[i, 0] = s * nx
        normals[i, 1] = s * ny
        normals[i, 2] = s * nz
        material[i] = tri_material[f]
    return best_t, points, normals, material, tri


def camera_first_hits(scene, camera, T_world_camera: np.ndarray, directions: np.ndarray, *,
                      row0: int = 0, samples_per_pixel: int = 1) -> Hits:
    """First hits of a pinhole camera's rays (what :meth:`Scene.cast` gives
    for rays from the optical centre), by rasterisation.

    Parameters
    ----------
    scene : Scene
    camera : bumperlab.geometry.PinholeCamera
    T_world_camera : (4, 4) float
        Pose of the optical frame; the rays start at its origin.
    directions : (rows * width * samples_per_pixel, 3) float
        Unit ray directions of whole image rows from ``row0`` on, raster
        order, the samples of a pixel consecutive; each ray must pass through
        its own pixel (within the pixel's square; as
        :meth:`PinholeCamera.pixel_rays` makes them).
    row0 : int
        Image row of the first direction.
    samples_per_pixel : int

    Returns
    -------
    Hits
    """
    d = np.ascontiguousarray(directions, np.float64).reshape(-1, 3)
    per_row = camera.width * samples_per_pixel
    if len(d) % per_row or row0 < 0 or row0 + len(d) // per_row > camera.height:
        raise ValueError(f"{len(d)} directions are not whole rows of the image from row {row0}")
    T = np.asarray(T_world_camera, np.float64)
    n_rows = len(d) // per_row
    if scene._face_normals is None or n_rows == 0:
        return scene.cast(T[:3, 3], d)
    R, origin = np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3])
    mesh = scene._cache.get("raster")
    if mesh is None:
        mesh = scene._cache["raster"] = (np.array(scene.mesh.vertices, np.float64),
                                         np.array(scene.mesh.faces, np.int64))
    verts, faces = mesh

    def run(sl):
        # whole rows: the chunk boundaries rounded to rows the same way on both sides
        a, b = (sl.start + per_row // 2) // per_row, (sl.stop + per_row // 2) // per_row
        if a == b:
            return np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, np.int32)
        out = _raster(d[a * per_row:b * per_row], row0 + a, row0 + b, camera.width,
                      samples_per_pixel, origin, R, float(camera.fx), float(camera.fy),
                      float(camera.cx), float(camera.cy), verts, faces, scene._face_normals,
                      scene._face_v0, scene._tri_material)
        return out[:4]

    parts = map_ray_chunks(run, len(d))
    if len(parts) == 1:
        return Hits(*parts[0])
    return Hits(*(np.concatenate(fields) for fields in zip(*parts)))
