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
lanes in a row. Buffers are aligned to 64 bytes (:func:`aligned_buffer`).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import glob
import os
from functools import lru_cache

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from bumperlab.errors import BumperlabError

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
                             "(pip install 'embreex>=4.3')") from exc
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
                         f"{', '.join(paths) or 'nothing'}); pip install 'embreex>=4.3'")


def function_address(name: str) -> int:
    """Address of an Embree function, for :func:`call3` / :func:`call4`.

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


# -- calls from compiled code --------------------------------------------------
def _void_call(n_args):
    def typer(typingctx, fn, *args):
        if not all(isinstance(a, types.Integer) for a in (fn, *args)):
            return None

        def codegen(context, builder, sig, llargs):
            i64 = ir.IntType(64)
            fnty = ir.FunctionType(ir.VoidType(), [i64] * n_args)
            target = builder.inttoptr(llargs[0], fnty.as_pointer())
            builder.call(target, [builder.zext(a, i64) if a.type.width < 64 else a
                                  for a in llargs[1:]])
            return context.get_dummy_value()

        return types.void(fn, *args), codegen
    return typer


@intrinsic
def call3(typingctx, fn, a, b, c):
    """Call the C function at address ``fn`` as ``void fn(a, b, c)`` (pointers
    and handles as 64-bit integers)."""
    return _void_call(3)(typingctx, fn, a, b, c)


@intrinsic
def call4(typingctx, fn, a, b, c, d):
    """Call the C function at address ``fn`` as ``void fn(a, b, c, d)``."""
    return _void_call(4)(typingctx, fn, a, b, c, d)


@numba.njit(cache=True, inline="always")
def aligned_buffer(words):
    """A float32 buffer, the word offset where its 64-byte aligned part
    starts, and its uint32 view."""
    buf = np.zeros(words + 16, np.float32)
    base = ((64 - buf.ctypes.data % 64) % 64) // 4
    return buf, base, buf.view(np.uint32)


@numba.njit(cache=True, inline="always")
def set_ray(buf, ubuf, at, stride, ox, oy, oz, dx, dy, dz, tfar):
    """Write one ray (Embree frame, float32) at word ``at`` of a buffer whose
    words of one ray lie ``stride`` apart (1 for a single ray, 8 in a packet)."""
    buf[at] = ox
    buf[at + stride] = oy
    buf[at + 2 * stride] = oz
    buf[at + 3 * stride] = 0.0
    buf[at + 4 * stride] = dx
    buf[at + 5 * stride] = dy
    buf[at + 6 * stride] = dz
    buf[at + 7 * stride] = 0.0
    buf[at + 8 * stride] = tfar
    ubuf[at + 9 * stride] = INVALID_ID   # mask: every geometry
    ubuf[at + 10 * stride] = 0
    ubuf[at + 11 * stride] = 0


@numba.njit(cache=True, inline="always")
def intersect1(fn, scene, buf, ubuf, base, ox, oy, oz, dx, dy, dz, tfar):
    """First hit of one ray (float32, Embree frame): ``(primID or -1, tfar)``."""
    set_ray(buf, ubuf, base, 1, ox, oy, oz, dx, dy, dz, tfar)
    for w in range(_PRIM_ID, RAYHIT_WORDS):
        ubuf[base + w] = INVALID_ID
    call3(fn, scene, buf.ctypes.data + 4 * base, 0)
    prim = ubuf[base + _PRIM_ID]
    return (-1 if prim == INVALID_ID else np.int64(prim)), buf[base + TFAR]


@numba.njit(cache=True, inline="always")
def occluded8(fn, scene, buf, base, valid, vbase):
    """Occlusion query of the packet in ``buf`` (lanes where ``valid`` is -1);
    a lane's tfar becomes -inf where it is occluded."""
    call4(fn, valid.ctypes.data + 4 * vbase, scene, buf.ctypes.data + 4 * base, 0)


@numba.njit(cache=True, nogil=True)
def first_hits(fn, scene, origins, directions, shift, scale):
    """primID (-1: miss) and Embree's tfar (float32, Embree units) of world
    rays, float64 in, converted as embreex's callers do."""
    n = directions.shape[0]
    prim = np.empty(n, np.int64)
    tfar = np.empty(n, np.float32)
    buf, base, ubuf = aligned_buffer(RAYHIT_WORDS)
    for i in range(n):
        prim[i], tfar[i] = intersect1(
            fn, scene, buf, ubuf, base, np.float32((origins[i, 0] - shift[0]) * scale),
            np.float32((origins[i, 1] - shift[1]) * scale),
            np.float32((origins[i, 2] - shift[2]) * scale), np.float32(directions[i, 0]),
            np.float32(directions[i, 1]), np.float32(directions[i, 2]), np.float32(1e37))
    return prim, tfar


@numba.njit(cache=True, nogil=True)
def occluded_rays(fn, scene, o32, d32, t32):
    """Occlusion of rays already in the Embree frame, in packets of 8:
    ``True`` where something lies within ``t32``."""
    n = d32.shape[0]
    out = np.zeros(n, np.bool_)
    buf, base, ubuf = aligned_buffer(8 * RAY_WORDS)
    valid = np.zeros(8 + 16, np.int32)
    vbase = ((64 - valid.ctypes.data % 64) % 64) // 4
    for s in range(0, n, 8):
        m = min(8, n - s)
        for lane in range(8):
            valid[vbase + lane] = -1 if lane < m else 0
            if lane < m:
                i = s + lane
                set_ray(buf, ubuf, base + lane, 8, o32[i, 0], o32[i, 1], o32[i, 2], d32[i, 0],
                        d32[i, 1], d32[i, 2], t32[i])
        occluded8(fn, scene, buf, base, valid, vbase)
        for lane in range(m):
            out[s + lane] = buf[base + TFAR * 8 + lane] < 0
    return out
