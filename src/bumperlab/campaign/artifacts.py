"""What a campaign keeps of each scene, for the report (which never recomputes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bumperlab.io.atomic import json_dumps, write_text_atomic

#: At most this many points per sensor go into the report's 3D view.
VIEW_MAX_POINTS = 2000


def _subsample(n: int, k: int) -> np.ndarray:
    """Evenly spaced indices (deterministic, no random draw)."""
    return np.unique(np.linspace(0, n - 1, k).astype(int)) if n > k else np.arange(n)


def view3d(sim, outputs) -> dict:
    """Points per sensor with what each lies on, and the rig mesh.

    Parameters
    ----------
    sim : object
        The built simulation: ``sim.rig`` (None for no rig) has ``items``
        (RigItems, each with ``to_mesh()``); ``sim.scene.mesh`` the scene's
        surfaces (none without ``sim.scene``).
    outputs : dict
        Sensor name → output with ``evaluated_cloud.points`` (n, 3) metres and
        ``evaluation`` (None, or with ``point_matched`` (n,) bool).

    Returns
    -------
    dict
        ``rig``: None or ``{"vertices": [[x, y, z], ...] (metres, rounded to
        1 mm), "faces": [[i, j, k], ...]}``; ``point_classes``: the class
        names; ``sensors``: name → ``{"points", "matched", "point_class"}``,
        at most :data:`VIEW_MAX_POINTS` evenly spaced points (first and last
        kept), rounded to 1 mm, their matched flags (all False without an
        evaluation) and classes (index into ``point_classes``,
        :func:`bumperlab.evaluation.point_classes.classify_points`).
    """
    from bumperlab.evaluation.point_classes import POINT_CLASSES, classify_points

    view: dict = {"sensors": {}, "rig": None, "point_classes": list(POINT_CLASSES)}
    items = tuple(sim.rig.items) if sim.rig is not None else ()
    if items:
        import trimesh

        mesh = trimesh.util.concatenate([it.to_mesh() for it in items])
        view["rig"] = {"vertices": np.round(mesh.vertices, 3).tolist(),
                       "faces": mesh.faces.tolist()}
    scene = getattr(sim, "scene", None)
    triangles = (np.asarray(scene.mesh.triangles, float) if scene is not None
                 and len(scene.mesh.faces) else np.zeros((0, 3, 3)))
    for name, out in outputs.items():
        ev = getattr(out, "evaluation", None)
        pts = out.evaluated_cloud.points
        matched = (np.asarray(ev.point_matched, bool) if ev is not None
                   else np.zeros(len(pts), bool))
        idx = _subsample(len(pts), VIEW_MAX_POINTS)
        classes = classify_points(pts[idx], items, triangles)
        view["sensors"][name] = {"points": np.round(pts[idx], 3).tolist(),
                                 "matched": matched[idx].tolist(),
                                 "point_class": classes.tolist()}
    return view


def colourised(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """A float map (nan = none) as a false-colour BGR image, black where none."""
    import cv2

    v = np.asarray(values, float)
    ok = np.isfinite(v)
    u8 = np.zeros(v.shape, np.uint8)
    u8[ok] = np.clip((v[ok] - lo) / max(hi - lo, 1e-9) * 254 + 1, 1, 255).astype(np.uint8)
    img = cv2.applyColorMap(u8, cv2.COLORMAP_TURBO)
    img[~ok] = 0
    return img


def write_previews(scene_dir: Path, outputs) -> None:
    """False-colour previews of depth and disparity maps for people (the
    16-bit PNGs keep the numbers; these are for the report's eyes).

    Parameters
    ----------
    scene_dir : Path
        The scene's folder; writes ``<name>/preview/<map>.png`` in it.
    outputs : dict
        Sensor name → output with ``capture`` (a
        :class:`~bumperlab.sensors.base.DepthCapture` gives ``depth.png``,
        0–8 m) and ``stereo`` (None, or a result whose ``disparity_lr``,
        ``disparity_ul``, ``disparity`` maps, arrays or objects with a
        ``disparity`` array, give one PNG each, 0 to the map's maximum, px).

    Notes
    -----
    Each PNG is 8-bit BGR, colour map TURBO: values scaled linearly from the
    range to levels 1–255 (clipped); black (0, 0, 0) where the map is nan.
    """
    import cv2

    from bumperlab.io.atomic import write_bytes_atomic
    from bumperlab.sensors.base import DepthCapture

    for name, out in outputs.items():
        maps = {}
        if isinstance(out.capture, DepthCapture):
            maps["depth"] = (out.capture.depth, 0.0, 8.0)
        st = out.stereo
        if st is not None:
            for key in ("disparity_lr", "disparity_ul", "disparity"):
                disp = getattr(st, key, None)
                if disp is not None:
                    arr = np.asarray(getattr(disp, "disparity", disp), float)
                    hi = np.nanmax(arr) if np.isfinite(arr).any() else 1.0
                    maps[key] = (arr, 0.0, hi)
        for key, (arr, lo, hi) in maps.items():
            ok, buf = cv2.imencode(".png", colourised(arr, lo, hi))
            write_bytes_atomic(scene_dir / name / "preview" / f"{key}.png", buf.tobytes())


def write_scene_artifacts(scene_dir: Path, results: dict, sim, outputs) -> None:
    """``results.json``, raw captures, detections, previews and ``view3d.json``.

    Parameters
    ----------
    scene_dir : str or Path
        The scene's folder (``scenes/<name>`` of a campaign).
    results : dict
        The scene's ``results.json`` document (CONTRACT).
    sim, outputs
        As :func:`bumperlab.pipeline.evaluate` returns them (see
        :func:`view3d`, :func:`write_previews`).
    """
    from bumperlab.io.outputs import write_captures, write_detections

    scene_dir = Path(scene_dir)
    write_captures(scene_dir, sim, outputs)
    write_detections(scene_dir, outputs)
    write_previews(scene_dir, outputs)
    write_text_atomic(scene_dir / "results.json", json_dumps(results))
    write_text_atomic(scene_dir / "view3d.json", json_dumps(view3d(sim, outputs)))
