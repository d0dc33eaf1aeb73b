"""A loading-dock edge: the floor ends at ``x = drop_off_m`` (``environment.drop_off_m``).

World frame (REP 103), metres. Up to the edge the floor is the top of a
solid dock (z = 0, down to the lower ground); beyond it, across the whole
room, lies a lower ground :data:`DROP_M` below, of the same floor material
(texture and gloss), so a camera sees the edge as the end of the floor and
the lower ground beyond it. What stands beyond the edge stands on the lower
ground:

- the room's walls reach down to the lower ground (a pit's walls);
- furniture and fittings whose foot is on the floor (bottom at z = 0) and
  which lie wholly beyond the edge are lowered by :data:`DROP_M`;
- what hangs (lamps, ceiling, wall fittings) keeps its place, and so does a
  floor-standing object that reaches across the edge (it rests on the dock).

The rig must stand on the dock (checked where it is placed,
:func:`bumperlab.pipeline.build`). No sensor is told about the edge: it sees
it through its rays only.
"""

from __future__ import annotations

import numpy as np
import trimesh

from bumperlab.world.scene import SceneObject

#: Height of the dock edge above the lower ground, metres (CONTRACT: a 1.2 m drop).
DROP_M = 1.2
#: An object whose bottom is within this of z = 0 stands on the floor, metres.
_ON_FLOOR_M = 1e-6


def _box(lo, hi, material) -> SceneObject:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    mesh = trimesh.creation.box(extents=hi - lo,
                                transform=trimesh.transformations.translation_matrix((lo + hi) / 2))
    return SceneObject(mesh, material)


def apply_drop_off(objects: list, *, floor, walls, drop_off_m: float) -> list:
    """The room's objects with the floor ending at ``x = drop_off_m``.

    Parameters
    ----------
    objects : list of SceneObject
        A preset's room (its floor slab, material ``floor``, and walls,
        material ``walls``) and furniture, world frame.
    floor, walls : Material or None
        The preset's floor and wall materials (``walls`` None: no walls).
    drop_off_m : float
        x of the edge, metres (in front of the room's far end).

    Returns
    -------
    list of SceneObject
        See the module notes; the floor slab is replaced by the dock and the
        lower ground, in its place in the list.
    """
    d = float(drop_off_m)
    out = []
    for obj in objects:
        lo, hi = (np.asarray(b, float) for b in obj.mesh.bounds)
        if obj.material is floor and abs(hi[2]) <= _ON_FLOOR_M:
            if not lo[0] < d < hi[0]:
                raise ValueError(f"drop_off_m {d} m is outside the floor (x {lo[0]}..{hi[0]} m)")
            t = hi[2] - lo[2]
            out += [_box((lo[0], lo[1], -DROP_M - t), (d, hi[1], 0.0), floor),      # the dock
                    _box((d, lo[1], -DROP_M - t), (hi[0], hi[1], -DROP_M), floor)]  # lower ground
        elif walls is not None and obj.material is walls and abs(lo[2]) <= _ON_FLOOR_M:
            out.append(_box((lo[0], lo[1], -DROP_M), hi, walls))
        elif abs(lo[2]) <= _ON_FLOOR_M and lo[0] >= d:
            mesh = obj.mesh.copy()
            mesh.apply_translation((0.0, 0.0, -DROP_M))
            out.append(SceneObject(mesh, obj.material, obj.owner))
        else:
            out.append(obj)
    return out
