"""Embree from compiled kernels: the same answers as embreex, and the pointer
helpers the kernels use."""

import ctypes

import numba
import numpy as np
import trimesh
from trimesh.ray import ray_pyembree

from bumperlab.world import embree
from bumperlab.world.pointers import aligned_pointer, call3, data_pointer
from bumperlab.world.scene import Material, Scene, SceneObject

MAT = Material("m", albedo=0.5, ir_albedo=0.5)


def _scene():
    boxes = [trimesh.creation.box(extents=(0.3, 0.3, 0.3),
                                  transform=trimesh.transformations.translation_matrix(p))
             for p in ((3, 0, 0), (5, 0.4, 0.2), (4, -0.5, -0.3))]
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.4)
    sphere.apply_translation((6, 0, 0))
    return Scene.from_objects([SceneObject(m, MAT) for m in (*boxes, sphere)])


def _rays(n, seed=0):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3)) * [0.05, 0.15, 0.15] + [1, 0, 0]
    return np.zeros((n, 3)), d / np.linalg.norm(d, axis=1, keepdims=True)


def test_first_hits_and_occlusion_are_embreex_answers():
    sc = _scene()
    o, d = _rays(20000)
    shift, scale = sc.embree_frame
    wrap = ray_pyembree._EmbreeWrap(sc.mesh.vertices, sc.mesh.faces, scale)  # embreex's scene
    np.testing.assert_array_equal(wrap.origin, shift)
    o32 = ((o - shift) * scale).astype(np.float32)
    d32 = d.astype(np.float32)
    words, mask = embree.scratch()
    prim, tfar = embree.first_hits(sc._embree.intersect1, sc._embree.handle, o, d, shift, scale,
                                   words)
    ref = wrap.scene.run(o32, d32, query="INTERSECT")
    assert (prim >= 0).mean() > 0.1 and (prim < 0).any()
    np.testing.assert_array_equal(prim, ref)
    np.testing.assert_array_equal(tfar[prim >= 0],
                                  wrap.scene.run(o32, d32, query="DISTANCE")[prim >= 0])
    # occlusion up to 4 m: boxes at 3-4 m block, the 5 m box and the sphere do not
    t32 = np.full(len(d), 4.0 * scale, np.float32)
    occ = embree.occluded_rays(sc._embree.occluded8, sc._embree.handle, o32, d32, t32, words,
                               mask)
    ref_occ = wrap.scene.run(o32, d32, query="OCCLUDED", dists=t32) >= 0
    assert 0 < occ.sum() < (prim >= 0).sum()
    np.testing.assert_array_equal(occ, ref_occ)
    np.testing.assert_array_equal(sc.occluded(o, d, 4.0), ref_occ)


def test_the_library_is_embree_4_and_scenes_own_their_handle():
    assert embree.library().rtcGetDeviceProperty.restype is ctypes.c_ssize_t
    sc = _scene()
    assert sc._embree.handle and sc._embree.intersect1 == embree.function_address("rtcIntersect1")
    assert Scene.from_objects([])._embree is None


@numba.njit
def _sum_and_set(a, b):
    p = data_pointer(a)
    total = 0.0
    for i in range(a.shape[0]):
        total += p[i]
    p[0] = -1.0
    q = aligned_pointer(b, np.uint32)
    q[0] = 7
    return total


def test_data_pointer_reads_and_writes_the_array_and_aligned_pointer_aligns():
    a = np.arange(10.0)
    b = np.zeros(32, np.float32)
    assert _sum_and_set(a, b) == 45.0 and a[0] == -1.0
    at = np.flatnonzero(b.view(np.uint32) == 7)
    assert len(at) == 1 and (b.ctypes.data + 4 * at[0]) % 64 == 0


_CALLBACK = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)


@numba.njit
def _call(fn, a, b, c):
    call3(fn, a, b, c)


def test_call3_calls_a_c_function_by_address_with_its_arguments():
    seen = []
    cb = _CALLBACK(lambda a, b, c: seen.append((a, b, c)))
    _call(ctypes.cast(cb, ctypes.c_void_p).value, 11, 22, 33)
    assert seen == [(11, 22, 33)]
