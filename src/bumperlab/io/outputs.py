"""A scenario's files as CONTRACT lays them out: captures, ground truth, detections.

:func:`bumperlab.pipeline.render`, ``detect`` and ``run`` call these on a
staged folder (:func:`bumperlab.io.atomic.staged_output`); the demo's scene
folders are written with them too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from bumperlab.io.atomic import json_dumps, write_text_atomic
from bumperlab.io.images import depth_to_mm16, disparity_to_u16, unit_to_u8, write_png
from bumperlab.io.pointcloud import write_ply
from bumperlab.sensors.base import DepthCapture, ScanCapture, StereoCapture


def write_captures(stage: Path, sim, outputs: dict) -> None:
    """Raw sensor data as CONTRACT's render layout."""
    from bumperlab.io.calibration import calibration_dict

    for name, out in outputs.items():
        cap = out.capture
        d = stage / name
        if isinstance(cap, StereoCapture):
            for cam, img in cap.images.items():
                write_png(d / f"{cam}.png", img.image)
        elif isinstance(cap, DepthCapture):
            write_png(d / "depth.png", depth_to_mm16(cap.depth))
            write_png(d / f"{cap.intensity_name}.png", unit_to_u8(cap.intensity))
        elif isinstance(cap, ScanCapture):
            rows = ["angle_rad,range_m,intensity"]
            rows += [f"{a:.6f},{r:.4f},{i:.4f}" for a, r, i in
                     zip(cap.angles, cap.ranges, cap.intensities)]
            write_text_atomic(d / "scan.csv", "\n".join(rows) + "\n")
    write_text_atomic(stage / "calibration.yaml",
                      yaml.safe_dump(calibration_dict(sim.sensors), sort_keys=False))
    write_ground_truth_files(stage, sim)


def ground_truth_item(item, T_world_rig) -> dict:
    """One rig item as ``ground_truth.json`` lists it (CONTRACT: name, shape,
    dimensions, pose).

    Parameters
    ----------
    item : bumperlab.rig.items.RigItem
        The item, its parts in the world frame.
    T_world_rig : (4, 4) array_like
        The rig's pose; orients the frame of a tube or of an item of several
        parts.

    Returns
    -------
    dict
        ``name``; ``shape``: the part's (``box``, ``cylinder``, ``tube``) or
        ``compound`` for an item of several parts; ``pose``: ``T_world_item``,
        a 4x4 homogeneous transform as nested lists (rows), world frame;
        ``dimensions`` in that frame, metres:

        - box: the box's own pose; ``size``, its edges along the pose's x, y, z;
        - cylinder: origin at its centre, z along its axis; ``radius`` and
          ``length`` (along z);
        - tube and compound: oriented as the rig, origin at the centre of the
          item's bounding box in that orientation; ``size``, that box's edges
          (the parts' own bounds: a tube's is its centre line's box grown by
          its radius); a tube adds its ``radius`` and its centre line's
          ``length``.

        Then the item's own keys, unchanged: ``description``, ``surface``,
        ``evaluated`` and ``parts`` (each part's shape and geometry, world
        frame).
    """
    from bumperlab.rig.primitives import Box, Cylinder, Tube, _frame_from_axis

    parts = item.parts
    single = parts[0] if len(parts) == 1 else None
    if isinstance(single, Box):
        shape, T = "box", np.asarray(single.pose, float)
        dims = {"size": [float(v) for v in single.size]}
    elif isinstance(single, Cylinder):
        T = np.eye(4)
        # the frame the cylinder's mesh is built in
        T[:3, :3] = _frame_from_axis(np.asarray(single.axis, float))
        T[:3, 3] = single.center
        shape, dims = "cylinder", {"radius": float(single.radius), "length": float(single.length)}
    else:
        shape = single.to_dict()["shape"] if single is not None else "compound"
        R = np.asarray(T_world_rig, float)[:3, :3]
        # bounds of the parts in the rig's orientation
        T_rot_inv = np.eye(4)
        T_rot_inv[:3, :3] = R.T
        b = np.stack([p.transformed(T_rot_inv).bounds() for p in parts])
        lo, hi = b[:, 0].min(axis=0), b[:, 1].max(axis=0)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = R @ ((lo + hi) / 2.0)
        dims = {"size": [float(v) for v in hi - lo]}
        if isinstance(single, Tube):
            path = np.asarray(single.path, float)
            dims = {"radius": float(single.radius),
                    "length": float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()),
                    **dims}
    T[3] = (0.0, 0.0, 0.0, 1.0)
    return {"name": item.name, "shape": shape, "dimensions": dims,
            "pose": [[float(v) + 0.0 for v in row] for row in T],  # + 0.0: no -0.0
            **{k: v for k, v in item.to_dict().items() if k != "name"}}


def write_ground_truth_files(stage: Path, sim) -> None:
    """``ground_truth.json`` (every rig item: :func:`ground_truth_item`) and
    ``ground_truth.ply`` (the rig's surfaces as one mesh, world frame)."""
    import trimesh

    items = list(sim.rig.items) if sim.rig is not None else []
    gt = {"rig": sim.scenario.rig.model,
          "T_world_rig": None if sim.rig is None else [list(r) for r in sim.rig.T_world_rig],
          "items": [ground_truth_item(it, sim.rig.T_world_rig) for it in items]}
    write_text_atomic(stage / "ground_truth.json", json_dumps(gt))
    if items:
        mesh = trimesh.util.concatenate([it.to_mesh() for it in items])
        write_ply(stage / "ground_truth.ply", mesh.vertices, faces=mesh.faces)
    else:
        write_ply(stage / "ground_truth.ply", np.zeros((0, 3)), faces=np.zeros((0, 3), int))


def write_detections(stage: Path, outputs: dict) -> None:
    for name, out in outputs.items():
        d = stage / name
        pts = out.obstacles.points if out.obstacles is not None else np.zeros((0, 3))
        write_ply(d / "points.ply", pts)
        st = out.stereo
        if st is not None:
            for key, disp in (("disparity_lr", st.disparity_lr), ("disparity_ul", st.disparity_ul),
                              ("disparity", st.disparity)):
                if disp is not None:
                    arr = getattr(disp, "disparity", disp)
                    write_png(d / f"{key}.png", disparity_to_u16(arr))


def write_resolved_scenario(stage: Path, scenario) -> None:
    """``scenario.resolved.yaml``: the scenario with every default filled in
    (:func:`bumperlab.scenario.resolved_dict`), so the run can be repeated."""
    from bumperlab.scenario import resolved_dict

    write_text_atomic(stage / "scenario.resolved.yaml",
                      yaml.safe_dump(resolved_dict(scenario), sort_keys=False))
