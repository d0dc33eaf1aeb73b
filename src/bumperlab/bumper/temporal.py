"""The temporal bumper: obstacle points count once the world confirms them.

A phantom (a mismatch of repeated structure, a reflection) sits at a fixed
place relative to the truck and slides through the world as the truck
drives; a real obstacle stays where it is. Every frame's obstacle points
(any sensor: stereo, Kinect, TOF, lidar) update an evidence grid in the
world (odometry) frame (:mod:`bumperlab.bumper.temporal_grid`): the cells
they fall in are hits, the cells the sensor saw through this frame are
misses. A cell is an obstacle when hit in ``confirm_frames`` (N) of the last
``window_frames`` (M) frames with its log-odds above even; the frame's
points in confirmed cells, and the remembered points of confirmed cells the
frame did not hit, are what the decision is taken on
(:func:`temporal_decision`). Only the obstacle-point verdict is filtered:
faults and every other rule of the frame pass on at once.

Why these numbers, and what the filter costs in the stopping distance:
docs/decisions/012-temporal-bumper.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from bumperlab.bumper import temporal_grid as grid
from bumperlab.bumper.decision import BumperDecision, Decision, decide, stop_for_faults
from bumperlab.bumper.stopping import from_vehicle
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.geometry import PointCloud


#: The frame rate the default frame counts were chosen at, Hz (decision 012).
TUNED_RATE_HZ = 15.0


@dataclass(frozen=True)
class TemporalSettings:
    """The temporal filter's parameters (defaults: docs/decisions/012-temporal-bumper.md).

    Attributes
    ----------
    cell_m : float
        Side of a grid cell, metres.
    confirm_frames : int
        N: hit frames, of the last M, that confirm a cell (the detection
        frames in S).
    window_frames : int
        M: frames the hit count looks back over (N <= M <= 32).
    min_cell_points : int
        Points of one frame in a cell that make it a hit (>= 1; 1 for a
        sparse planar scanner whose thin test piece gives one point).
    hit_log_odds, miss_log_odds : float
        Log-odds added per hit frame / subtracted per miss frame (> 0, >= 0).
    max_log_odds, min_log_odds : float
        Clamps of the log-odds; ``min_log_odds + N * hit_log_odds`` must be
        > 0, so that N hit frames confirm a cell whatever it was before.
    approach_mps : float
        Speed, m/s, up to which an object coming toward the truck or
        crossing its path still confirms its cells (the hits it left in the
        cells ahead and beside count, never those behind; 0: only
        world-static objects confirm). 1.6: a walking person's approach
        speed of ISO 13855.
    max_range_m : float
        Points farther than this (horizontally) from the vehicle origin are
        not tracked, metres.
    grid_cells : int
        Slots per side of the rolling grid, a power of two; ``grid_cells *
        cell_m`` must exceed ``2 * max_range_m``.
    processing_s : float
        The stage's processing budget, seconds, in S (the benchmark
        ``temporal_update_ms`` checks it).
    """

    cell_m: float = 0.1
    confirm_frames: int = 6
    window_frames: int = 9
    min_cell_points: int = 2
    hit_log_odds: float = 1.0
    miss_log_odds: float = 0.6
    max_log_odds: float = 2.0
    min_log_odds: float = -1.0
    approach_mps: float = 1.6
    max_range_m: float = 24.0
    grid_cells: int = 512
    processing_s: float = 0.002

    def __post_init__(self):
        for name in ("cell_m", "hit_log_odds", "max_log_odds", "max_range_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        for name in ("miss_log_odds", "processing_s", "approach_mps"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        for name in ("confirm_frames", "window_frames", "min_cell_points", "grid_cells"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        if not self.confirm_frames <= self.window_frames <= 32:
            raise ValueError(f"need confirm_frames <= window_frames <= 32, got "
                             f"{self.confirm_frames} of {self.window_frames}")
        if not (math.isfinite(self.min_log_odds) and self.min_log_odds < 0):
            raise ValueError(f"min_log_odds must be a finite number < 0, got "
                             f"{self.min_log_odds!r}")
        if self.min_log_odds + self.confirm_frames * self.hit_log_odds <= 0:
            raise ValueError("min_log_odds + confirm_frames * hit_log_odds must be > 0 "
                             "(N hit frames must confirm a cell, or S's latency is wrong)")
        if self.grid_cells & (self.grid_cells - 1):
            raise ValueError(f"grid_cells must be a power of two, got {self.grid_cells}")
        if self.grid_cells * self.cell_m <= 2.0 * self.max_range_m:
            raise ValueError(f"grid_cells * cell_m ({self.grid_cells * self.cell_m:g} m) must "
                             f"exceed 2 * max_range_m ({2 * self.max_range_m:g} m)")

    @classmethod
    def at_rate(cls, frame_rate_hz: float, **values) -> "TemporalSettings":
        """The default N and M as times (0.4 s and 0.6 s, chosen at 15 Hz), in frames at a rate.

        Phantoms are rejected by the truck's travel over the confirmation,
        so N and M scale with the frame rate; N >= 2 (one frame confirms
        nothing), M <= 32.

        Examples
        --------
        >>> s = TemporalSettings.at_rate(5.0)
        >>> s.confirm_frames, s.window_frames, TemporalSettings.at_rate(30.0).confirm_frames
        (2, 3, 12)
        """
        f = float(frame_rate_hz) / TUNED_RATE_HZ
        n = max(2, round(cls.confirm_frames * f))
        m = min(32, max(n, round(cls.window_frames * f)))
        return cls(**{"confirm_frames": n, "window_frames": m, **values})

    @property
    def hold_frames(self) -> int:
        """Frames a confirmed cell stays confirmed after its last hit, at most: M - N."""
        return self.window_frames - self.confirm_frames


@dataclass(frozen=True)
class Confirmed:
    """What one :meth:`TemporalFilter.update` confirmed.

    Attributes
    ----------
    points : (k, 3) float
        Vehicle frame, metres (z as given): the frame's points in confirmed
        cells, then the remembered points of confirmed cells not hit this frame.
    frame_mask : (K,) bool
        Which of the frame's points are confirmed.
    n_held : int
        Remembered points among ``points`` (the last rows).
    n_missed : int
        Cells the frame saw free.
    """

    points: np.ndarray
    frame_mask: np.ndarray
    n_held: int
    n_missed: int


@dataclass(frozen=True)
class FreeSpace:
    """Where a sensor sees through to its nearest hit: the places misses may fall.

    Attributes
    ----------
    samples : (S, 2) float
        Vehicle-frame (x, y) over the detection volume's footprint, within
        range and (for every height of the volume) in view, half a cell
        apart, metres.
    origin_xy : (2,) float
        The sensor origin's (x, y), vehicle frame, metres.
    sample_range : (S,) float
        Horizontal range of each sample from the origin, metres.
    sample_bin : (S,) int64
        Bearing bin of each sample (:data:`~bumperlab.bumper.temporal_grid.BEARING_BINS`).
    """

    samples: np.ndarray
    origin_xy: np.ndarray
    sample_range: np.ndarray
    sample_bin: np.ndarray


def free_space(volume: DetectionVolume, origin, *, cell_m: float, range_m: float | None = None,
               in_view=None, floor_height_m: float = 0.0) -> FreeSpace:
    """The places of the volume a sensor sees when nothing is in the way.

    Parameters
    ----------
    volume : DetectionVolume
    origin : (3,) float
        Sensor origin, vehicle frame, metres.
    cell_m : float
        Grid cell, metres (the samples are half a cell apart).
    range_m : float, optional
        The sensor's range from its origin, metres; a place counts if its
        whole column (floor margin to vehicle height) lies within it.
    in_view : callable, optional
        ``in_view(points) -> (n,) bool`` (vehicle frame,
        :meth:`bumperlab.sensors.base.Sensor.in_view`): a place counts if its
        column's bottom and top are both in view (a view frustum is convex).
        Anything but such an array: no place counts (no misses, fail safe).
    floor_height_m : float
        Floor height in the vehicle frame, metres (the volume's heights are above it).

    Returns
    -------
    FreeSpace
    """
    step = 0.5 * float(cell_m)
    half = 0.5 * volume.path_width_m
    xs = np.arange(volume.front_x_m + 0.5 * step, volume.slow_end_x_m, step)
    ys = np.arange(volume.center_y_m - half + 0.5 * step, volume.center_y_m + half, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    o = np.asarray(origin, dtype=float).reshape(3)
    dx, dy = xy[:, 0] - o[0], xy[:, 1] - o[1]
    r = np.hypot(dx, dy)
    keep = np.ones(len(xy), bool)
    if range_m is not None:
        dz = np.maximum(np.abs(volume.floor_margin_m + floor_height_m - o[2]),
                        np.abs(volume.vehicle_height_m + floor_height_m - o[2]))
        keep &= np.hypot(r, dz) <= float(range_m) if math.isfinite(range_m) else False
    if in_view is not None:
        for z in (volume.floor_margin_m, volume.vehicle_height_m):
            pts = np.column_stack([xy, np.full(len(xy), z + floor_height_m)])
            seen = in_view(pts)
            ok = isinstance(seen, np.ndarray) and seen.shape == (len(xy),)
            keep &= np.asarray(seen, bool) if ok else False
    return FreeSpace(xy[keep], o[:2].copy(), r[keep], grid.bearing_bins(dx[keep], dy[keep]))


class TemporalFilter:
    """An evidence grid in the world frame that confirms obstacle points over frames.

    One per sensor, kept across its frames (:meth:`update` once per frame);
    :meth:`reset` forgets everything (a new drive, a relocalised odometry).

    Parameters
    ----------
    settings : TemporalSettings, optional
    """

    def __init__(self, settings: TemporalSettings | None = None):
        self.settings = TemporalSettings() if settings is None else settings
        if not isinstance(self.settings, TemporalSettings):
            raise ValueError(f"settings must be TemporalSettings, got {type(settings).__name__}")
        self._free_cache: tuple | None = None
        self.reset()

    def reset(self) -> None:
        """Forget every cell, remembered point and frame."""
        self._state = grid.new_state(self.settings.grid_cells)
        self._nearest = np.empty(grid.BEARING_BINS)
        self._held = np.zeros((0, 3))      # world x, y and the points' own z
        self._frame = -1
        self._last_t_s = self._previous_t_s = -math.inf

    @property
    def last_t_s(self) -> float:
        """Time of the last update, seconds (-inf before the first)."""
        return self._last_t_s

    @property
    def frames(self) -> int:
        """Frames given to :meth:`update` since the last reset."""
        return self._frame + 1

    def added_reaction_s(self, frame_rate_hz: float) -> float:
        """The stage's added reaction time, seconds: (N - 1) frame periods + processing.

        The single-frame bumper's t1 already counts one frame period
        (:func:`~bumperlab.bumper.stopping.sensor_reaction_time`).
        """
        return temporal_reaction_s(self.settings, frame_rate_hz) - 1.0 / float(frame_rate_hz)

    def update(self, points_vehicle, pose, t_s: float, *, volume: DetectionVolume | None = None,
               origin=(0.0, 0.0, 0.0), range_m: float | None = None, in_view=None,
               floor_height_m: float = 0.0) -> Confirmed:
        """Add one frame's obstacle points; the points the grid confirms.

        Parameters
        ----------
        points_vehicle : (K, 3) float
            Obstacle points, vehicle frame, z = height above the floor, metres.
        pose : (3,) float
            The vehicle's odometry pose in the world: x_m, y_m, yaw_rad.
        t_s : float
            The frame's time, seconds (increasing).
        volume : DetectionVolume, optional
            With it, only points in its height band update the grid, and the
            sensor's free space over its footprint (:func:`free_space`) gets
            misses; without, every point updates and nothing is missed.
        origin, range_m, in_view, floor_height_m
            The sensor (see :func:`free_space`).

        Returns
        -------
        Confirmed
        """
        s = self.settings
        pts = np.asarray(points_vehicle, dtype=float).reshape(-1, 3)
        pose = np.asarray(pose, dtype=float).reshape(3)
        if not (np.isfinite(pose).all() and math.isfinite(t_s)):
            raise ValueError(f"pose and t_s must be finite, got {pose.tolist()}, {t_s!r}")
        if t_s <= self._last_t_s:
            raise ValueError(f"t_s must increase: {t_s!r} after {self._last_t_s!r}")
        band, footprint = _band_and_footprint(volume, s.max_range_m)
        self._previous_t_s, self._last_t_s = self._last_t_s, float(t_s)
        self._frame += 1
        frame, st = self._frame, self._state
        o = np.asarray(origin, dtype=float).reshape(3)
        period = t_s - self._previous_t_s
        approach = grid.approach_masks(s.cell_m, s.window_frames, period, s.approach_mps)
        mask, world_xy = grid.hit_cells(pts, band, footprint, pose, o[:2], frame, s.cell_m,
                                        s.grid_cells, s.confirm_frames, s.window_frames,
                                        s.min_cell_points, s.hit_log_odds, s.max_log_odds,
                                        approach, st["key_x"], st["key_y"], st["log_odds"],
                                        st["history"], st["last_frame"], st["hit_frame"],
                                        st["count"], st["count_frame"], st["conf"],
                                        st["conf_frame"], self._nearest)
        n_missed = 0
        if volume is not None and s.miss_log_odds > 0:
            space = self._free_space(volume, o, range_m, in_view, floor_height_m)
            n_missed = grid.miss_cells(space.samples, space.sample_range, space.sample_bin,
                                       grid.widen_nearest(self._nearest), s.cell_m, pose, frame,
                                       s.cell_m, s.grid_cells, s.miss_log_odds, s.min_log_odds,
                                       st["key_x"], st["key_y"], st["log_odds"], st["history"],
                                       st["last_frame"], st["hit_frame"])
        keep = grid.held_points(self._held, frame, s.cell_m, s.grid_cells, s.confirm_frames,
                                s.window_frames, st["key_x"], st["key_y"], st["log_odds"],
                                st["history"], st["last_frame"], st["hit_frame"])
        held_world = np.compress(keep, self._held, axis=0)
        now, now_world = grid.gather(pts, world_xy, mask)
        if len(held_world):
            self._held = np.concatenate([now_world, held_world])
            out = np.concatenate([now, _to_vehicle(held_world, pose)])
        else:
            self._held, out = now_world, now
        return Confirmed(out, mask, len(held_world), int(n_missed))

    def _free_space(self, volume, origin, range_m, in_view, floor_height_m) -> FreeSpace:
        """:func:`free_space`, kept while the sensor and the volume stay the same."""
        key = (volume, tuple(origin), range_m, in_view, floor_height_m)
        if self._free_cache is None or self._free_cache[0] != key:
            space = free_space(volume, origin, cell_m=self.settings.cell_m, range_m=range_m,
                               in_view=in_view, floor_height_m=floor_height_m)
            self._free_cache = (key, space)
        return self._free_cache[1]


def _band_and_footprint(volume: DetectionVolume | None, max_range_m: float):
    """(3,) z band and range, (4,) x0, x1, y0, y1 footprint for :func:`grid.hit_cells`."""
    if volume is None:
        return (np.array([-np.inf, np.inf, max_range_m]),
                np.array([np.inf, -np.inf, np.inf, -np.inf]))       # no footprint
    half = 0.5 * volume.path_width_m
    if math.hypot(volume.slow_end_x_m, abs(volume.center_y_m) + half) > max_range_m:
        raise ValueError(f"the volume reaches beyond max_range_m ({max_range_m:g} m): "
                         "points there would never be confirmed")
    return (np.array([volume.floor_margin_m, volume.vehicle_height_m, max_range_m]),
            np.array([volume.front_x_m, volume.slow_end_x_m, volume.center_y_m - half,
                      volume.center_y_m + half]))


def _to_vehicle(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = points[:, 0] - pose[0], points[:, 1] - pose[1]
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, points[:, 2]])


def temporal_reaction_s(settings: TemporalSettings, frame_rate_hz: float) -> float:
    """Detection frames x frame period + processing: the reaction time a confirmation needs.

    Parameters
    ----------
    settings : TemporalSettings
    frame_rate_hz : float
        The sensor's frame rate, Hz (> 0).

    Returns
    -------
    float
        ``confirm_frames / frame_rate_hz + processing_s``, seconds (add the
        detector's own latency for t1).

    Examples
    --------
    >>> round(temporal_reaction_s(TemporalSettings(confirm_frames=3), 15.0), 4)
    0.202
    """
    if not (math.isfinite(frame_rate_hz) and frame_rate_hz > 0):
        raise ValueError(f"frame_rate_hz must be a finite number > 0, got {frame_rate_hz!r}")
    return settings.confirm_frames / float(frame_rate_hz) + settings.processing_s


def temporal_stopping_distance(vehicle_cfg, settings: TemporalSettings, *,
                               detector_latency_s: float, frame_rate_hz: float) -> float:
    """Stopping distance S with the temporal stage's latency in it, metres.

    :func:`~bumperlab.bumper.stopping.from_vehicle` with the confirmation
    frames as detection frames and the processing budget added to the
    detector's latency; call :func:`~bumperlab.bumper.frame.bumper_decision`
    with the same (``detection_frames=settings.confirm_frames``,
    ``detector_latency_s=latency + settings.processing_s``) so that the
    volume the frame judges has this S.
    """
    return from_vehicle(vehicle_cfg, detector_latency_s=detector_latency_s + settings.processing_s,
                        frame_rate_hz=frame_rate_hz, detection_frames=settings.confirm_frames)


def temporal_decision(frame_decision: BumperDecision, obstacle_cloud: PointCloud,
                      volume: DetectionVolume | None, temporal_filter: TemporalFilter, pose,
                      t_s: float, *, range_m: float | None = None, in_view=None,
                      floor_height_m: float = 0.0) -> BumperDecision:
    """One sensor's frame decision with its obstacle-point verdict confirmed over time.

    A decision that does not rest on obstacle points (a fault, a drop-off's
    STOP: no ``obstacle_rule``) passes on as it is, the same frame (the grid
    only ages). Otherwise the obstacle verdict is :func:`decide` on the
    points the filter confirms, and the frame's other rules
    (``obstacle_rule.otherwise``: range, drop-off in the slow zone, floor,
    scan plane) stand beside it: the more severe wins.

    Parameters
    ----------
    frame_decision : BumperDecision
        From :func:`~bumperlab.bumper.frame.bumper_decision` (called with
        ``detection_frames=settings.confirm_frames``; see
        :func:`temporal_stopping_distance`).
    obstacle_cloud : PointCloud
        The obstacle points returned beside it, vehicle frame.
    volume : DetectionVolume or None
        The volume to decide in; None = the frame's own. Must equal the
        frame's (same S) when given.
    temporal_filter : TemporalFilter
        This sensor's filter.
    pose : (3,) float
        Odometry pose of the vehicle: x_m, y_m, yaw_rad.
    t_s : float
        The frame's time, seconds.
    range_m, in_view, floor_height_m
        The sensor, for its free space (:func:`free_space`).

    Returns
    -------
    BumperDecision
        STOP, the filter untouched, if the pose or the time is not finite or
        the time does not increase (fail safe: the grid cannot place the frame).
    """
    pose = np.asarray(pose, dtype=float).reshape(3)
    if not (np.isfinite(pose).all() and math.isfinite(t_s)):
        return stop_for_faults([f"implausible: odometry pose {pose.tolist()} at t = {t_s!r} s"])
    if t_s <= temporal_filter.last_t_s:
        return stop_for_faults([f"stale: frame time {t_s!r} s not after the last "
                                f"({temporal_filter.last_t_s!r} s)"])
    rule = frame_decision.obstacle_rule
    if rule is None:
        temporal_filter.update(np.zeros((0, 3)), pose, t_s)
        return frame_decision
    if volume is not None and rule.volume is not None and volume != rule.volume:
        raise ValueError("volume differs from the frame's (build both with the same S: "
                         "temporal_stopping_distance)")
    volume = rule.volume if volume is None else volume
    if len(obstacle_cloud) != len(rule.heights_m):
        raise ValueError(f"obstacle_cloud has {len(obstacle_cloud)} points, the frame's "
                         f"decision {len(rule.heights_m)}: pass the cloud returned with it")
    levelled = obstacle_cloud.points.copy()
    levelled[:, 2] = rule.heights_m
    s = temporal_filter.settings
    conf = temporal_filter.update(levelled, pose, t_s, volume=volume,
                                  origin=obstacle_cloud.origin, range_m=range_m,
                                  in_view=in_view, floor_height_m=floor_height_m)
    verdict = decide(PointCloud(conf.points, obstacle_cloud.origin), volume,
                     **rule.decide_options)
    tag = (f"temporal ({s.confirm_frames} of {s.window_frames} frames, {s.cell_m:.2f} m cells; "
           f"{int(conf.frame_mask.sum())} of {len(levelled)} point(s) confirmed, "
           f"{conf.n_held} held)")
    if (verdict.decision is not Decision.CLEAR
            and verdict.decision.severity >= rule.otherwise.decision.severity):
        return replace(verdict, reason=f"{tag}: {verdict.reason}")
    if rule.otherwise.decision is Decision.CLEAR:
        return replace(rule.otherwise, reason=f"{tag}: {verdict.reason}")
    return replace(rule.otherwise, reason=f"{tag}: {rule.otherwise.reason}")
