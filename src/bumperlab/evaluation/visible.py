"""What a sensor at a given origin could see of the rig: the visible surface.

The ground truth's rig items are ray cast from the sensor origin on a lattice
of azimuth x elevation angles at the sensor's own angular resolution, anchored
at 0 so a beam keeps its index ``(a, e)`` whatever the rig's pose; the first
hit of each beam on an item is a visible surface point of it (thesis 2.3.2).
The sensor's field of view and range are not applied: the evaluation judges
the sensor on the whole rig. Why: ``docs/decisions/013-test-points-and-occupancy.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import trimesh

from bumperlab.evaluation.base import check_angular_resolution, check_origin, check_positive
from bumperlab.evaluation.grid import CELL_M
from bumperlab.geometry import PointCloud
from bumperlab.world.scene import Material, Scene, SceneObject

#: The ground-truth scene's only material (the evaluator reads owners only).
_GT_MATERIAL = Material("ground-truth", albedo=1.0, ir_albedo=1.0)
#: Rig meshes are subdivided to this edge length before their angular box is
#: taken, so that the box holds every silhouette point (a long bar is closest
#: to the sensor between its end vertices), metres.
_BOX_EDGE_M = 0.05


@dataclass(frozen=True)
class VisibleSurface:
    """The ground truth as a sensor at ``origin`` could see it.

    Attributes
    ----------
    points : (n, 3) float
        First hits of the beams on any rig item, world frame, metres.
    item : (n,) int
        Index into ``names`` of the item hit.
    names : tuple of str
        Every rig item's name, rig order.
    evaluated : (len(names),) bool
        Which items the evaluation reports rates for.
    origin : (3,) float
        Sensor origin, metres.
    n_beams : int
        Beams cast.
    beam_index : (n, 2) int64
        Lattice index ``(a, e)`` of each point's beam (:func:`beam_directions`).
    """

    points: np.ndarray = field(repr=False)
    item: np.ndarray = field(repr=False)
    names: tuple
    evaluated: np.ndarray
    origin: np.ndarray
    n_beams: int = 0
    beam_index: np.ndarray = field(default=None, repr=False)

    def cloud(self) -> PointCloud:
        """All visible points as a point cloud.

        Returns
        -------
        PointCloud
            :attr:`points` (metres, world frame), origin :attr:`origin`.
        """
        return PointCloud(self.points, self.origin)


def _subdivided_vertices(items) -> np.ndarray:
    """Vertices of every item's mesh, edges split to at most ``_BOX_EDGE_M``."""
    out = [np.zeros((0, 3))]
    for it in items:    # loop over rig items (about ten)
        mesh = it.to_mesh()
        v, _ = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces,
                                                max_edge=_BOX_EDGE_M, max_iter=30)
        out.append(np.asarray(v, float))
    return np.vstack(out)


def beam_directions(origin: np.ndarray, targets: np.ndarray, *,
                    angular_resolution: tuple[float, float],
                    margin_steps: int = 2, return_index: bool = False):
    """Unit beams on an azimuth x elevation lattice covering some targets.

    Parameters
    ----------
    origin : (3,) float
        Sensor origin, metres.
    targets : (m, 3) float
        Points whose angular box (seen from ``origin``) the beams must cover.
    angular_resolution : (float, float)
        Lattice steps (horizontal, vertical), radians.
    margin_steps : int
        Extra lattice steps on every side of the box.
    return_index : bool
        Also return each beam's lattice index.

    Returns
    -------
    directions : (n, 3) float
        Unit vectors, world frame, elevation-major. The lattice is anchored at
        elevation 0 and azimuth 0 (azimuths ``a·Δθ_h`` counted from a multiple
        of ``Δθ_h`` near the targets' mean azimuth), so the same origin gives
        the same beams whatever the targets.
    index : (n, 2) int64
        Only with ``return_index``: ``(a, e)`` with ``az = a·Δθ_h`` (modulo
        2π), ``el = e·Δθ_v``.
    """
    dh, dv = check_angular_resolution(angular_resolution)
    o = check_origin(origin)
    rel = np.asarray(targets, float).reshape(-1, 3) - o
    rel = rel[np.linalg.norm(rel, axis=1) > 1e-9]
    if not len(rel):
        return (np.zeros((0, 3)), np.zeros((0, 2), np.int64)) if return_index else np.zeros((0, 3))
    az = np.arctan2(rel[:, 1], rel[:, 0])
    el = np.arctan2(rel[:, 2], np.hypot(rel[:, 0], rel[:, 1]))
    mean = rel.sum(axis=0)
    a0 = np.round(np.arctan2(mean[1], mean[0]) / dh)
    az0 = a0 * dh
    daz = np.angle(np.exp(1j * (az - az0)))        # relative azimuth in (−π, π]
    i = np.arange(np.floor(daz.min() / dh) - margin_steps,
                  np.ceil(daz.max() / dh) + margin_steps + 1)
    i = i[np.abs(i * dh) <= np.pi]
    j = np.arange(np.floor(el.min() / dv) - margin_steps,
                  np.ceil(el.max() / dv) + margin_steps + 1)
    j = j[np.abs(j * dv) <= np.pi / 2]
    e, a = np.meshgrid(j * dv, az0 + i * dh, indexing="ij")
    e, a = e.ravel(), a.ravel()
    d = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=1)
    if not return_index:
        return d
    je, ia = np.meshgrid(j, a0 + i, indexing="ij")
    return d, np.stack([ia.ravel(), je.ravel()], axis=1).astype(np.int64)


def visible_surface(items: Sequence, origin: np.ndarray, *,
                    angular_resolution: tuple[float, float]) -> VisibleSurface:
    """Ray cast the rig items from the sensor origin at the sensor's resolution.

    Parameters
    ----------
    items : sequence of RigItem
        Every item of the ground truth's rig (world frame), frame included.
    origin : (3,) float
        Sensor origin, metres.
    angular_resolution : (float, float)
        The sensor's (horizontal, vertical) radians per point.

    Returns
    -------
    VisibleSurface
    """
    o = check_origin(origin)
    angular_resolution = check_angular_resolution(angular_resolution)
    items = tuple(items)
    names = tuple(it.name for it in items)
    evaluated = np.array([bool(it.evaluated) for it in items], bool)
    dirs, index = beam_directions(o, _subdivided_vertices(items),
                                  angular_resolution=angular_resolution, return_index=True)
    scene = Scene.from_objects([SceneObject(it.to_mesh(), _GT_MATERIAL, owner=it.name)
                                for it in items])
    hits, owner = scene.cast_owner(np.broadcast_to(o, dirs.shape), dirs)
    hit = hits.hit
    owners, inverse = np.unique(owner[hit].astype(str), return_inverse=True)
    lut = np.array([names.index(n) for n in owners], np.int64)   # one entry per item hit
    item = lut[inverse.reshape(-1)] if hit.any() else np.zeros(0, np.int64)
    return VisibleSurface(points=hits.points[hit], item=item, names=names,
                          evaluated=evaluated, origin=o, n_beams=len(dirs),
                          beam_index=index[hit])


def sampling_steps(surface: VisibleSurface, *, angular_resolution: tuple[float, float],
                   cell_m: float = CELL_M) -> np.ndarray:
    """Per visible point, the lattice's step on the surface around it, per axis.

    A sensor of the same angular resolution whose beams point anywhere within
    half a step of the lattice's has a sample of the surface around a lattice
    point ``p`` in the box ``p ± step``, where ``step`` is, per axis, the
    largest of:

    * along each lattice direction (azimuth, elevation) whose neighbour beams
      (``(a ± 1, e)``, ``(a, e ± 1)``) hit the same item: the largest
      ``|Δx|, |Δy|, |Δz|`` from ``p`` to those hits. It grows where the
      surface is seen obliquely (the top of a lying cylinder, a tine seen
      along its length);
    * along a direction whose neighbours both miss the item (a cable thinner
      than the step, an edge row): the beam spacing there,
      ``r·Δθ_v`` along the elevation direction or ``r·cos(el)·Δθ_h`` along
      the azimuth direction (``r`` the range): the surface ends within one
      step, and another sensor's sample of it may lie on either side.

    Clipped to ``cell_m`` (a box never spans more than three cells per axis).

    Parameters
    ----------
    surface : VisibleSurface
    angular_resolution : (float, float)
        The lattice's steps, radians.
    cell_m : float
        Cell edge, metres.

    Returns
    -------
    steps : (n, 3) float
        Metres.
    """
    dh, dv = check_angular_resolution(angular_resolution)
    cell_m = check_positive(cell_m, "cell_m")
    p, item = surface.points, surface.item
    n = len(p)
    steps = np.zeros((n, 3))
    if not n:
        return steps
    idx = np.asarray(surface.beam_index, np.int64)
    key = (idx[:, 0] << 32) + idx[:, 1]          # |e| < 2^31: one key per beam
    order = np.argsort(key)
    skey = key[order]
    v = p - surface.origin
    r = np.linalg.norm(v, axis=1)
    az = np.arctan2(v[:, 1], v[:, 0])
    el = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))
    spacing = {   # beam spacing vectors at the point, per lattice direction
        "az": (r * np.cos(el) * dh)[:, None] * np.stack([-np.sin(az), np.cos(az),
                                                         np.zeros(n)], axis=1),
        "el": (r * dv)[:, None] * np.stack([-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az),
                                            np.cos(el)], axis=1)}
    for direction, offsets in (("az", ((1, 0), (-1, 0))), ("el", ((0, 1), (0, -1)))):
        found = np.zeros(n, bool)
        for da, de in offsets:     # the two neighbours along this lattice direction
            q = ((idx[:, 0] + da) << 32) + (idx[:, 1] + de)
            pos = np.minimum(np.searchsorted(skey, q), n - 1)
            nb = order[pos]
            ok = (skey[pos] == q) & (item[nb] == item)
            steps[ok] = np.maximum(steps[ok], np.abs(p[nb[ok]] - p[ok]))
            found |= ok
        steps[~found] = np.maximum(steps[~found], np.abs(spacing[direction][~found]))
    return np.minimum(steps, cell_m)
