"""What each sensor point lies on: a test item, the rig's frame, the scene, or
nothing (free space), from the simulator's geometry.

For the evaluator and the report alone (a sensor never learns it). A point is
on a rig item when :func:`~bumperlab.evaluation.matching.match_points` matches
it (within the match radius, 0.25 m): on a test item if that item is
evaluated, else on the frame (bars, bracket, reflector). Any other point
within the same radius of the scene's surfaces (walls, floor, fixtures) is on
the scene; the rest are in free space — phantom points, the only ones that
are false whatever the scenery.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from bumperlab.evaluation.base import check_points, check_positive
from bumperlab.evaluation.matching import MATCH_RADIUS_M, match_points

#: The classes, in the order of the codes :func:`classify_points` returns.
POINT_CLASSES = ("item", "frame", "scene", "free")
ITEM, FRAME, SCENE, FREE = range(4)
#: Point × triangle pairs tested at once (bounds the memory of a chunk).
_PAIRS_PER_CHUNK = 2_000_000


def distance_to_triangles(points: np.ndarray, triangles: np.ndarray, *,
                          max_m: float) -> np.ndarray:
    """Distance of each point to the nearest of some triangles, up to ``max_m``.

    Parameters
    ----------
    points : (n, 3) float
        Metres.
    triangles : (m, 3, 3) float
        Vertices, metres (the same frame).
    max_m : float
        Farther distances are not computed.

    Returns
    -------
    (n,) float
        Metres, exact (to the triangle's face, edge or corner); ``inf`` where
        no triangle lies within ``max_m`` (only triangles whose box, widened
        by ``max_m``, holds the point are measured).
    """
    from trimesh.triangles import closest_point

    p = check_points(points)
    max_m = check_positive(max_m, "max_m")
    tri = np.asarray(triangles, float).reshape(-1, 3, 3)
    best = np.full(len(p), np.inf)
    if not len(tri) or not len(p):
        return best
    lo = tri.min(axis=1) - max_m
    hi = tri.max(axis=1) + max_m
    step = max(1, _PAIRS_PER_CHUNK // len(tri))
    for start in range(0, len(p), step):       # chunks of points, not single points
        chunk = p[start:start + step]
        near = ((chunk[:, None, :] >= lo[None]) & (chunk[:, None, :] <= hi[None])).all(axis=2)
        pi, ti = np.nonzero(near)
        if not len(pi):
            continue
        d = np.linalg.norm(closest_point(tri[ti], chunk[pi]) - chunk[pi], axis=1)
        np.minimum.at(best, start + pi, d)
    best[best > max_m] = np.inf
    return best


def classify_points(points: np.ndarray, items: Sequence, triangles: np.ndarray, *,
                    radius_m: float = MATCH_RADIUS_M) -> np.ndarray:
    """The class of each sensor point (:data:`POINT_CLASSES`).

    Parameters
    ----------
    points : (n, 3) float
        Sensor points, world frame, metres.
    items : sequence of RigItem
        Every item of the rig (none for an empty scene), frame included.
    triangles : (m, 3, 3) float
        The scene's surfaces, world frame, metres (the rig's may be among
        them: a point near the rig is classed by the items first).
    radius_m : float
        The match radius, metres (the evaluation's).

    Returns
    -------
    (n,) int8
        ``ITEM`` (matched to an evaluated item), ``FRAME`` (matched to an item
        that is not evaluated), ``SCENE`` (within ``radius_m`` of a triangle)
        or ``FREE``.
    """
    p = check_points(points)
    out = np.full(len(p), FREE, np.int8)
    items = tuple(items)
    if items:
        match = match_points(p, items, radius_m=radius_m)
        on = match.item >= 0
        evaluated = match.evaluated[np.maximum(match.item, 0)]
        out[on & evaluated] = ITEM
        out[on & ~evaluated] = FRAME
    rest = np.flatnonzero(out == FREE)
    near = np.isfinite(distance_to_triangles(p[rest], triangles, max_m=radius_m))
    out[rest[near]] = SCENE
    return out
