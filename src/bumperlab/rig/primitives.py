"""Exact shape primitives for rig items and their triangle meshes.

Each primitive knows its analytic geometry (for tests and the evaluator) and
builds a mesh fine enough that a ray's hit lies within ``tolerance_m`` of the
analytic surface: a polygon inscribed in a circle of radius r with n sides
deviates from it by the sagitta r·(1 − cos(π/n)), so n is chosen to keep the
sagitta under the tolerance. A tube is meshed as one polygonal prism per
segment of its centre line, the prisms joined in mitred rings, with flat end
caps; its ``distance`` is exact for the same solid (flat ends, round joints:
the two differ by r·(1/cos(α/2) − 1) at a bend of angle α, micrometres for the
few-degree bends of a sampled catenary).

Every primitive also gives its axis-aligned ``bounds()`` and a copy moved by a
rigid transform (``transformed(T)``), so a rig is built in its own frame and
then placed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

#: Default mesh tolerance (metres): half the 1 mm the issue asks for.
MESH_TOLERANCE_M = 3e-4


def sections_for(radius_m: float, tolerance_m: float = MESH_TOLERANCE_M) -> int:
    """Number of polygon sides so that the sagitta stays below ``tolerance_m``.

    Parameters
    ----------
    radius_m : float
        Circle radius, metres.
    tolerance_m : float
        Largest allowed distance of the polygon from the circle, metres.

    Returns
    -------
    n : int
        At least 8 sides.
    """
    ratio = min(tolerance_m / radius_m, 1.0)
    return max(8, int(np.ceil(np.pi / np.arccos(1.0 - ratio))))


def _frame_from_axis(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is ``axis`` (unit)."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def _rotate_onto(v: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotate ``v`` by the smallest rotation that takes unit ``a`` onto unit ``b``
    (Rodrigues), so a frame is parallel-transported along a polyline."""
    axis = np.cross(a, b)
    s = np.linalg.norm(axis)
    c = float(a @ b)
    if s < 1e-12:
        return v.copy()
    k = axis / s
    return v * c + np.cross(k, v) * s + k * (k @ v) * (1.0 - c)


def _rigid(T) -> np.ndarray:
    T = np.asarray(T, float)
    if T.shape != (4, 4):
        raise ValueError(f"a pose must be a 4x4 transform, got shape {T.shape}")
    return T


@dataclass(frozen=True)
class Cylinder:
    """A solid circular cylinder.

    Attributes
    ----------
    center : (3,) float
        Centre of the cylinder in the world frame, metres.
    axis : (3,) float
        Direction of the cylinder's axis (normalised on use).
    radius : float
        Radius, metres.
    length : float
        Length along the axis, metres.
    """

    center: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius: float
    length: float
    kind: str = field(default="cylinder", init=False)

    def to_mesh(self, tolerance_m: float = MESH_TOLERANCE_M) -> trimesh.Trimesh:
        """Closed triangle mesh of the cylinder.

        Parameters
        ----------
        tolerance_m : float
            Largest distance of the polygonal side from the round surface,
            metres (:func:`sections_for`).

        Returns
        -------
        trimesh.Trimesh
            World frame, metres; flat end caps.
        """
        T = np.eye(4)
        T[:3, :3] = _frame_from_axis(np.asarray(self.axis, float))
        T[:3, 3] = self.center
        return trimesh.creation.cylinder(radius=self.radius, height=self.length,
                                         sections=sections_for(self.radius, tolerance_m),
                                         transform=T)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Unsigned distance of points to the cylinder's surface (side or end caps).

        Parameters
        ----------
        points : (n, 3) float
            World frame, metres.

        Returns
        -------
        (n,) float
            Metres; inside the solid, the distance to the nearest face.
        """
        a = np.asarray(self.axis, float)
        a = a / np.linalg.norm(a)
        rel = np.asarray(points, float) - np.asarray(self.center, float)
        along = rel @ a
        radial = np.linalg.norm(rel - np.outer(along, a), axis=1)
        dr = radial - self.radius
        da = np.abs(along) - self.length / 2.0
        outside = np.hypot(np.maximum(dr, 0.0), np.maximum(da, 0.0))
        inside = np.minimum(np.maximum(dr, da), 0.0)
        return np.abs(outside + inside)

    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box of the exact cylinder.

        Returns
        -------
        (2, 3) float
            ``[min xyz, max xyz]``, metres: per axis ``length/2·|a_i| +
            radius·sqrt(1 − a_i²)`` about the centre (``a`` the unit axis).
        """
        a = np.asarray(self.axis, float)
        a = a / np.linalg.norm(a)
        half = 0.5 * self.length * np.abs(a) + self.radius * np.sqrt(np.clip(1.0 - a * a, 0, 1))
        c = np.asarray(self.center, float)
        return np.stack([c - half, c + half])

    def transformed(self, T) -> "Cylinder":
        """The same cylinder moved by a rigid transform.

        Parameters
        ----------
        T : (4, 4) float
            Rigid transform (new = T · old).

        Returns
        -------
        Cylinder
            Centre and axis transformed; radius and length unchanged.

        Raises
        ------
        ValueError
            ``T`` not 4x4.
        """
        T = _rigid(T)
        c = T[:3, :3] @ np.asarray(self.center, float) + T[:3, 3]
        a = T[:3, :3] @ np.asarray(self.axis, float)
        return Cylinder(tuple(map(float, c)), tuple(map(float, a)), self.radius, self.length)

    def to_dict(self) -> dict:
        """The cylinder as plain JSON data.

        Returns
        -------
        dict
            ``shape`` ("cylinder"), ``center`` and ``axis`` (lists of 3),
            ``radius`` and ``length``; floats, metres.
        """
        return {"shape": "cylinder", "center": list(map(float, self.center)),
                "axis": list(map(float, self.axis)), "radius": float(self.radius),
                "length": float(self.length)}


@dataclass(frozen=True)
class Box:
    """A solid box.

    Attributes
    ----------
    pose : (4, 4) float, as nested tuples
        ``T_world_box``: the box's centre and orientation.
    size : (3,) float
        Edge lengths along the box's own x, y, z, metres.
    """

    pose: tuple
    size: tuple[float, float, float]
    kind: str = field(default="box", init=False)

    def to_mesh(self, tolerance_m: float = MESH_TOLERANCE_M) -> trimesh.Trimesh:
        """Closed triangle mesh of the box (exact: 12 triangles).

        Parameters
        ----------
        tolerance_m : float
            Not used (a box's mesh is exact); accepted like every primitive's.

        Returns
        -------
        trimesh.Trimesh
            World frame, metres.
        """
        return trimesh.creation.box(extents=self.size, transform=np.asarray(self.pose, float))

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Unsigned distance of points to the box's surface (inside the box, to
        the nearest face); parameters and result as :meth:`Cylinder.distance`."""
        T = np.asarray(self.pose, float)
        local = (np.asarray(points, float) - T[:3, 3]) @ T[:3, :3]
        q = np.abs(local) - np.asarray(self.size, float) / 2.0
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(q.max(axis=1), 0.0)
        return np.abs(outside + inside)

    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box of the (possibly turned) box.

        Returns
        -------
        (2, 3) float
            ``[min xyz, max xyz]``, metres: the centre ± ``|R| · size/2``.
        """
        T = np.asarray(self.pose, float)
        half = np.abs(T[:3, :3]) @ (np.asarray(self.size, float) / 2.0)
        return np.stack([T[:3, 3] - half, T[:3, 3] + half])

    def transformed(self, T) -> "Box":
        """The same box moved by a rigid transform.

        Parameters
        ----------
        T : (4, 4) float
            Rigid transform (new pose = T · pose).

        Returns
        -------
        Box
            Same size.
        """
        return Box(pose_tuple(_rigid(T) @ np.asarray(self.pose, float)), self.size)

    def to_dict(self) -> dict:
        """The box as plain JSON data.

        Returns
        -------
        dict
            ``shape`` ("box"), ``pose`` (4x4 nested lists) and ``size``
            (list of 3); floats, metres.
        """
        return {"shape": "box", "pose": np.asarray(self.pose, float).tolist(),
                "size": list(map(float, self.size))}


@dataclass(frozen=True)
class Tube:
    """A tube of constant radius swept along a polyline (a cable, a hose).

    Attributes
    ----------
    path : ((n, 3) float) as nested tuples
        Centre line in the world frame, metres; n >= 2.
    radius : float
        Radius, metres.
    """

    path: tuple
    radius: float
    kind: str = field(default="tube", init=False)

    def to_mesh(self, tolerance_m: float = MESH_TOLERANCE_M) -> trimesh.Trimesh:
        """Closed triangle mesh of the tube.

        Parameters
        ----------
        tolerance_m : float
            Largest distance of the polygonal cross-section from the circle,
            metres (:func:`sections_for`).

        Returns
        -------
        trimesh.Trimesh
            World frame, metres; normals fixed to point outwards.

        Notes
        -----
        One polygonal prism per segment, the cross-section frame carried along
        the path by parallel transport; consecutive prisms meet in a mitred
        ring (the circle of the incoming segment projected along it onto the
        plane that bisects the bend), so each prism's faces lie exactly on its
        segment's cylinder. Flat end caps.
        """
        P = np.asarray(self.path, float)
        n = sections_for(self.radius, tolerance_m)
        seg = np.diff(P, axis=0)
        seg /= np.linalg.norm(seg, axis=1, keepdims=True)
        phi = 2.0 * np.pi * np.arange(n) / n
        m = len(P)
        rings = np.empty((m, n, 3))
        normal = _frame_from_axis(seg[0])[:, 0]
        for i in range(m):  # loop over path vertices, not pixels
            d = seg[max(i - 1, 0)]                      # the segment arriving at vertex i
            if 0 < i < m - 1:
                bisector = d + seg[i]
                bisector /= np.linalg.norm(bisector)
            else:
                bisector = seg[0] if i == 0 else seg[-1]
            circle = self.radius * (np.outer(np.cos(phi), normal)
                                    + np.outer(np.sin(phi), np.cross(d, normal)))
            # Project along d onto the mitre plane (normal = bisector).
            rings[i] = P[i] + circle - np.outer(circle @ bisector / (d @ bisector), d)
            if 0 < i < m - 1:  # carry the frame on to the next segment
                normal = _rotate_onto(normal, d, seg[i])
        V = np.vstack([rings.reshape(-1, 3), P[:1], P[-1:]])
        j = np.arange(n)
        jn = (j + 1) % n
        i = np.arange(m - 1)[:, None]
        a, b = i * n + j, i * n + jn
        c, d_ = (i + 1) * n + j, (i + 1) * n + jn
        side = np.concatenate([np.stack([a, b, d_], axis=-1), np.stack([a, d_, c], axis=-1)])
        start, end = m * n, m * n + 1
        caps = [np.stack([np.full(n, start), jn, j], axis=1),
                np.stack([np.full(n, end), (m - 1) * n + j, (m - 1) * n + jn], axis=1)]
        mesh = trimesh.Trimesh(V, np.vstack([side.reshape(-1, 3)] + caps), process=False)
        trimesh.repair.fix_normals(mesh)
        return mesh

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Unsigned distance of (n, 3) points to the tube's surface, metres.

        The solid is the union of the segments' capsules, except that the two
        free ends are flat discs perpendicular to the end segments (as in
        :meth:`to_mesh`). Parameters and result as :meth:`Cylinder.distance`.
        """
        P = np.asarray(self.path, float)
        X = np.asarray(points, float).reshape(-1, 3)
        r = self.radius
        signed = np.full(len(X), np.inf)
        last = len(P) - 2
        for k, (a, b) in enumerate(zip(P[:-1], P[1:])):  # loop over segments
            ab = b - a
            length = np.linalg.norm(ab)
            u = ab / length
            along = (X - a) @ u                       # metres from a along the segment
            radial = np.linalg.norm(X - a - np.outer(along, u), axis=1)
            t = np.clip(along, 0.0, length)
            sd = np.linalg.norm(X - (a + np.outer(t, u)), axis=1) - r   # capsule
            for beyond, flat in ((-along, k == 0), (along - length, k == last)):
                if flat:  # a free end: signed distance of a cylinder with a flat face
                    out = beyond > 0
                    dr = radial[out] - r
                    sd[out] = np.where(dr > 0, np.hypot(dr, beyond[out]), beyond[out])
                    sd[~out] = np.maximum(sd[~out], beyond[~out])
            signed = np.minimum(signed, sd)
        return np.abs(signed)

    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box of the tube.

        Returns
        -------
        (2, 3) float
            ``[min xyz, max xyz]``, metres: the centre line's box grown by the
            radius (exact, or slightly large at the flat ends).
        """
        P = np.asarray(self.path, float)
        return np.stack([P.min(axis=0) - self.radius, P.max(axis=0) + self.radius])

    def transformed(self, T) -> "Tube":
        """The same tube moved by a rigid transform.

        Parameters
        ----------
        T : (4, 4) float
            Rigid transform (each path point p becomes T · p).

        Returns
        -------
        Tube
            Same radius.
        """
        T = _rigid(T)
        P = np.asarray(self.path, float) @ T[:3, :3].T + T[:3, 3]
        return Tube(tuple(tuple(map(float, p)) for p in P), self.radius)

    def to_dict(self) -> dict:
        """The tube as plain JSON data.

        Returns
        -------
        dict
            ``shape`` ("tube"), ``path`` ((n, 3) nested lists) and
            ``radius``; floats, metres.
        """
        return {"shape": "tube", "path": np.asarray(self.path, float).tolist(),
                "radius": float(self.radius)}


Primitive = Cylinder | Box | Tube


def pose_tuple(T: np.ndarray) -> tuple:
    """A 4x4 array as nested tuples, so frozen dataclasses stay hashable.

    Parameters
    ----------
    T : (4, 4) array_like

    Returns
    -------
    tuple of 4 tuples of 4 float
    """
    return tuple(tuple(float(v) for v in row) for row in np.asarray(T, float))
