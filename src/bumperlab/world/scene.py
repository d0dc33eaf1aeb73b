"""The simulated world: triangle meshes with materials, lights, and ray casting.

Ray casting runs in Embree through trimesh's ``embreex`` wrapper (one call for
millions of rays). Work on many rays is split into chunks over
:func:`ray_threads` threads (:func:`map_ray_chunks`): Embree and our compiled
kernels (``nogil``) release the GIL, and a chunk never splits again, so there
is no nested pool and no OpenMP worker spinning between the two. trimesh
silently falls back to a slow pure-numpy caster when embreex is missing;
:data:`RAY_BACKEND` records which one is in use and :func:`_build_intersector`
refuses the fallback.

Embree works in float32 on a copy of the mesh that trimesh rescales to about
100 units; every hit distance is recomputed in float64 against the hit
triangle's plane, so a distance is as exact as the mesh (see
:data:`bumperlab.rig.primitives.MESH_TOLERANCE_M`).

A sensor sees a hit as a distance, a point, a normal and surface properties
(:class:`Material`); it never learns which object it hit. Only the evaluator
may ask a scene for the owner of a hit (:meth:`Scene.cast_owner`).
"""

from __future__ import annotations

import logging
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import lru_cache

import numba
import numpy as np
import trimesh
from trimesh.ray import ray_pyembree

from bumperlab.errors import BumperlabError

RAY_BACKEND = "embree" if trimesh.ray.has_embree else "missing"

log = logging.getLogger(__name__)

#: Below this many rays per chunk a call runs in the calling thread only.
_MIN_RAYS_PER_THREAD = 16384

_threads = [min(2, os.cpu_count() or 1)]
_local = threading.local()


def ray_threads() -> int:
    """Number of threads ray work splits over.

    Returns
    -------
    int
        As set by :func:`set_ray_threads`; default min(2, CPU cores).
    """
    return _threads[0]


def set_ray_threads(n: int) -> None:
    """Set the number of ray threads.

    Results do not depend on it: every ray is cast and shaded on its own.

    Parameters
    ----------
    n : int
        Threads, >= 1 (1 = the calling thread only).

    Raises
    ------
    ValueError
        ``n`` not a positive integer.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"thread count must be a positive integer, got {n!r}")
    _threads[0] = int(n)


@lru_cache(maxsize=8)
def _pool(n: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(max_workers=n, thread_name_prefix="bumperlab-rays")


# A forked child (the demo's and the campaign's process pools) inherits the
# pools without their threads and would wait for them forever: it starts
# with none and makes its own.
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_pool.cache_clear)


def _in_chunk(fn, sl):
    _local.busy = True
    try:
        return fn(sl)
    finally:
        _local.busy = False


def map_ray_chunks(fn, n: int) -> list:
    """Apply ``fn(slice)`` to contiguous chunks of ``n`` rays, in parallel.

    Parameters
    ----------
    fn : callable
        Takes a ``slice`` of the rays and returns that chunk's result.
    n : int
        Number of rays.

    Returns
    -------
    list
        The chunks' results in ray order (one item when the work is small,
        single-threaded, or already inside a chunk).
    """
    k = max(1, min(ray_threads(), n // _MIN_RAYS_PER_THREAD))
    if k == 1 or getattr(_local, "busy", False):
        return [fn(slice(0, n))]
    bounds = np.linspace(0, n, k + 1).astype(int)
    slices = [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:])]
    return list(_pool(k).map(lambda sl: _in_chunk(fn, sl), slices))


@dataclass(frozen=True)
class Material:
    """Optical properties of a surface.

    Attributes
    ----------
    name : str
    albedo : float
        Diffuse reflectance in the visible band, 0–1.
    ir_albedo : float
        Diffuse reflectance in the near infrared (~850 nm), 0–1.
    specular : float
        Weight of the (Blinn–Phong) specular lobe, 0–1; glossy floors, glossy
        black paint.
    shininess : float
        Blinn–Phong exponent of the specular lobe.
    retro : float
        Retro-reflective gain (a reflector returns ``retro`` times a white
        Lambertian surface towards the source); 0 for ordinary surfaces.
    texture : str or None
        Name of a texture (see :mod:`bumperlab.world.textures`) that modulates
        the albedo, mapped in world space.
    texture_scale_m : float
        Metres covered by one texture image.
    mirror : float
        Fresnel reflectance at normal incidence (Schlick's R0) of a clear,
        smooth coat that mirrors the scene (one bounce); 0 = no mirror image.
        Glossy floors ~0.03, clear-coated paint 0.04.
    """

    name: str
    albedo: float
    ir_albedo: float
    specular: float = 0.0
    shininess: float = 30.0
    retro: float = 0.0
    texture: str | None = None
    texture_scale_m: float = 1.0
    mirror: float = 0.0


@dataclass(frozen=True)
class PointLight:
    """An isotropic point lamp.

    Attributes
    ----------
    position : (3,) float
        World position, metres.
    intensity : float
        Radiant intensity in scene units: irradiance at 1 m is ``intensity``.
    """

    position: tuple[float, float, float]
    intensity: float


@dataclass(frozen=True)
class Hits:
    """Result of casting n rays.

    Attributes
    ----------
    distance : (n,) float
        Distance along the (unit) ray to the first hit, metres; ``inf`` where
        nothing was hit.
    points : (n, 3) float
        Hit points (world frame); ``nan`` where nothing was hit.
    normals : (n, 3) float
        Unit surface normals, turned to face the incoming ray; ``nan`` where
        nothing was hit.
    material : (n,) int
        Index into :attr:`Scene.materials`; -1 where nothing was hit.
    """

    distance: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    material: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        """(n,) bool, True where the ray hit a surface."""
        return self.material >= 0


@dataclass(frozen=True)
class SceneObject:
    """A mesh with one material.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        World frame, metres.
    material : Material
    owner : str
        Names the object for the evaluator and ground truth only
        (:meth:`Scene.cast_owner`); environment parts are ``"background"``.
    """

    mesh: trimesh.Trimesh
    material: Material
    owner: str = "background"


def _build_intersector(mesh: trimesh.Trimesh):
    if RAY_BACKEND != "embree":
        raise BumperlabError("embreex is not installed: ray casting needs Embree "
                             "(pip install embreex); refusing trimesh's slow fallback")
    return ray_pyembree.RayMeshIntersector(mesh)


@numba.njit(cache=True, nogil=True)
def _resolve_hits(origins, directions, tri, face_normals, face_v0, tri_material):
    """Float64 distance, point, ray-facing normal and material of each hit."""
    n = tri.shape[0]
    t = np.full(n, np.inf)
    points = np.full((n, 3), np.nan)
    normals = np.full((n, 3), np.nan)
    material = np.full(n, -1, np.int32)
    degenerate = np.zeros(n, np.bool_)
    for i in range(n):
        f = tri[i]
        if f < 0:
            continue
        nx, ny, nz = face_normals[f, 0], face_normals[f, 1], face_normals[f, 2]
        dx, dy, dz = directions[i, 0], directions[i, 1], directions[i, 2]
        ox, oy, oz = origins[i, 0], origins[i, 1], origins[i, 2]
        denom = nx * dx + ny * dy + nz * dz
        if abs(denom) < 1e-12:
            degenerate[i] = True
            continue
        tt = (nx * (face_v0[f, 0] - ox) + ny * (face_v0[f, 1] - oy)
              + nz * (face_v0[f, 2] - oz)) / denom
        t[i] = tt
        points[i, 0] = ox + tt * dx
        points[i, 1] = oy + tt * dy
        points[i, 2] = oz + tt * dz
        s = -1.0 if denom > 0 else 1.0
        normals[i, 0] = s * nx
        normals[i, 1] = s * ny
        normals[i, 2] = s * nz
        material[i] = tri_material[f]
    return t, points, normals, material, degenerate


@numba.njit(cache=True, nogil=True)
def _to_embree_frame(origins, directions, shift, scale):
    n = directions.shape[0]
    o32 = np.empty((n, 3), np.float32)
    d32 = np.empty((n, 3), np.float32)
    for i in range(n):
        for j in range(3):
            o32[i, j] = (origins[i, j] - shift[j]) * scale
            d32[i, j] = directions[i, j]
    return o32, d32


@dataclass
class Scene:
    """Meshes, materials and lights; casts rays with Embree.

    Build it with :meth:`from_objects`.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        Every object's mesh in one, world frame, metres.
    materials : tuple of Material
        The distinct materials, in order of first use; ``Hits.material``
        indexes it.
    lights : tuple of PointLight
    ambient : float
        Visible ambient irradiance (units of a lamp's irradiance at 1 m).
    ambient_ir : float
        Near-infrared ambient irradiance (daylight), the same units.
    owners : tuple of str
        The distinct owners, in order of first use.
    """

    mesh: trimesh.Trimesh
    materials: tuple
    lights: tuple
    ambient: float
    ambient_ir: float
    _tri_material: np.ndarray = field(repr=False)
    _tri_owner: np.ndarray = field(repr=False)
    owners: tuple = ()
    _intersector: object = field(default=None, repr=False)
    _face_normals: np.ndarray = field(default=None, repr=False)
    _face_v0: np.ndarray = field(default=None, repr=False)
    _wrap: object = field(default=None, repr=False)
    #: per-scene tables the shading builds once (materials, texture atlas)
    _cache: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_objects(cls, objects, *, lights=(), ambient: float = 0.2,
                     ambient_ir: float = 0.0) -> "Scene":
        """Assemble a scene.

        Parameters
        ----------
        objects : sequence of SceneObject
        lights : sequence of PointLight
        ambient : float
            Visible ambient irradiance (same units as a lamp at 1 m).
        ambient_ir : float
            Near-infrared ambient irradiance (sunlight through windows).

        Returns
        -------
        Scene
            Materials and owners deduplicated by equality; an empty scene
            (no objects) hits nothing.

        Raises
        ------
        BumperlabError
            Objects given but Embree (embreex) is not installed.
        """
        materials: list[Material] = []
        owners: list[str] = []
        meshes, tri_mat, tri_own = [], [], []
        for obj in objects:
            if obj.material not in materials:
                materials.append(obj.material)
            if obj.owner not in owners:
                owners.append(obj.owner)
            meshes.append(obj.mesh)
            n = len(obj.mesh.faces)
            tri_mat.append(np.full(n, materials.index(obj.material), np.int32))
            tri_own.append(np.full(n, owners.index(obj.owner), np.int32))
        mesh = trimesh.util.concatenate(meshes) if meshes else trimesh.Trimesh()
        scene = cls(mesh=mesh, materials=tuple(materials), lights=tuple(lights),
                    ambient=float(ambient), ambient_ir=float(ambient_ir),
                    _tri_material=np.concatenate(tri_mat) if tri_mat else np.zeros(0, np.int32),
                    _tri_owner=np.concatenate(tri_own) if tri_own else np.zeros(0, np.int32),
                    owners=tuple(owners))
        if len(mesh.faces):
            scene._intersector = _build_intersector(mesh)
            # trimesh's rescaled embree scene, fetched once (the cached
            # property re-hashes the mesh on every access)
            scene._wrap = scene._intersector._scene
            scene._face_normals = np.ascontiguousarray(mesh.face_normals, np.float64)
            scene._face_v0 = np.ascontiguousarray(mesh.vertices[mesh.faces[:, 0]], np.float64)
            log.debug("scene: %d triangles, %d materials, ray backend %s",
                      len(mesh.faces), len(materials), RAY_BACKEND)
        return scene

    # -- ray casting ---------------------------------------------------------
    @staticmethod
    def _rays(origins, directions):
        directions = np.ascontiguousarray(directions, dtype=np.float64).reshape(-1, 3)
        origins = np.asarray(origins, dtype=np.float64)
        if origins.size == 3 or origins.shape != directions.shape:
            origins = np.broadcast_to(origins.reshape(-1, 3), directions.shape)
        return origins, directions

    @property
    def embree_frame(self) -> tuple[np.ndarray, float]:
        """``(shift, scale)``: Embree sees the point ``(p - shift) * scale``
        in float32 (trimesh rescales the mesh to ~100 units)."""
        return np.asarray(self._wrap.origin, np.float64), float(self._wrap.scale)

    def _embree_f32(self, o32, d32, *, query, dists32=None):
        """Run one Embree query on rays already in the Embree frame (float32,
        C-contiguous), split over the ray threads."""

        def run(sl):
            kw = {} if dists32 is None else {"dists": dists32[sl]}
            return self._wrap.scene.run(o32[sl], d32[sl], query=query, **kw)

        parts = map_ray_chunks(run, len(d32))
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def _embree(self, origins, directions, *, query, dists=None):
        """Run one Embree query; world-frame float64 rays, ``dists`` in metres."""
        shift, scale = self.embree_frame
        o32, d32 = _to_embree_frame(origins, directions, shift, scale)
        f32 = None if dists is None else np.ascontiguousarray(
            np.asarray(dists, np.float64) * scale, dtype=np.float32)
        return self._embree_f32(o32, d32, query=query, dists32=f32)

    def _cast_triangles(self, origins: np.ndarray, directions: np.ndarray):
        origins, directions = self._rays(origins, directions)
        n = len(directions)
        if self._intersector is None or n == 0:
            return origins, directions, np.full(n, -1, np.int64), np.full(n, np.inf)
        tri = self._embree(origins, directions, query="INTERSECT").astype(np.int64)
        return origins, directions, tri, None

    def cast(self, origins: np.ndarray, directions: np.ndarray) -> Hits:
        """Cast rays and return their first hits.

        Parameters
        ----------
        origins : (n, 3) or (3,) float
            Ray origins, world frame, metres (broadcast against
            ``directions``).
        directions : (n, 3) float
            Unit ray directions.

        Returns
        -------
        Hits
        """
        origins, directions = self._rays(origins, directions)

        def run(sl):
            return self._hits(*self._cast_triangles(origins[sl], directions[sl]))[0]

        parts = map_ray_chunks(run, len(directions))
        if len(parts) == 1:
            return parts[0]
        return Hits(*(np.concatenate([getattr(p, f) for p in parts])
                      for f in ("distance", "points", "normals", "material")))

    def cast_owner(self, origins: np.ndarray, directions: np.ndarray):
        """Cast rays and also return the owner of each hit.

        For the evaluator and ground truth only; a simulated sensor never
        calls this.

        Parameters
        ----------
        origins, directions
            As in :meth:`cast`.

        Returns
        -------
        hits : Hits
        owner : (n,) object array of str, ``""`` where nothing was hit
        """
        hits, tri = self._hits(*self._cast_triangles(origins, directions))
        names = np.array(self.owners + ("",), dtype=object)
        return hits, names[np.where(tri >= 0, self._tri_owner[np.maximum(tri, 0)], -1)]

    def occluded(self, origins: np.ndarray, directions: np.ndarray,
                 max_distance) -> np.ndarray:
        """Whether anything lies on each ray closer than ``max_distance``.

        For shadow rays (Embree's occlusion query: any hit, not the first).

        Parameters
        ----------
        origins : (n, 3) or (3,) float
            Ray origins, world frame, metres (offset them off the surface they
            start on).
        directions : (n, 3) float
            Unit ray directions.
        max_distance : float or (n,) float
            Length of each ray, metres.

        Returns
        -------
        occluded : (n,) bool
        """
        origins, directions = self._rays(origins, directions)
        n = len(directions)
        if self._intersector is None or n == 0:
            return np.zeros(n, bool)
        dists = np.broadcast_to(np.asarray(max_distance, np.float64), (n,))
        return self._embree(origins, directions, query="OCCLUDED", dists=dists) >= 0

    def _hits(self, origins, directions, tri, t):
        n = len(tri)
        if self._face_normals is None or n == 0:
            return Hits(distance=np.full(n, np.inf), points=np.full((n, 3), np.nan),
                        normals=np.full((n, 3), np.nan),
                        material=np.full(n, -1, np.int32)), tri
        dist, points, normals, material, degenerate = _resolve_hits(
            origins, directions, tri, self._face_normals, self._face_v0, self._tri_material)
        if degenerate.any():
            # Rays parallel to the hit triangle's plane: Embree's own distance.
            idx = np.flatnonzero(degenerate)
            tt = self._embree(origins[idx], directions[idx], query="DISTANCE").astype(float)
            tt /= self._wrap.scale
            dist[idx] = tt
            points[idx] = origins[idx] + tt[:, None] * directions[idx]
            fn = self._face_normals[tri[idx]]
            normals[idx] = fn
            material[idx] = self._tri_material[tri[idx]]
        return Hits(distance=dist, points=points, normals=normals, material=material), tri

    def material_array(self, attribute: str) -> np.ndarray:
        """One attribute of every material as an array.

        Parameters
        ----------
        attribute : str
            A numeric field of :class:`Material` (``albedo``, ``retro``, ...).

        Returns
        -------
        (len(materials) + 1,) float
            The attribute per material, then a 0 for index -1 (no hit), so
            ``array[hits.material]`` is 0 where a ray hit nothing.
        """
        return np.array([getattr(m, attribute) for m in self.materials] + [0.0], float)
