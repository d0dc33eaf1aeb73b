"""Albedo textures mapped in world space.

A texture is a (512, 512) float image with mean 1 that multiplies a material's
albedo. It is a property of the surface, not of the viewer: it is looked up by
the *world* coordinates of the hit (triplanar mapping: the projection plane is
chosen by the dominant axis of the surface normal), so every camera sees the
same texture value at the same world point -- which is what lets stereo match.

Textures
--------
``brick``, ``gravel``, ``grass``
    Grey photographs shipped with scikit-image (``skimage.data``); the brick
    photograph is turned by 90 degrees so its courses run horizontally on a
    wall. Photographs are not periodic: the wrap-around leaves a seam every
    ``scale_m`` (like the joint between two panels).
``tiles``
    Procedural: 8 x 8 square tiles with dark grout lines and a tone that varies
    from tile to tile; periodic, so seamless.
``concrete``
    Procedural: multi-octave periodic value noise with dark pores (speckle).
``plain``
    Uniform paint: no modulation (value 1 everywhere).

Procedural textures are deterministic: each is drawn from a generator seeded
with a fixed number derived from its name. Images are built on first use and
cached (no work at import).

Filtering
---------
Every texture has a mip pyramid (2 x 2 box filter per level). Given the
footprint of a ray on the surface, :func:`texture_value` blends the two levels
around it (trilinear), which removes the aliasing a fine texture would
otherwise show at 10 m; without a footprint it samples the full-resolution
image bilinearly.
"""

from __future__ import annotations

import zlib
from functools import lru_cache

import numba
import numpy as np

from bumperlab.world.pointers import data_pointer

#: Names :func:`texture_value` knows.
TEXTURES = ("brick", "gravel", "grass", "concrete", "tiles", "plain")

#: Metres of surface covered by one texture image (sizes of the real things:
#: brick courses ~75 mm -> 10 courses per image; gravel stones ~2 cm; tiles
#: 0.3 m, 8 per image; concrete blotches ~0.1-1 m).
DEFAULT_SCALE_M = {"brick": 0.75, "gravel": 0.5, "grass": 0.6, "concrete": 2.0,
                   "tiles": 2.4, "plain": 1.0}

_SIZE = 512
_PHOTOS = ("brick", "gravel", "grass")


def _seed(name: str) -> int:
    return zlib.crc32(("bumperlab-texture-" + name).encode())


def _normalise(img: np.ndarray) -> np.ndarray:
    img = np.asarray(img, np.float64)
    return (img / img.mean()).astype(np.float32)


def _box_upsample_periodic(grid: np.ndarray, size: int) -> np.ndarray:
    """Bilinear, periodic upsampling of a (k, k) grid to (size, size)."""
    k = grid.shape[0]
    c = (np.arange(size) + 0.5) * k / size - 0.5
    i0 = np.floor(c).astype(int)
    f = c - i0
    i0 %= k
    i1 = (i0 + 1) % k
    # smoothstep weights: no visible grid creases between octaves
    f = f * f * (3.0 - 2.0 * f)
    rows = grid[i0] * (1 - f)[:, None] + grid[i1] * f[:, None]
    return rows[:, i0] * (1 - f)[None, :] + rows[:, i1] * f[None, :]


def _make_concrete() -> np.ndarray:
    rng = np.random.default_rng(_seed("concrete"))
    img = np.zeros((_SIZE, _SIZE))
    amp = 1.0
    for cells in (4, 8, 16, 32, 64, 128, 256):
        img += amp * _box_upsample_periodic(rng.standard_normal((cells, cells)), _SIZE)
        amp *= 0.6
    img = 1.0 + 0.12 * img / img.std()
    # pores and aggregate: a few percent of texels, darker or lighter,
    # each one texel wide
    speckle = rng.random((_SIZE, _SIZE))
    img[speckle < 0.03] *= 0.65
    img[speckle > 0.99] *= 1.25
    return _normalise(np.clip(img, 0.2, None))


def _make_tiles(n_tiles: int = 8, grout_px: int = 3) -> np.ndarray:
    rng = np.random.default_rng(_seed("tiles"))
    px = _SIZE // n_tiles
    tone = 1.0 + 0.08 * rng.standard_normal((n_tiles, n_tiles))
    img = np.kron(tone, np.ones((px, px)))
    img *= 1.0 + 0.02 * rng.standard_normal((_SIZE, _SIZE))  # glaze grain
    grout = (np.arange(_SIZE) % px) < grout_px
    img[grout, :] = 0.45
    img[:, grout] = 0.45
    return _normalise(img)


@lru_cache(maxsize=None)
def texture_image(name: str) -> np.ndarray:
    """The full-resolution modulation image of a texture.

    Parameters
    ----------
    name : str
        One of :data:`TEXTURES`.

    Returns
    -------
    image : (512, 512) float32
        Albedo multiplier with mean 1; read-only. Row index grows downwards
        (towards lower z on a wall).
    """
    if name not in TEXTURES:
        raise ValueError(f"unknown texture {name!r}; known: {', '.join(TEXTURES)}")
    if name == "plain":
        img = np.ones((_SIZE, _SIZE), np.float32)
    elif name in _PHOTOS:
        from skimage import data

        img = getattr(data, name)()
        if name == "brick":
            img = np.rot90(img)
        img = _normalise(img)
    elif name == "concrete":
        img = _make_concrete()
    else:
        img = _make_tiles()
    img = np.ascontiguousarray(img, np.float32)
    img.setflags(write=False)
    return img


@lru_cache(maxsize=None)
def _pyramid(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mip pyramid flattened into one array: (data, level offsets, level sizes)."""
    level = texture_image(name).astype(np.float32)
    data, offsets, sizes = [], [], []
    pos = 0
    while True:
        data.append(level.ravel())
        offsets.append(pos)
        sizes.append(level.shape[0])
        pos += level.size
        if level.shape[0] == 1:
            break
        level = 0.25 * (level[0::2, 0::2] + level[1::2, 0::2] + level[0::2, 1::2]
                        + level[1::2, 1::2])
    return (np.concatenate(data), np.asarray(offsets, np.int64), np.asarray(sizes, np.int64))


@lru_cache(maxsize=32)
def texture_atlas(names: tuple) -> tuple:
    """The mip pyramids of several textures packed for compiled kernels.

    Parameters
    ----------
    names : tuple of str
        Texture names; texture id ``i`` in the kernels is ``names[i]``.

    Returns
    -------
    data : (total,) float32
        All levels of all textures, row-major, one after the other.
    offsets : (t, levels) int64
        Start of each level in ``data`` (-1 past a texture's last level).
    sizes : (t, levels) int64
        Edge length of each level, texels.
    """
    pyramids = [_pyramid(n) for n in names]
    levels = max((len(p[1]) for p in pyramids), default=1)
    offsets = np.full((len(names), levels), -1, np.int64)
    sizes = np.ones((len(names), levels), np.int64)
    pos = 0
    for i, (data, offs, szs) in enumerate(pyramids):
        offsets[i, :len(offs)] = offs + pos
        sizes[i, :len(szs)] = szs
        pos += len(data)
    data = np.concatenate([p[0] for p in pyramids]) if pyramids else np.ones(1, np.float32)
    return data, offsets, sizes


@numba.njit(cache=True, inline="always", fastmath=True)
def _bilinear_wrap(data, offset, size, s, t):
    # data: pointer or array; s, t in [0, 1): texture coordinates; texel
    # centres at (i + 0.5) / size
    x = s * size - 0.5
    y = t * size - 0.5
    x0f = np.floor(x)
    y0f = np.floor(y)
    fx = x - x0f
    fy = y - y0f
    x0 = int(x0f)
    y0 = int(y0f)
    if x0 < 0:
        x0 += size
    if y0 < 0:
        y0 += size
    x1 = x0 + 1
    y1 = y0 + 1
    if x1 >= size:
        x1 -= size
    if y1 >= size:
        y1 -= size
    r0 = offset + y0 * size
    r1 = offset + y1 * size
    a = data[r0 + x0]
    b = data[r0 + x1]
    c = data[r1 + x0]
    d = data[r1 + x1]
    return (a + (b - a) * fx) * (1.0 - fy) + (c + (d - c) * fx) * fy


@numba.njit(cache=True, inline="always", fastmath=True)
def texture_at(data, offsets, sizes, levels, tex, px, py, pz, nx, ny, nz, scale_m, footprint,
               contrast):
    """:func:`sample_texture` for compiled kernels: ``data``, ``offsets`` and
    ``sizes`` are raw pointers to the atlas arrays
    (:func:`bumperlab.world.pointers.data_pointer`), ``levels`` the atlas's
    levels per texture (``offsets.shape[1]``)."""
    ax = abs(nx)
    ay = abs(ny)
    az = abs(nz)
    # Projection plane by the dominant normal axis; on walls the image's rows
    # run down the z axis.
    if az >= ax and az >= ay:
        s = px
        t = -py
    elif ax >= ay:
        s = -py
        t = -pz
    else:
        s = px
        t = -pz
    inv_scale = 1.0 / scale_m      # one division, not four
    s *= inv_scale
    t *= inv_scale
    s -= np.floor(s)
    t -= np.floor(t)
    size0 = sizes[tex * levels]
    texels = footprint * inv_scale * size0      # footprint in full-resolution texels
    if texels <= 1.0:
        val = _bilinear_wrap(data, offsets[tex * levels], size0, s, t)
    else:
        nlev = levels
        while offsets[tex * levels + nlev - 1] < 0:
            nlev -= 1
        lod = min(np.log2(texels), nlev - 1.0)
        l0 = int(lod)
        w = lod - l0
        val = _bilinear_wrap(data, offsets[tex * levels + l0],
                              sizes[tex * levels + l0], s, t)
        if w > 0.0 and l0 + 1 < nlev:
            val += w * (_bilinear_wrap(data, offsets[tex * levels + l0 + 1],
                                        sizes[tex * levels + l0 + 1], s, t)
                        - val)
    return 1.0 + contrast * (val - 1.0)




@numba.njit(cache=True, fastmath=True)
def sample_texture(data, offsets, sizes, tex, px, py, pz, nx, ny, nz, scale_m, footprint,
                   contrast):
    """Texture ``tex`` of an atlas at one world point (compiled; see
    :func:`texture_value` for the mapping).

    Parameters
    ----------
    data, offsets, sizes
        :func:`texture_atlas` output.
    tex : int
        Texture id: index into the atlas's names.
    px, py, pz : float
        The world point, metres.
    nx, ny, nz : float
        Surface normal there (only the dominant axis matters).
    scale_m : float
        Metres of surface per texture image.
    footprint : float
        Ray footprint on the surface, metres; selects the mip level
        (trilinear); <= one texel of the full image: no filtering.
    contrast : float
        Scales the modulation about 1.

    Returns
    -------
    float
        ``1 + contrast · (value − 1)``: the albedo multiplier.

    Notes
    -----
    The kernels inline :func:`texture_at` (the same lookup on raw pointers:
    see :mod:`bumperlab.world.pointers`); numba's on-disk cache does not
    notice when an inlined function changes, so delete ``world/__pycache__``
    after editing it.
    """
    return texture_at(data_pointer(data), data_pointer(offsets), data_pointer(sizes),
                      offsets.shape[1], tex, px, py, pz, nx, ny, nz, scale_m, footprint, contrast)


@numba.njit(cache=True, nogil=True)
def _sample_points(data, offsets, sizes, points, normals, scale_m, footprint, contrast):
    n = points.shape[0]
    out = np.empty(n)
    dp, op, sp = data_pointer(data), data_pointer(offsets), data_pointer(sizes)
    for i in range(n):
        f = 0.0
        if footprint.shape[0] > 0:
            f = footprint[i] if footprint.shape[0] > 1 else footprint[0]
        out[i] = texture_at(dp, op, sp, offsets.shape[1], 0, points[i, 0], points[i, 1],
                            points[i, 2], normals[i, 0], normals[i, 1], normals[i, 2], scale_m,
                            f, contrast)
    return out


def texture_value(name: str | None, points: np.ndarray, normals: np.ndarray, *,
                  scale_m: float, footprint_m=None, contrast: float = 1.0) -> np.ndarray:
    """Texture modulation at world points (triplanar, bilinear, wrap-around).

    Parameters
    ----------
    name : str or None
        One of :data:`TEXTURES`; ``None`` or ``"plain"`` give ones.
    points : (n, 3) float
        World points on the surface, metres.
    normals : (n, 3) float
        Surface normals there (either orientation: only the dominant axis is
        used, so a surface looks the same from both sides).
    scale_m : float
        Metres of surface covered by one texture image.
    footprint_m : float or (n,) float, optional
        Width of the ray's footprint on the surface, metres; selects the mip
        level (no filtering when omitted).
    contrast : float
        Scales the modulation about 1: ``1 + contrast * (value - 1)``
        (0 = plain, 1 = as the image).

    Returns
    -------
    value : (n,) float
        Albedo multiplier, mean ~1 over a large area.
    """
    points = np.ascontiguousarray(points, np.float64).reshape(-1, 3)
    if name is None or name == "plain":
        return np.ones(len(points))
    if not scale_m > 0:
        raise ValueError(f"scale_m must be positive, got {scale_m!r}")
    normals = np.ascontiguousarray(normals, np.float64).reshape(-1, 3)
    if footprint_m is None:
        fp = np.zeros(0)
    elif np.ndim(footprint_m) == 0:
        fp = np.full(1, float(footprint_m))
    else:
        fp = np.ascontiguousarray(footprint_m, np.float64).reshape(-1)
        if len(fp) != len(points):
            raise ValueError(f"footprint_m has {len(fp)} values for {len(points)} points")
    data, offsets, sizes = texture_atlas((name,))
    return _sample_points(data, offsets, sizes, points, normals, float(scale_m), fp,
                          float(contrast))  # (no threads: callers chunk their rays)
