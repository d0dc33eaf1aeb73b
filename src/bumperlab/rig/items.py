"""Rig items: a named primitive (or several) with a surface class."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import trimesh


#: Surface classes a rig item may have; the world turns them into materials.
SURFACES = ("black", "grey", "white", "glossy-black", "retroreflector", "frame")


@dataclass(frozen=True)
class RigItem:
    """One item of a test apparatus, in the world frame.

    Attributes
    ----------
    name : str
        The rig's letter (``"A"`` … ``"J"``), a standard piece's name, or
        ``"frame"`` / ``"reflector"`` for the apparatus itself.
    description : str
        What the item stands for (e.g. "lying human, EN 1525").
    parts : tuple of Primitive
        Exact shapes that make up the item.
    surface : str
        One of :data:`SURFACES`.
    evaluated : bool
        Whether the evaluation reports rates for it (the frame and the
        reflector are not test objects).
    """

    name: str
    description: str
    parts: tuple
    surface: str = "black"
    evaluated: bool = True

    def to_mesh(self) -> trimesh.Trimesh:
        """All parts as one mesh.

        Returns
        -------
        trimesh.Trimesh
            The parts' meshes (default tolerance,
            :data:`~bumperlab.rig.primitives.MESH_TOLERANCE_M`) concatenated,
            world frame, metres.
        """
        return trimesh.util.concatenate([p.to_mesh() for p in self.parts])

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance of points to the item's nearest surface.

        Parameters
        ----------
        points : (n, 3) float
            World frame, metres.

        Returns
        -------
        (n,) float
            Metres: the smallest of the parts' unsigned distances (0 on a
            surface; points inside a part get their depth below its surface).
        """
        return np.min([p.distance(points) for p in self.parts], axis=0)

    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box of all parts.

        Returns
        -------
        (2, 3) float
            ``[min xyz, max xyz]`` over the parts' boxes, world frame, metres.
        """
        b = np.stack([p.bounds() for p in self.parts])
        return np.stack([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])

    def transformed(self, T) -> "RigItem":
        """The same item with every part moved by a rigid transform.

        Parameters
        ----------
        T : (4, 4) float
            Rigid transform, applied on the left (new = T · old).

        Returns
        -------
        RigItem
            Name, description, surface and ``evaluated`` unchanged.
        """
        return replace(self, parts=tuple(p.transformed(T) for p in self.parts))

    def to_dict(self) -> dict:
        """The item as plain JSON data.

        Returns
        -------
        dict
            ``name``, ``description``, ``surface``, ``evaluated`` and
            ``parts`` (each part's ``to_dict()``; metres).
        """
        return {"name": self.name, "description": self.description, "surface": self.surface,
                "evaluated": self.evaluated, "parts": [p.to_dict() for p in self.parts]}


@dataclass(frozen=True)
class Rig:
    """A placed test apparatus.

    Attributes
    ----------
    model : str
        Catalogue name (``paper4``, ``paper3``, ``en1525``, ...).
    items : tuple of RigItem
        Every item, frame and reflector included.
    T_world_rig : (4, 4) nested tuples
        Pose of the rig's own frame (origin at the centre of its front plane
        on the floor, x away from the sensor, y left, z up).
    reflector_offset : (3,) float or None
        Centre of the reflector's front (reflecting) face in the rig frame,
        metres: the offset D of the thesis' ground-truth method. None for a
        rig without a reflector.
    """

    model: str
    items: tuple
    T_world_rig: tuple
    reflector_offset: tuple | None = None

    def item(self, name: str) -> RigItem:
        """The item called ``name``.

        Parameters
        ----------
        name : str
            An item's name (``"A"``, ``"frame"``, ...).

        Returns
        -------
        RigItem
            The first item of that name.

        Raises
        ------
        KeyError
            No item has that name.
        """
        for it in self.items:
            if it.name == name:
                return it
        raise KeyError(name)

    @property
    def reflector_position(self) -> np.ndarray | None:
        """Centre of the reflector's front face in the world frame, (3,) float."""
        if self.reflector_offset is None:
            return None
        T = np.asarray(self.T_world_rig, float)
        return T[:3, :3] @ np.asarray(self.reflector_offset, float) + T[:3, 3]

    @property
    def test_items(self) -> tuple:
        """The items the evaluation reports rates for."""
        return tuple(it for it in self.items if it.evaluated)
