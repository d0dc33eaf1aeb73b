"""Synthetic point-cloud scenes for the bumper tests (vehicle frame, metres)."""

from types import SimpleNamespace

import numpy as np
import pytest

from bumperlab.geometry import PointCloud
from bumperlab.scenario import Vehicle

#: Paper IV-like sensor: 100 ms detector latency, 25 frames per second.
LATENCY_S = 0.1
FRAME_RATE_HZ = 25.0


def floor_points(rng, n=20000, *, x=(0.3, 16.0), y=(-4.0, 4.0), sigma=0.005,
                 pitch_deg=0.0, roll_deg=0.0, offset_m=0.0):
    """Noisy floor z = offset + tan(pitch)·x + tan(roll)·y (+ normal noise)."""
    px = rng.uniform(*x, n)
    py = rng.uniform(*y, n)
    pz = (offset_m + np.tan(np.deg2rad(pitch_deg)) * px + np.tan(np.deg2rad(roll_deg)) * py
          + rng.normal(0.0, sigma, n))
    return np.column_stack([px, py, pz])


def box_points(rng, n=2000, *, x=(4.0, 4.3), y=(-0.3, 0.3), z=(0.0, 0.6)):
    """Points on the surface of an axis-aligned box (all six faces)."""
    lo = np.array([x[0], y[0], z[0]])
    hi = np.array([x[1], y[1], z[1]])
    p = rng.uniform(lo, hi, (n, 3))
    axis = rng.integers(0, 3, n)
    side = rng.integers(0, 2, n)
    p[np.arange(n), axis] = np.where(side == 1, hi[axis], lo[axis])
    return p


def cylinder_points(rng, n=800, *, centre=(4.0, 0.0), radius=0.035, z=(0.0, 0.4)):
    """Points on a standing cylinder's mantle (the EN 1525 standing human: 70 mm)."""
    a = rng.uniform(0.0, 2.0 * np.pi, n)
    return np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a),
                            rng.uniform(*z, n)])


def wall_points(rng, n=5000, *, x=15.0, y=(-5.0, 5.0), z=(0.0, 3.0), sigma=0.01):
    """A wall across the path at distance x."""
    return np.column_stack([x + rng.normal(0.0, sigma, n), rng.uniform(*y, n),
                            rng.uniform(*z, n)])


def cable_points(rng, n=30, *, x=4.0, y=0.1, z=(0.4, 1.8), sigma_x=0.04, sigma_y=0.005):
    """A thin hanging cable as stereo sees it: a line of n points, depth noise along x."""
    return np.column_stack([x + rng.normal(0.0, sigma_x, n), y + rng.normal(0.0, sigma_y, n),
                            np.sort(rng.uniform(*z, n))])


def cloud(*parts, origin=(0.0, 0.0, 0.5)):
    return PointCloud(np.vstack(parts), np.asarray(origin, dtype=float))


@pytest.fixture
def scene():
    """The scene builders, as ``scene.floor(rng, ...)`` etc."""
    return SimpleNamespace(floor=floor_points, box=box_points, cylinder=cylinder_points,
                           wall=wall_points, cable=cable_points, cloud=cloud)


@pytest.fixture
def vehicle():
    """The AGV of the tests: 2.78 m/s (10 km/h), 5 m braking, 1.0 m x 2.0 m."""
    return Vehicle(speed_mps=2.78, braking_distance_m=5.0, width_m=1.0, height_m=2.0)


@pytest.fixture
def timing():
    """The test sensor's ``latency_s`` and ``frame_rate_hz``."""
    return SimpleNamespace(latency_s=LATENCY_S, frame_rate_hz=FRAME_RATE_HZ)


@pytest.fixture
def run(vehicle):
    """``run(cloud, seed=0, **options)``: the bumper pipeline with the test AGV.

    ``options`` are :func:`bumper_decision`'s keywords, or fields of its
    ``settings`` (:class:`BumperSettings`) and ``view`` (:class:`SensorView`).
    """
    from dataclasses import fields

    from bumperlab.bumper import bumper_decision
    from bumperlab.bumper.settings import BumperSettings, SensorView

    names = {cls: {f.name for f in fields(cls)} for cls in (BumperSettings, SensorView)}

    def _run(pc, seed=0, **options):
        if "sensor_range_m" in options:
            options["range_m"] = options.pop("sensor_range_m")
        parts = {cls: {k: options.pop(k) for k in list(options) if k in names[cls]}
                 for cls in names}
        return bumper_decision(pc, options.pop("vehicle_cfg", vehicle),
                               detector_latency_s=LATENCY_S, frame_rate_hz=FRAME_RATE_HZ,
                               rng=np.random.default_rng(seed),
                               settings=BumperSettings(**parts[BumperSettings]),
                               view=SensorView(**parts[SensorView]), **options)
    return _run


def rig_capture(rng, *, disparity_px=20, flat=None, shape=(480, 640)):
    """A rectified trinocular capture of a textured plane at one disparity.

    The plane's texture is blocks of 8 px with random greys (sharp edges, as
    the matcher needs); u_R = u_L − d, v_U = v_L + d; sensor noise σ = 5 DN.
    ``flat`` = (y0, y1, x0, x1): a uniformly grey region of the plane itself
    (a blank poster), seen by all three cameras at their own shift.
    """
    h, w = shape
    d = disparity_px
    blocks = rng.integers(40, 220, ((h + 2 * d) // 8 + 1, (w + 2 * d) // 8 + 1))
    plane = np.kron(blocks, np.ones((8, 8)))[:h + 2 * d, :w + 2 * d].astype(float)
    if flat is not None:
        y0, y1, x0, x1 = flat
        plane[d + y0:d + y1, d + x0:d + x1] = 130.0
    views = {"left": plane[d:d + h, d:d + w],          # plane pixel (v + d, u + d)
             "right": plane[d:d + h, 2 * d:2 * d + w],  # Right at u sees Left's u + d
             "up": plane[0:h, d:d + w]}                 # Up at v sees Left's v − d
    from bumperlab.geometry import PinholeCamera
    from bumperlab.sensors.base import CameraImage, StereoCapture

    cam = PinholeCamera.from_focal(w, h, 500.0)
    images = {k: CameraImage(np.clip(v + rng.normal(0, 5, v.shape), 0, 255).astype(np.uint8),
                             cam, np.eye(4)) for k, v in views.items()}
    return StereoCapture(images=images, baseline_lr_m=0.2, baseline_lu_m=0.2)


def covered(cap, camera, region, rng, *, noise=5.0):
    """``cap`` with ``camera``'s lens covered over region = (y0, y1, x0, x1):
    uniform grey behind the sensor's own noise."""
    from dataclasses import replace

    y0, y1, x0, x1 = region
    img = cap.images[camera].image.copy()
    img[y0:y1, x0:x1] = np.clip(128 + rng.normal(0, noise, (y1 - y0, x1 - x0)), 0, 255)
    return replace(cap, images={**cap.images, camera: replace(cap.images[camera], image=img)})


@pytest.fixture
def lens():
    """Synthetic rig views: ``capture(rng, ...)`` and ``covered(cap, camera, region, rng)``."""
    return SimpleNamespace(capture=rig_capture, covered=covered)
