"""The simulated world: triangle meshes with materials, lights, and ray casting.

Ray casting runs in Embree, called straight from our compiled kernels
(:mod:`bumperlab.world.embree`: the library embreex ships, no per-query
arrays); trimesh's embreex wrapper must be importable (:data:`RAY_BACKEND`),
and :func:`_build_intersector` refuses trimesh's slow pure-numpy fallback.
Work on many rays is split into chunks over :func:`ray_threads` threads
(:mod:`bumperlab.world.threads`, whose names this module re-exports).

Embree works in float32 on a copy of the mesh rescaled to about 100 units
(trimesh's frame, :attr:`Scene.embree_frame`); every hit distance is
recomputed in float64 against the hit triangle's plane, so a distance is as
exact as the mesh (see :data:`bumperlab.rig.primitives.MESH_TOLERANCE_M`).

A sensor sees a hit as a distance, a point, a normal and surface properties
(:class:`Material`); it never learns which object it hit. Only the evaluator
may ask a scene for the owner of a hit (:meth:`Scene.cast_owner`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numba
import numpy as np
import trimesh
from trimesh.ray import ray_pyembree

from bumperlab.errors import BumperlabError
from bumperlab.world import embree
from bumperlab.world.pointers import aligned_pointer
from bumperlab.world.threads import map_ray_chunks, ray_threads, set_ray_threads

__all__ = ["RAY_BACKEND", "Material", "PointLight", "Hits", "SceneObject", "Scene",
           "map_ray_chunks", "ray_threads", "set_ray_threads"]

RAY_BACKEND = "embree" if trimesh.ray.has_embree else "missing"

log = logging.getLogger(__name__)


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
def _first_hits(fn, handle, origins, directions, shift, scale, face_normals, face_v0,
                tri_material, words):
    """Cast each ray (Embree, float32) and resolve its hit in float64: the hit
    triangle, distance, point, ray-facing normal and material (``words``:
    :func:`embree.scratch`)."""
    n = directions.shape[0]
    tri = np.full(n, -1, np.int64)
    t = np.full(n, np.inf)
    points = np.full((n, 3), np.nan)
    normals = np.full((n, 3), np.nan)
    material = np.full(n, -1, np.int32)
    fp = aligned_pointer(words, np.float32)
    up = aligned_pointer(words, np.uint32)
    for i in range(n):
        ox, oy, oz = origins[i, 0], origins[i, 1], origins[i, 2]
        dx, dy, dz = directions[i, 0], directions[i, 1], directions[i, 2]
        f, tfar = embree.intersect1(
            fn, handle, fp, up, np.float32((ox - shift[0]) * scale),
            np.float32((oy - shift[1]) * scale), np.float32((oz - shift[2]) * scale),
            np.float32(dx), np.float32(dy), np.float32(dz), np.float32(1e37))
        if f < 0:
            continue
        tri[i] = f
        nx, ny, nz = face_normals[f, 0], face_normals[f, 1], face_normals[f, 2]
        denom = nx * dx + ny * dy + nz * dz
        if abs(denom) < 1e-12:
            # a ray in the hit triangle's plane: Embree's own distance
            tt = float(tfar) / scale
            s = 1.0
        else:
            tt = (nx * (face_v0[f, 0] - ox) + ny * (face_v0[f, 1] - oy)
                  + nz * (face_v0[f, 2] - oz)) / denom
            s = -1.0 if denom > 0 else 1.0
        t[i] = tt
        points[i, 0] = ox + tt * dx
        points[i, 1] = oy + tt * dy
        points[i, 2] = oz + tt * dz
        normals[i, 0] = s * nx
        normals[i, 1] = s * ny
        normals[i, 2] = s * nz
        material[i] = tri_material[f]
    return tri, t, points, normals, material


@numba.njit(cache=True, nogil=True)
def _occluded(fn, handle, origins, directions, max_distance, shift, scale, words, mask):
    """Occlusion of world rays up to ``max_distance`` (metres), in Embree's
    frame, packets of 8."""
    n = directions.shape[0]
    o32 = np.empty((n, 3), np.float32)
    d32 = np.empty((n, 3), np.float32)
    t32 = np.empty(n, np.float32)
    for i in range(n):
        for j in range(3):
            o32[i, j] = (origins[i, j] - shift[j]) * scale
            d32[i, j] = directions[i, j]
        t32[i] = max_distance[i] * scale
    return embree.occluded_rays(fn, handle, o32, d32, t32, words, mask)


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
    _embree: object = field(default=None, repr=False)
    _shift: np.ndarray = field(default=None, repr=False)
    _scale: float = 1.0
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
            # trimesh's frame for Embree (its _EmbreeWrap): the same float32
            # triangles embreex would get
            scene._shift = np.asarray(mesh.vertices, np.float64).min(axis=0)
            scene._scale = float(scene._intersector._scale)
            vertices = (np.asarray(mesh.vertices, np.float64) - scene._shift) * scene._scale
            scene._embree = embree.EmbreeScene(vertices.astype(np.float32), mesh.faces)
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
        in float32 (trimesh's frame: the mesh rescaled to ~100 units)."""
        return self._shift, self._scale

    def _first_hits(self, origins, directions):
        """Hit triangle (-1: none) and the resolved :class:`Hits` fields."""
        n = len(directions)
        if self._embree is None or n == 0:
            return (np.full(n, -1, np.int64), np.full(n, np.inf), np.full((n, 3), np.nan),
                    np.full((n, 3), np.nan), np.full(n, -1, np.int32))
        return _first_hits(self._embree.intersect1, self._embree.handle, origins, directions,
                           self._shift, self._scale, self._face_normals, self._face_v0,
                           self._tri_material, embree.scratch()[0])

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
            return self._first_hits(origins[sl], directions[sl])[1:]

        parts = map_ray_chunks(run, len(directions))
        if len(parts) == 1:
            return Hits(*parts[0])
        return Hits(*(np.concatenate(fields) for fields in zip(*parts)))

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
        tri, *fields = self._first_hits(*self._rays(origins, directions))
        hits = Hits(*fields)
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
        if self._embree is None or n == 0:
            return np.zeros(n, bool)
        dists = np.ascontiguousarray(np.broadcast_to(np.asarray(max_distance, np.float64), (n,)))

        def run(sl):
            return _occluded(self._embree.occluded8, self._embree.handle, origins[sl],
                             directions[sl], dists[sl], self._shift, self._scale,
                             *embree.scratch())

        return np.concatenate(map_ray_chunks(run, n))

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
