"""Embree 4 called from compiled kernels, on rays the kernels build themselves.

embreex (trimesh's wrapper) takes float32 arrays and casts them one by one:
every query needs its rays copied into new arrays first, and no packet query
is exposed. This module loads the Embree library that embreex ships, builds
a scene of the same float32 triangles with the same flag (robust: watertight
edges, as embreex sets it) and hands numba kernels the addresses of
``rtcIntersect1`` and ``rtcOccluded8``: a kernel fills a ray in place, calls
Embree without the GIL and reads the answer, with no temporary array. The
answers are Embree's own, so they are those embreex gives (same triangles,
same occlusion; see the tests).

Shadow rays go in packets of 8 (``rtcOccluded8``), which costs about half of
one query per ray when the 8 rays run to the same lamp from neighbouring
points; first hits go one ray at a time (``rtcIntersect1``): packets gave no
gain on camera rays.

Buffers follow Embree 4's layouts (``rtcore_ray.h``): a ray is 12 words
(origin, tnear, direction, time, tfar, mask, id, flags), a hit follows it
(normal, u, v, primID, geomID, instID); a packet stores each word for its 8
lanes in a row. Kernels keep them in scratch arrays their caller makes
(:func:`scratch`), aligned to 64 bytes, and fill them through raw pointers
(:mod:`bumperlab.world.pointers`).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import glob
import os
from functools import lru_cache

import numba
import numpy as np

from bumperlab.errors import BumperlabError
from bumperlab.world.pointers import aligned_pointer, call3, call4

#: Embree's "no geometry" id (primID and geomID of a miss).
INVALID_ID = 0xFFFFFFFF

_ROBUST = 1 << 2                    # RTC_SCENE_FLAG_ROBUST
_TRIANGLE = 0                       # RTC_GEOMETRY_TYPE_TRIANGLE
_INDEX, _VERTEX = 0, 1              # RTC_BUFFER_TYPE_*
_UINT3, _FLOAT3 = 0x5003, 0x9003    # RTC_FORMAT_*
_VERSION_MAJOR = 1                  # RTC_DEVICE_PROPERTY_VERSION_MAJOR
#: words of one ray and of one ray with its hit (the hit has 8 or 9 words)
RAY_WORDS, RAYHIT_WORDS = 12, 24
_PRIM_ID = 17                       # word of primID in a ray-hit
TFAR = 8                           # word of tfar in a ray
_P = ctypes.c_void_p


def _candidates() -> list:
    import embreex

    here = os.path.dirname(embreex.__file__)
    found = []
    for pattern in ("../embreex.libs/libembree4*", ".dylibs/libembree4*", "libembree4*",
                    "embree4*.dll", "../embreex.libs/embree4*.dll"):
        found += sorted(glob.glob(os.path.join(here, pattern)))
    name = ctypes.util.find_library("embree4")
    return found + ([name] if name else [])


@lru_cache(maxsize=1)
def library() -> ctypes.CDLL:
    """The Embree 4 library embreex ships, with the argument types set.

    Returns
    -------
    ctypes.CDLL

    Raises
    ------
    BumperlabError
        No loadable Embree 4 library (embreex missing or older than 4).
    """
    try:
        paths = _candidates()
    except ImportError as exc:
        raise BumperlabError("embreex is not installed: ray casting needs Embree "
                             "(pip install 'embreex>=4.4')") from exc
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name, res, args in (
                ("rtcNewDevice", _P, [ctypes.c_char_p]), ("rtcReleaseDevice", None, [_P]),
                ("rtcGetDeviceProperty", ctypes.c_ssize_t, [_P, ctypes.c_int]),
                ("rtcGetDeviceError", ctypes.c_int, [_P]),
                ("rtcNewScene", _P, [_P]), ("rtcSetSceneFlags", None, [_P, ctypes.c_int]),
                ("rtcCommitScene", None, [_P]), ("rtcReleaseScene", None, [_P]),
                ("rtcNewGeometry", _P, [_P, ctypes.c_int]),
                ("rtcSetNewGeometryBuffer", _P, [_P, ctypes.c_int, ctypes.c_uint, ctypes.c_int,
                                                 ctypes.c_size_t, ctypes.c_size_t]),
                ("rtcCommitGeometry", None, [_P]), ("rtcAttachGeometry", ctypes.c_uint, [_P, _P]),
                ("rtcReleaseGeometry", None, [_P])):
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args
        return lib
    raise BumperlabError("no Embree 4 library found beside embreex (tried "
                         f"{', '.join(paths) or 'nothing'}); pip install 'embreex>=4.4'")


def function_address(name: str) -> int:
    """Address of an Embree function, for the kernels
    (:func:`bumperlab.world.pointers.call3` / ``call4``).

    Parameters
    ----------
    name : str
        ``"rtcIntersect1"`` or ``"rtcOccluded8"`` (any exported function).

    Returns
    -------
    int
    """
    return ctypes.cast(getattr(library(), name), ctypes.c_void_p).value


class EmbreeScene:
    """An Embree scene of float32 triangles (robust traversal), owned here.

    Parameters
    ----------
    vertices : (v, 3) float32
        Vertices in Embree's frame.
    faces : (f, 3) int
        Vertex indices of each triangle.

    Attributes
    ----------
    handle : int
        The ``RTCScene`` pointer the kernels take.
    intersect1, occluded8 : int
        Addresses of ``rtcIntersect1`` and ``rtcOccluded8``.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        lib = self._lib = library()
        self._device = lib.rtcNewDevice(None)
        if not self._device or lib.rtcGetDeviceProperty(self._device, _VERSION_MAJOR) != 4:
            raise BumperlabError("the Embree library beside embreex is not Embree 4")
        scene = lib.rtcNewScene(self._device)
        lib.rtcSetSceneFlags(scene, _ROBUST)
        geom = lib.rtcNewGeometry(self._device, _TRIANGLE)
        v = np.asarray(vertices, np.float32)
        f = np.asarray(faces, np.uint32)
        vbuf = lib.rtcSetNewGeometryBuffer(geom, _VERTEX, 0, _FLOAT3, 16, len(v))
        fbuf = lib.rtcSetNewGeometryBuffer(geom, _INDEX, 0, _UINT3, 12, len(f))
        vview = np.ctypeslib.as_array((ctypes.c_float * (4 * len(v))).from_address(vbuf))
        vview.reshape(-1, 4)[:, :3] = v
        vview.reshape(-1, 4)[:, 3] = 0.0
        np.ctypeslib.as_array((ctypes.c_uint32 * (3 * len(f))).from_address(fbuf))[:] = f.ravel()
        lib.rtcCommitGeometry(geom)
        lib.rtcAttachGeometry(scene, geom)
        lib.rtcReleaseGeometry(geom)
        lib.rtcCommitScene(scene)
        if lib.rtcGetDeviceError(self._device):
            raise BumperlabError("Embree could not build the scene")
        self.handle = int(scene)
        self.intersect1 = function_address("rtcIntersect1")
        self.occluded8 = function_address("rtcOccluded8")

    def __del__(self):
        lib = getattr(self, "_lib", None)
        if lib is not None and getattr(self, "handle", None):
            lib.rtcReleaseScene(self.handle)
        if lib is not None and getattr(self, "_device", None):
            lib.rtcReleaseDevice(self._device)


# -- queries from compiled code -------------------------------------------------
def scratch(packets: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Scratch space of one kernel call that queries Embree (one per call, so
    threads never share it).

    Parameters
    ----------
    packets : int
        8-ray packets it must hold (at least one).

    Returns
    -------
    words : (8 * RAYHIT_WORDS * packets + 16,) float32
        Room for an aligned ray-hit or the packets, one after the other.
    mask : (8 * packets + 16,) int32
        Room for the packets' aligned lane masks.
    """
    k = max(1, int(packets))
    return np.zeros(8 * RAYHIT_WORDS * k + 16, np.float32), np.zeros(8 * k + 16, np.int32)


@numba.njit(cache=True, inline="always")
def set_ray(fp, up, at, stride, ox, oy, oz, dx, dy, dz, tfar):
    """Write one ray (Embree frame, float32) at word ``at`` of a buffer
    (pointers ``fp`` / ``up`` as float32 / uint32) whose words of one ray lie
    ``stride`` apart (1 for a single ray, 8 in a packet)."""
    fp[at] = ox
    fp[at + stride] = oy
    fp[at + 2 * stride] = oz
    fp[at + 3 * stride] = 0.0
    fp[at + 4 * stride] = dx
    fp[at + 5 * stride] = dy
    fp[at + 6 * stride] = dz
    fp[at + 7 * stride] = 0.0
    fp[at + 8 * stride] = tfar
    up[at + 9 * stride] = INVALID_ID   # mask: every geometry
    up[at + 10 * stride] = 0
    up[at + 11 * stride] = 0


@numba.njit(cache=True, inline="always")
def packets(words, mask, n):
    """``n`` 8-ray packets in scratch space (:func:`scratch`), each
    ``8 * RAY_WORDS`` words after the last, with the words no query changes
    set (tnear, time, mask, id, flags) and every lane off: pointers to the
    words (float32) and to the lane masks (int32, 8 a packet);
    :func:`set_lane` fills a ray."""
    fp = aligned_pointer(words, np.float32)
    up = aligned_pointer(words, np.uint32)
    vp = aligned_pointer(mask, np.int32)
    for lane in range(8 * max(n, 1)):
        set_ray(fp, up, (lane // 8) * 8 * RAY_WORDS + lane % 8, 8, 0.0, 0.0, 0.0, 0.0, 0.0,
                0.0, 0.0)
        vp[lane] = 0
    return fp, vp


@numba.njit(cache=True, inline="always")
def set_lane(fp, lane, ox, oy, oz, dx, dy, dz, tfar):
    """Origin, direction and length of one ray of a packet (float32, Embree
    frame); ``lane``: the packet's first word plus the lane."""
    fp[lane] = ox
    fp[lane + 8] = oy
    fp[lane + 16] = oz
    fp[lane + 32] = dx
    fp[lane + 40] = dy
    fp[lane + 48] = dz
    fp[lane + 8 * TFAR] = tfar


@numba.njit(cache=True, inline="always")
def occluded8(fn, scene, fp, vp):
    """Occlusion query of a packet (pointer or address ``fp``; lanes whose
    mask at ``vp`` is -1); a lane's tfar (``fp[lane + 8 * TFAR]``) becomes
    -inf where something is in the way."""
    call4(fn, vp, scene, fp, 0)


@numba.njit(cache=True, inline="always")
def intersect1(fn, scene, fp, up, ox, oy, oz, dx, dy, dz, tfar):
    """First hit of one ray (float32, Embree frame) in aligned scratch words:
    ``(primID or -1, tfar)``."""
    set_ray(fp, up, 0, 1, ox, oy, oz, dx, dy, dz, tfar)
    for w in range(_PRIM_ID, RAYHIT_WORDS):
        up[w] = INVALID_ID
    call3(fn, scene, fp, 0)
    prim = up[_PRIM_ID]
    return (-1 if prim == INVALID_ID else np.int64(prim)), fp[TFAR]


@numba.njit(cache=True, nogil=True)
def first_hits(fn, scene, origins, directions, shift, scale, words):
    """primID (-1: miss) and Embree's tfar (float32, Embree units) of world
    rays, float64 in, converted as embreex's callers do; ``words`` from
    :func:`scratch`."""
    n = directions.shape[0]
    prim = np.empty(n, np.int64)
    tfar = np.empty(n, np.float32)
    fp = aligned_pointer(words, np.float32)
    up = aligned_pointer(words, np.uint32)
    for i in range(n):
        prim[i], tfar[i] = intersect1(
            fn, scene, fp, up, np.float32((origins[i, 0] - shift[0]) * scale),
            np.float32((origins[i, 1] - shift[1]) * scale),
            np.float32((origins[i, 2] - shift[2]) * scale), np.float32(directions[i, 0]),
            np.float32(directions[i, 1]), np.float32(directions[i, 2]), np.float32(1e37))
    return prim, tfar


@numba.njit(cache=True, nogil=True)
def occluded_rays(fn, scene, o32, d32, t32, words, mask):
    """Occlusion of rays already in the Embree frame, in packets of 8:
    ``True`` where something lies within ``t32``; scratch from :func:`scratch`."""
    n = d32.shape[0]
    out = np.zeros(n, np.bool_)
    fp, vp = packets(words, mask, 1)
    for s in range(0, n, 8):
        m = min(8, n - s)
        for lane in range(8):
            vp[lane] = -1 if lane < m else 0
            if lane < m:
                i = s + lane
                set_lane(fp, lane, o32[i, 0], o32[i, 1], o32[i, 2], d32[i, 0], d32[i, 1],
                         d32[i, 2], t32[i])
        occluded8(fn, scene, fp, vp)
        for lane in range(m):
            out[s + lane] = fp[lane + 8 * TFAR] < 0
    return out
