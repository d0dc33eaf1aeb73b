"""What a 2D lidar should see of a rig model: its cut through the scan plane.

The ground truth knows the rig *model* (the catalogue: its shape and where
the reflector sits on it), never its pose. This module cuts every part of the
model at the scan height, in the rig's own frame (origin at the centre of the
front plane on the floor, x away from the sensor, y left), and picks out the
reflector strip and the frame's two front legs: the features the pose is fitted
to. The other cuts (a cable at the laser's height running into a leg, a plate)
tell which returns near a leg belong to something else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from bumperlab.errors import InputError
from bumperlab.geometry import invert_pose

#: A frame section at most this wide (metres) counts as a leg (an upright).
LEG_MAX_WIDTH_M = 0.1
#: Uprights within this distance (metres) of the frontmost count as front legs.
FRONT_BAND_M = 0.05
#: Parts this close (metres) to the scan height block the beam spot.
OCCLUSION_BAND_M = 0.03


@dataclass(frozen=True)
class RigTemplate:
    """A rig model's features in the scan plane, rig frame.

    Attributes
    ----------
    model : str
        Catalogue name.
    reflector : (2,) float
        Centre of the reflector's front face (x, y), metres.
    reflector_width_m : float
        Width of the reflector strip along the rig's y, metres.
    legs : (m, 2) float
        Centres of the front legs' sections (x, y), metres; m = 0, 1 or 2
        (legs hidden behind another part, such as the reflector, are left
        out). A rig without a
        frame (the standards' rigs) has its upright test pieces here instead
        (the standing cylinders), any number.
    leg_width_m : (m,) float
        Each leg's width (the smaller side of its section), metres.
    sections : tuple of (k, 2, 2) float
        The outline segments of every part the scan plane cuts (x, y),
        metres.
    leg_sections : (m,) int
        Index into ``sections`` of each leg.
    scan_height_m : float
        Height of the cut, metres.
    """

    model: str
    reflector: np.ndarray
    reflector_width_m: float
    legs: np.ndarray
    leg_width_m: np.ndarray
    sections: tuple
    leg_sections: np.ndarray
    scan_height_m: float


def _cut(part, T_rig_world: np.ndarray, height_m: float):
    """A part cut at ``height_m``, rig frame → (outline segments (k, 2, 2) or
    None when the part does not reach the plane, bounds (2, 3))."""
    mesh = part.to_mesh()
    mesh.apply_transform(T_rig_world)
    bounds = np.asarray(mesh.bounds, float)
    if not bounds[0, 2] < height_m < bounds[1, 2]:
        return None, bounds
    seg = trimesh.intersections.mesh_plane(mesh, plane_normal=(0.0, 0.0, 1.0),
                                           plane_origin=(0.0, 0.0, height_m))
    return (np.asarray(seg, float)[:, :, :2] if len(seg) else None), bounds


def _compact(sections, among: np.ndarray, section_part: np.ndarray, bounds: np.ndarray,
             height_m: float):
    """Centres (m, 2), widths (m,) and indices (m,) of the compact sections
    (at most :data:`LEG_MAX_WIDTH_M` across) among ``sections[among]`` that no
    other part hides from a lidar in front of the rig: a part within
    :data:`OCCLUSION_BAND_M` of the scan height, wholly in front, overlapping
    in y (the reflector before its mount, a lying cylinder whose top touches
    the scan plane before a standing one)."""
    k = np.flatnonzero(among)
    if not len(k):
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0, int)
    pts = [sections[i].reshape(-1, 2) for i in k]
    lo = np.array([p.min(axis=0) for p in pts])
    hi = np.array([p.max(axis=0) for p in pts])
    near = ((bounds[:, 0, 2] < height_m + OCCLUSION_BAND_M)
            & (bounds[:, 1, 2] > height_m - OCCLUSION_BAND_M))
    in_front = ((bounds[None, :, 1, 0] <= lo[:, None, 0])
                & (bounds[None, :, 0, 1] < hi[:, None, 1])
                & (bounds[None, :, 1, 1] > lo[:, None, 1])
                & near[None, :]
                & (np.arange(len(bounds))[None, :] != section_part[k][:, None]))
    size = hi - lo
    keep = (size.max(axis=1) <= LEG_MAX_WIDTH_M) & ~in_front.any(axis=1)
    return 0.5 * (lo + hi)[keep], size[keep].min(axis=1), k[keep]


def segment_distance(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance of points to the nearest of a set of segments, in the plane.

    Parameters
    ----------
    points : (n, 2) float
        Metres.
    segments : (k, 2, 2) float
        End points ``segments[i, 0]`` and ``segments[i, 1]``, metres (k >= 1).

    Returns
    -------
    (n,) float
        Metres: to the nearest point of any segment (its ends included).
    """
    a, b = segments[:, 0], segments[:, 1]
    ab = b - a
    t = np.einsum("nkj,kj->nk", points[:, None, :] - a[None], ab) / np.maximum(
        np.einsum("kj,kj->k", ab, ab), 1e-18)
    closest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.min(np.linalg.norm(points[:, None, :] - closest, axis=-1), axis=1)


def visible_depth(segments: np.ndarray, direction, *, samples: int = 33) -> float:
    """How far behind the surface a beam sees a section's centre lies.

    Parallel rays along ``direction``, spread evenly across the section,
    meet its outline first at some depth; this is the mean of those depths,
    measured back from the centre of the section's bounding box: w/2 for a
    square of side w face on, π r / 4 for a circle of radius r.

    Parameters
    ----------
    segments : (k, 2, 2) float
        The section's outline.
    direction : (2,) float
        Unit direction of the beams (rig frame).
    samples : int
        Rays across the section.

    Returns
    -------
    depth : float
        Metres, >= 0.
    """
    seg = np.asarray(segments, float)
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    n = np.array([-d[1], d[0]])
    pts = seg.reshape(-1, 2)
    c = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    side = (pts - c) @ n
    off = side.min() + (np.arange(samples) + 0.5) / samples * np.ptp(side)
    back = float(np.ptp(pts @ d)) + 1.0
    o = c + off[:, None] * n - back * d                     # (m, 2) ray origins
    a, e = seg[:, 0], seg[:, 1] - seg[:, 0]                 # (k, 2)
    # o + t d = a + s e  →  solve for t, s per (ray, segment)
    det = e[:, 0] * d[1] - e[:, 1] * d[0]                   # (k,)
    ao = a[None] - o[:, None]                               # (m, k, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = (e[None, :, 0] * ao[..., 1] - e[None, :, 1] * ao[..., 0]) / det[None]
        ss = (d[0] * ao[..., 1] - d[1] * ao[..., 0]) / det[None]
    ok = (np.abs(det)[None] > 1e-15) & (ss >= 0) & (ss <= 1)
    first = np.where(ok, tt, np.inf).min(axis=1)
    hit = np.isfinite(first)
    return float(max(back - np.mean(first[hit]), 0.0)) if hit.any() else 0.0


def rig_template(rig, *, scan_height_m: float) -> RigTemplate:
    """Cut a rig model at a lidar's scan height.

    Parameters
    ----------
    rig : bumperlab.rig.items.Rig
        The model at any pose (the cut is taken in its own frame). Its
        ``reflector`` item, or else its ``reflector_offset``, locates the
        reflector; its ``frame`` item's uprights give the legs.
    scan_height_m : float
        Height of the scan plane above the floor, metres.

    Returns
    -------
    RigTemplate

    Raises
    ------
    InputError
        The model has no reflector, or its reflector is not at the scan height.
    """
    T_rig_world = invert_pose(np.asarray(rig.T_world_rig, float))
    h = float(scan_height_m)
    sections, owner, part_of, bounds = [], [], [], []
    for item in rig.items:
        for part in item.parts:
            seg, box = _cut(part, T_rig_world, h)
            if seg is not None:
                sections.append(seg)
                owner.append(item.name)
                part_of.append(len(bounds))
            bounds.append(box)
    owner = np.array(owner, dtype=object)
    part_of, bounds = np.array(part_of, int), np.array(bounds).reshape(-1, 2, 3)
    names = {it.name for it in rig.items}

    refl = [s for s, o in zip(sections, owner) if o == "reflector"]
    if refl:
        pts = np.vstack(refl).reshape(-1, 2)
        reflector = np.array([pts[:, 0].min(), 0.5 * (pts[:, 1].min() + pts[:, 1].max())])
        width = float(np.ptp(pts[:, 1]))
    elif rig.reflector_offset is not None and "reflector" not in names:
        reflector = np.asarray(rig.reflector_offset, float)[:2]
        width = 0.15
    else:
        what = ("has no reflector" if "reflector" not in names and rig.reflector_offset is None
                else f"has no reflector at the lidar's scan height {h:.3f} m")
        raise InputError(f"rig model '{rig.model}' {what}: the lidar ground truth needs one")

    # The frame's two front legs (the outermost front uprights) ...
    legs, widths, index = _compact(sections, owner == "frame", part_of, bounds, h)
    if len(legs):
        front = legs[:, 0] <= legs[:, 0].min() + FRONT_BAND_M
        legs, widths, index = legs[front], widths[front], index[front]
        pick = np.unique([np.argmin(legs[:, 1]), np.argmax(legs[:, 1])])
        legs, widths, index = legs[pick], widths[pick], index[pick]
    else:  # ... or, with no frame, every upright test piece (standing cylinders)
        legs, widths, index = _compact(sections, owner != "reflector", part_of, bounds, h)
    return RigTemplate(model=rig.model, reflector=reflector, reflector_width_m=width,
                       legs=legs, leg_width_m=widths, sections=tuple(sections),
                       leg_sections=index, scan_height_m=h)
