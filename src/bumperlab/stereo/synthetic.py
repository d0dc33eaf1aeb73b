"""Synthetic rectified views with a planted disparity (tests, benchmarks, docs).

A scene is a stack of fronto-parallel layers, each with an integer disparity
(in Left–Right pixels), a support mask on the Left image and a random texture
or a flat grey. The Right view shows a layer shifted by −d along rows, the Up
view (Up above Left) by +d along columns (scaled by the baselines' ratio),
and nearer layers occlude farther ones, so occlusions are real.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from bumperlab.geometry import PinholeCamera, make_pose, sensor_mount_pose
from bumperlab.sensors.base import CameraImage, StereoCapture


@dataclass(frozen=True)
class Layer:
    """One fronto-parallel layer of a synthetic scene.

    Attributes
    ----------
    disparity : int
        Left–Right disparity of the layer, pixels (> 0; nearer = larger).
    mask : (h, w) bool or None
        Where the layer is on the Left image; None = everywhere.
    value : float or None
        Flat grey value 0–255; None = a random texture.
    seed : int
        Texture seed.
    """

    disparity: int
    mask: np.ndarray | None = None
    value: float | None = None
    seed: int = 0


def texture(shape: tuple[int, int], *, seed: int = 0, sigma: float = 1.0,
            contrast: float = 1.0) -> np.ndarray:
    """A random grey texture: blurred uniform noise, normalised about mid-grey.

    Parameters
    ----------
    shape : (h, w)
    seed : int
        Seed of ``numpy.random.default_rng``.
    sigma : float
        Gaussian blur of the noise, pixels (0 = none).
    contrast : float
        The normalised noise (zero mean, unit σ) is scaled to
        ``128 + 50·contrast·t`` grey levels.

    Returns
    -------
    (h, w) uint8
        Clipped to 0–255; the same for the same arguments.
    """
    rng = np.random.default_rng(seed)
    t = rng.random(shape).astype(np.float32)
    if sigma > 0:
        t = cv2.GaussianBlur(t, (0, 0), sigma)
    t = (t - t.mean()) / (t.std() + 1e-9)
    return np.clip(128 + 50 * contrast * t, 0, 255).astype(np.uint8)


def _shifted(a: np.ndarray, dy: int, dx: int, fill) -> np.ndarray:
    """out[y, x] = a[y − dy, x − dx] (fill outside)."""
    h, w = a.shape
    out = np.full_like(a, fill)
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    out[yd, xd] = a[ys, xs]
    return out


def render_views(shape: tuple[int, int], layers: list[Layer], *, ul_scale: float = 1.0,
                 noise: float = 0.0, seed: int = 0) -> dict:
    """Render Left, Right and Up views of a layered scene.

    Parameters
    ----------
    shape : (h, w)
    layers : list of Layer
        Painted in order of increasing disparity (nearest last, on top).
    ul_scale : float
        Up–Left disparity per Left–Right disparity (f_y·B_UL / (f_x·B_LR));
        the Up shift is ``round(d·ul_scale)``.
    noise : float
        σ of additive Gaussian noise, grey levels (independent per view).
    seed : int

    Returns
    -------
    dict
        ``left``, ``right``, ``up`` (h, w) uint8; ``truth`` (h, w) float32 the
        Left–Right disparity of the visible layer of each Left pixel (nan where
        no layer); ``truth_ul`` the same in Up–Left pixels.
    """
    h, w = shape
    views = {k: np.zeros(shape, np.float32) for k in ("left", "right", "up")}
    truth = np.full(shape, np.nan, np.float32)
    truth_ul = np.full(shape, np.nan, np.float32)
    for layer in sorted(layers, key=lambda L: L.disparity):
        if layer.disparity <= 0:
            raise ValueError(f"render_views: layer disparity must be > 0, got {layer.disparity}")
        mask = np.ones(shape, bool) if layer.mask is None else np.asarray(layer.mask, bool)
        tex = (np.full(shape, layer.value, np.float32) if layer.value is not None
               else texture((h, w), seed=layer.seed).astype(np.float32))
        d = int(layer.disparity)
        du = int(round(d * ul_scale))
        views["left"][mask] = tex[mask]
        truth[mask] = d
        truth_ul[mask] = du
        for key, dy, dx in (("right", 0, -d), ("up", du, 0)):
            m = _shifted(mask, dy, dx, False)
            views[key][m] = _shifted(tex, dy, dx, 0)[m]
    rng = np.random.default_rng(seed)
    out = {}
    for key, v in views.items():
        if noise > 0:
            v = v + rng.normal(0.0, noise, v.shape).astype(np.float32)
        out[key] = np.clip(np.rint(v), 0, 255).astype(np.uint8)
    out["truth"] = truth
    out["truth_ul"] = truth_ul
    return out


def planted_pair(shape: tuple[int, int], disparity: int, *, axis: str = "horizontal",
                 seed: int = 0, noise: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A textured plane at one disparity.

    Parameters
    ----------
    shape : (h, w)
    disparity : int
        Pixels, > 0.
    axis : {"horizontal", "vertical"}
        ``"horizontal"``: target = Right (match of (y, x) at (y, x − d));
        ``"vertical"``: target = Up (match at (y + d, x)).
    seed : int
        Texture seed (the noise uses ``seed + 1``).
    noise : float
        σ of additive Gaussian noise, grey levels.

    Returns
    -------
    reference, target : (h, w) uint8
        Left, and Right or Up; the target's strip that no Left pixel maps to
        is 0.
    truth : (h, w) float32
        ``disparity`` everywhere (Left–Right pixels).
    """
    v = render_views(shape, [Layer(int(disparity), seed=seed)], noise=noise, seed=seed + 1)
    return v["left"], v["right" if axis == "horizontal" else "up"], v["truth"]


def planted_capture(shape: tuple[int, int], layers: list[Layer], *, focal_px: float = 500.0,
                    baseline_m: float = 0.2, vertical_baseline_m: float | None = None,
                    height_m: float = 1.0, noise: float = 0.0,
                    seed: int = 0) -> tuple[StereoCapture, dict]:
    """A trinocular :class:`~bumperlab.sensors.base.StereoCapture` of a layered scene.

    The Left camera looks along the vehicle's x axis from ``height_m``; Right
    is ``baseline_m`` to its right, Up ``vertical_baseline_m`` above.

    Parameters
    ----------
    shape : (h, w)
    layers : list of Layer
        As in :func:`render_views` (disparities in Left–Right pixels).
    focal_px : float
        Focal length of all three cameras, pixels.
    baseline_m : float
        Left–Right baseline, metres.
    vertical_baseline_m : float, optional
        Up–Left baseline, metres (default ``baseline_m``); the Up shift is
        ``round(d · vertical_baseline_m / baseline_m)``.
    height_m : float
        Height of the Left camera above the floor, metres.
    noise : float
        σ of additive Gaussian noise, grey levels.
    seed : int

    Returns
    -------
    capture : StereoCapture
    views : dict
        :func:`render_views`' output (``truth`` in Left–Right pixels).
    """
    b_ul = baseline_m if vertical_baseline_m is None else vertical_baseline_m
    h, w = shape
    views = render_views(shape, layers, ul_scale=b_ul / baseline_m, noise=noise, seed=seed)
    cam = PinholeCamera.from_focal(w, h, focal_px)
    T_left = sensor_mount_pose(height_m)
    poses = {"left": T_left,
             "right": T_left @ make_pose(translation=(baseline_m, 0.0, 0.0)),
             "up": T_left @ make_pose(translation=(0.0, -b_ul, 0.0))}
    images = {k: CameraImage(views[k], cam, poses[k]) for k in ("left", "right", "up")}
    return StereoCapture(images, baseline_m, b_ul), views
