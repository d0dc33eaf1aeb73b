"""Where the rig's surfaces stand in the truck's path: ground truth for the drive's evaluator.

The drive uses it to judge the run (``truth_nearest_m``, clearance, contact)
and never hands it to a sensor or the bumper. The rig alone (no room) is
ray cast along +x from a fine grid over the path's cross-section; the truck
drives straight along x, so the nearest surface is one world x for the whole
drive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Spacing of the grid of +x rays over the cross-section, metres: finer than
#: the thinnest rig item (a 13 mm cable).
TRUTH_GRID_M = 0.005


@dataclass(frozen=True)
class PathSurfaces:
    """The nearest rig surface along x, world frame.

    Attributes
    ----------
    path_x_m : float or None
        Nearest surface inside the detection path (vehicle width + 0.5 m, up
        to the vehicle's height), metres; None when nothing stands there.
    body_x_m : float or None
        Nearest surface the truck's body (its width and height) would touch.
    """

    path_x_m: float | None
    body_x_m: float | None


def path_surfaces(rig, vehicle, *, from_x_m: float, path_width_m: float) -> PathSurfaces:
    """Ray cast the rig alone along +x over the path and the body.

    Parameters
    ----------
    rig : bumperlab.rig.items.Rig or None
        The placed rig, world frame (None: an empty scene).
    vehicle : bumperlab.scenario.Vehicle
        ``width_m`` and ``height_m`` of the body.
    from_x_m : float
        Where the rays start, metres (the truck's front at the start).
    path_width_m : float
        The detection path's width, metres (centred on y = 0).

    Returns
    -------
    PathSurfaces
    """
    from bumperlab.world import Scene, rig_objects

    if rig is None:
        return PathSurfaces(None, None)
    half = 0.5 * max(path_width_m, vehicle.width_m)
    y = np.arange(-half, half + 1e-9, TRUTH_GRID_M)
    z = np.arange(0.5 * TRUTH_GRID_M, vehicle.height_m, TRUTH_GRID_M)
    yy, zz = (g.ravel() for g in np.meshgrid(y, z))
    origins = np.column_stack([np.full(len(yy), float(from_x_m)), yy, zz])
    dirs = np.broadcast_to([1.0, 0.0, 0.0], origins.shape)
    hits = Scene.from_objects(rig_objects(rig)).cast(origins, dirs)
    x = np.where(hits.hit, from_x_m + hits.distance, np.inf)

    def nearest(mask):
        m = float(x[mask].min()) if mask.any() else np.inf
        return m if np.isfinite(m) else None

    return PathSurfaces(nearest(np.abs(yy) <= 0.5 * path_width_m),
                        nearest(np.abs(yy) <= 0.5 * vehicle.width_m))
