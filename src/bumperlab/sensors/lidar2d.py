"""A planar pulsed lidar after the SICK LMS200, with finite beam spots.

A 180° scan (``resolution_deg`` 0.25/0.5/1°) at ``mount_height_m`` = 0.2 m;
each beam's spot (10 mm + 4.4 mrad · r) is sampled by ``subrays`` rays whose
echoes, w · (ρ + g) · cos(i) / r², merge within ``pulse_length_m`` into one
pulse; the first pulse above ``detection_threshold`` gives the range (a thin
cable wins, mixes with its background, or is missed), with 5 mm noise growing
for weak echoes, 1 mm steps, 8 m range. It sees the scene through
:meth:`Scene.cast` and :func:`albedo_at` only. The model and its numbers:
``docs/decisions/014-lidar2d-model.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bumperlab.geometry import PointCloud, transform_points
from bumperlab.sensors.base import ScanCapture, Sensor, in_world, mount_pose
from bumperlab.world.shading import albedo_at

#: LMS200 defaults for the keys a scenario may leave out.
DEFAULT_MOUNT_HEIGHT_M = 0.2
DEFAULT_DIVERGENCE_DEG = 0.25
#: Mirror turns per second; a scan at 0.5° interlaces 2 turns, at 0.25° 4.
MIRROR_HZ = 75.0
#: An echo this many times the threshold has the nominal range σ.
_NOMINAL_SNR = 4.0


def subray_pattern(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Sub-ray positions over a beam spot and their energy shares.

    Parameters
    ----------
    n : int
        Number of sub-rays; 1 gives the beam axis alone.

    Returns
    -------
    offsets : (n, 2) float
        Positions on the unit disc (1 = the spot's 1/e² radius), an
        equal-area Vogel spiral.
    weights : (n,) float
        Shares of the beam's energy under a Gaussian profile, summing to 1.
    """
    if n == 1:
        return np.zeros((1, 2)), np.ones(1)
    i = np.arange(n)
    rho = np.sqrt((i + 0.5) / n)
    phi = i * np.pi * (3.0 - np.sqrt(5.0))  # golden angle
    offsets = np.stack([rho * np.cos(phi), rho * np.sin(phi)], axis=1)
    weights = np.exp(-2.0 * rho**2)
    return offsets, weights / weights.sum()


def spot_diameter(range_m, *, exit_diameter_m: float, divergence_rad: float) -> np.ndarray:
    """Beam spot diameter (1/e²) at a range.

    Parameters
    ----------
    range_m : float or (n,) float
        Metres.
    exit_diameter_m : float
        Diameter at the front screen, metres.
    divergence_rad : float
        Full divergence angle, radians.

    Returns
    -------
    d : float or (n,) float
        Metres.
    """
    return exit_diameter_m + 2.0 * np.tan(divergence_rad / 2.0) * np.asarray(range_m, float)


def range_sigma(energy, *, sigma_m: float, threshold: float) -> np.ndarray:
    """Standard deviation of a measured range for an echo's energy.

    Parameters
    ----------
    energy : float or (n,) float
        Echo energy (units of a white spot-filling target at 1 m).
    sigma_m : float
        Nominal σ (strong echoes), metres.
    threshold : float
        The detection threshold, same units as ``energy``.

    Returns
    -------
    sigma : float or (n,) float
        Metres: ``sigma_m`` from 4x the threshold up, ∝ 1/√energy below.
    """
    e = np.maximum(np.asarray(energy, float), 1e-300)
    return sigma_m * np.sqrt(np.maximum(1.0, _NOMINAL_SNR * threshold / e))


def detect_pulses(distance: np.ndarray, signal: np.ndarray, *, pulse_length_m: float,
                  threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """The first detected echo of each beam from its sub-returns.

    Parameters
    ----------
    distance : (n, k) float
        Range of each of the k sub-rays of n beams, metres; ``inf`` = no hit.
    signal : (n, k) float
        Energy each sub-ray returns; 0 = none.
    pulse_length_m : float
        Sub-returns whose sorted ranges are closer than this merge into one
        echo (energy-weighted mean range).
    threshold : float
        Least echo energy the receiver detects.

    Returns
    -------
    range_m : (n,) float
        Range of the nearest echo at or above the threshold; ``nan`` = none.
    energy : (n,) float
        That echo's energy; 0 = none.
    """
    n, k = distance.shape
    d = np.where(signal > 0, distance, np.inf)
    order = np.argsort(d, axis=1, kind="stable")
    d = np.take_along_axis(d, order, axis=1)
    s = np.where(np.isfinite(d), np.take_along_axis(signal, order, axis=1), 0.0)
    with np.errstate(invalid="ignore"):
        gap = np.diff(d, axis=1) > pulse_length_m  # inf - inf = nan: same (empty) group
    group = np.concatenate([np.zeros((n, 1), np.int64), np.cumsum(gap, axis=1)], axis=1)
    flat = (np.arange(n)[:, None] * k + group).ravel()
    energy = np.bincount(flat, weights=s.ravel(), minlength=n * k).reshape(n, k)
    moment = np.bincount(flat, weights=(s * np.where(np.isfinite(d), d, 0.0)).ravel(),
                         minlength=n * k).reshape(n, k)
    detected = energy >= threshold
    first = np.argmax(detected, axis=1)
    rows = np.arange(n)
    ok = detected[rows, first]
    e = np.where(ok, energy[rows, first], 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(ok, moment[rows, first] / energy[rows, first], np.nan)
    return r, e


def scan_points(scan: ScanCapture) -> PointCloud:
    """The returns of a scan as 3D points in the vehicle frame.

    Parameters
    ----------
    scan : ScanCapture

    Returns
    -------
    PointCloud
        One point per beam with a return (beam axis times range), origin at
        the lidar.
    """
    ok = np.isfinite(scan.ranges)
    a, r = scan.angles[ok], scan.ranges[ok]
    local = np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(r)], axis=1)
    T = np.asarray(scan.T_vehicle_sensor, float)
    return PointCloud(transform_points(T, local), T[:3, 3])


@dataclass(frozen=True)
class Lidar2D(Sensor):
    """SICK LMS200-like planar lidar (module docstring: the model).

    Parameters
    ----------
    name : str
    config : bumperlab.scenario.Lidar2dConfig
    """

    kind: str = field(default="lidar2d", init=False)

    # -- resolved parameters ---------------------------------------------------
    @property
    def angles(self) -> np.ndarray:
        """(n,) beam angles in the scan plane, radians (0 ahead, + left)."""
        step = np.deg2rad(self.config.resolution_deg)
        n = self.config.n_beams
        return (np.arange(n) - (n - 1) / 2.0) * step

    @property
    def divergence_rad(self) -> float:
        """Full beam divergence, radians."""
        deg = self.config.beam_divergence_deg
        return float(np.deg2rad(DEFAULT_DIVERGENCE_DEG if deg is None else deg))

    @property
    def frame_rate_hz(self) -> float:
        """Scans per second: 75 Hz at 1°, interlaced turns at finer steps."""
        if self.config.frame_rate_hz is not None:
            return float(self.config.frame_rate_hz)
        turns = max(1.0, round(1.0 / self.config.resolution_deg))
        return MIRROR_HZ / turns

    @property
    def T_vehicle_sensor(self) -> np.ndarray:
        """(4, 4) pose of the scan frame (x ahead, y left, z up; scan in x–y)."""
        return mount_pose(self.config, default_height_m=DEFAULT_MOUNT_HEIGHT_M, optical=False)

    @property
    def max_range_m(self) -> float:
        """The scanner's range limit (8 m mode by default), metres."""
        return float(self.config.max_range_m)

    def in_view(self, points: np.ndarray) -> np.ndarray:
        """Which vehicle-frame points the scan reaches, column by column.

        A planar lidar measures only in its scan plane, so it is judged on
        vertical columns: the points sharing an (x, y) (the columns of
        :meth:`~bumperlab.bumper.volume.DetectionVolume.far_section`) are in
        view together when the plane crosses the column between their lowest
        and highest point, inside the fan (``fov_deg``) and the range. This
        tells a scan turned away from the path (backwards, tilted to the
        floor or the ceiling, beyond its range: the bumper STOPs) from one
        that sweeps across it; it does not mean the scan vouches for the
        column's whole height: the plane sees what it cuts, and the bumper
        asks :meth:`scan_plane` whether that is low enough for the lying
        test piece. Parameters and result as
        :meth:`bumperlab.sensors.base.Sensor.in_view`.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        T = self.T_vehicle_sensor
        normal, origin = T[:3, 2], T[:3, 3]
        cols, inverse = np.unique(p[:, :2], axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        z_lo = np.full(len(cols), np.inf)
        z_hi = np.full(len(cols), -np.inf)
        np.minimum.at(z_lo, inverse, p[:, 2])
        np.maximum.at(z_hi, inverse, p[:, 2])
        with np.errstate(divide="ignore", invalid="ignore"):
            # the height at which the plane n·(q − t) = 0 crosses each column
            h = (normal @ origin - cols @ normal[:2]) / normal[2]
        crossing = np.column_stack([cols, h]) - origin
        local = crossing @ T[:3, :3]          # scan frame: x ahead, y left
        bearing = np.arctan2(local[:, 1], local[:, 0])
        seen = (np.isfinite(h) & (h >= z_lo) & (h <= z_hi)
                & (np.abs(bearing) <= 0.5 * np.deg2rad(self.config.fov_deg))
                & (np.linalg.norm(local, axis=1) <= self.max_range_m))
        return seen[inverse]

    def distance_m(self, points: np.ndarray) -> np.ndarray:
        """Distance from the scanner at which its plane crosses each point's
        vertical line (inf where it does not cross it), metres: what its range
        limits apply to. Its pulse time of flight has no minimum range in
        this model (:attr:`min_range_m` 0)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        h, _ = self.scan_plane(p[:, :2])
        crossing = np.column_stack([p[:, :2], h]) - self.T_vehicle_sensor[:3, 3]
        d = np.linalg.norm(crossing, axis=1)
        return np.where(np.isfinite(d), d, np.inf)

    def scan_plane(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Height of the scan plane over vehicle-frame (x, y) and half the spot there.

        Parameters and result as :meth:`bumperlab.sensors.base.Sensor.scan_plane`:
        the plane through the beam axes (NaN or ±inf where a vertical line
        does not cross it once) and half of :meth:`spot_diameter` at the
        crossing's distance, the beam's energy reaching that far above and
        below its axis.
        """
        q = np.asarray(xy, dtype=float).reshape(-1, 2)
        T = self.T_vehicle_sensor
        normal, origin = T[:3, 2], T[:3, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            h = (normal @ origin - q @ normal[:2]) / normal[2]
            r = np.linalg.norm(np.column_stack([q, h]) - origin, axis=1)
        return h, 0.5 * self.spot_diameter(r)

    @property
    def angular_resolution(self) -> tuple[float, float]:
        """(step, step) in radians: one row of beams, spaced by the step."""
        step = float(np.deg2rad(self.config.resolution_deg))
        return step, step

    def spot_diameter(self, range_m) -> np.ndarray:
        """Spot diameter at ``range_m`` metres (see :func:`spot_diameter`)."""
        return spot_diameter(range_m, exit_diameter_m=self.config.exit_diameter_m,
                             divergence_rad=self.divergence_rad)

    def range_sigma(self, ranges, intensities) -> np.ndarray:
        """Range σ of returns from their range and intensity, metres.

        Parameters
        ----------
        ranges, intensities : (n,) float
            As in a :class:`ScanCapture`.

        Returns
        -------
        sigma : (n,) float
            The noise the capture drew with (see :func:`range_sigma`),
            including the quantisation step's share (step²/12).
        """
        r = np.asarray(ranges, float)
        energy = np.asarray(intensities, float) / np.maximum(r, 1e-9) ** 2
        s = range_sigma(energy, sigma_m=self.config.range_sigma_m,
                        threshold=self.config.detection_threshold)
        return np.sqrt(s**2 + self.config.range_resolution_m**2 / 12.0)

    # -- measuring -------------------------------------------------------------
    def _subrays(self, rng: np.random.Generator, T_world_vehicle=None):
        """Origins and unit directions of every sub-ray, (n_beams, k, 3) each,
        in the world frame of a vehicle at ``T_world_vehicle`` (None: the
        vehicle frame)."""
        a = self.angles
        offsets, weights = subray_pattern(self.config.subrays)
        turn = rng.uniform(0.0, 2.0 * np.pi, size=len(a))
        c, s = np.cos(turn)[:, None], np.sin(turn)[:, None]
        u = c * offsets[None, :, 0] - s * offsets[None, :, 1]  # across, in the plane
        v = s * offsets[None, :, 0] + c * offsets[None, :, 1]  # across, upwards
        ahead = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)[:, None, :]
        across = np.stack([-np.sin(a), np.cos(a), np.zeros_like(a)], axis=1)[:, None, :]
        up = np.array([0.0, 0.0, 1.0])
        lateral = u[..., None] * across + v[..., None] * up
        origins = 0.5 * self.config.exit_diameter_m * lateral
        dirs = ahead + np.tan(self.divergence_rad / 2.0) * lateral
        dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
        T = in_world(T_world_vehicle, self.T_vehicle_sensor)
        return (origins @ T[:3, :3].T + T[:3, 3], dirs @ T[:3, :3].T, weights)

    def capture(self, scene, rng: np.random.Generator, *, T_world_vehicle=None) -> ScanCapture:
        """Scan the scene once.

        Parameters
        ----------
        scene : bumperlab.world.scene.Scene
        rng : numpy.random.Generator
            Source of the sub-ray pattern's turn and the range noise.
        T_world_vehicle : (4, 4) array_like, optional
            Where the vehicle stands (:func:`~bumperlab.sensors.base.in_world`).

        Returns
        -------
        ScanCapture
            ``ranges`` nan and ``intensities`` 0 where a beam has no return.
        """
        c = self.config
        origins, dirs, weights = self._subrays(rng, T_world_vehicle)
        nb, k = origins.shape[:2]
        noise = rng.standard_normal(nb)
        hits = scene.cast(origins.reshape(-1, 3), dirs.reshape(-1, 3))
        # each sub-ray stands for 1/k of the spot: filter textures over that
        footprint = self.spot_diameter(np.where(hits.hit, hits.distance, 0.0)) / np.sqrt(k)
        rho = albedo_at(scene, hits, band="ir", footprint_m=footprint)
        retro = scene.material_array("retro")[hits.material]
        with np.errstate(invalid="ignore"):
            cos_i = np.clip(-np.einsum("ij,ij->i", hits.normals, dirs.reshape(-1, 3)), 0.0, 1.0)
            dist = hits.distance
            signal = np.where(hits.hit, (rho + retro) * cos_i / np.maximum(dist, 1e-6) ** 2, 0.0)
        signal = signal.reshape(nb, k) * weights[None, :]
        r, energy = detect_pulses(dist.reshape(nb, k), signal, pulse_length_m=c.pulse_length_m,
                                  threshold=c.detection_threshold)
        sigma = range_sigma(energy, sigma_m=c.range_sigma_m, threshold=c.detection_threshold)
        r = r + sigma * noise
        r = np.round(r / c.range_resolution_m) * c.range_resolution_m
        ok = np.isfinite(r) & (r > 0) & (r <= c.max_range_m)
        ranges = np.where(ok, r, np.nan)
        intensities = np.where(ok, energy * np.where(ok, r, 0.0) ** 2, 0.0)
        return ScanCapture(angles=self.angles, ranges=ranges, intensities=intensities,
                           T_vehicle_sensor=self.T_vehicle_sensor)

    def calibration(self) -> dict:
        """Intrinsics and the resolved model (calibration.yaml)."""
        c = self.config
        a = self.angles
        return {"model": "SICK LMS200 (8 m / mm mode)",
                "angle_min_rad": float(a[0]), "angle_max_rad": float(a[-1]),
                "angle_increment_rad": self.angular_resolution[0], "beams": int(len(a)),
                "max_range_m": float(c.max_range_m),
                "range_resolution_m": float(c.range_resolution_m),
                "range_sigma_m": float(c.range_sigma_m),
                "beam_divergence_rad": self.divergence_rad,
                "exit_diameter_m": float(c.exit_diameter_m),
                "pulse_length_m": float(c.pulse_length_m),
                "detection_threshold": float(c.detection_threshold),
                "subrays": int(c.subrays), "frame_rate_hz": self.frame_rate_hz}
