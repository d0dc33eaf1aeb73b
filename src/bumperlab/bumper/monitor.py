"""Input fault monitor: the bumper fails safe.

A sensor input that is missing, stale, frozen or implausible must give STOP,
never CLEAR. :func:`point_faults` and :func:`age_faults` are stateless
checks of one input, as are the camera image checks of
:mod:`bumperlab.bumper.image_checks`; :class:`FaultMonitor` adds what needs the previous frame (timestamps,
identical frames). Every fault is one line starting with its
class: ``missing:``, ``stale:``, ``frozen:``, ``implausible:``.
:func:`bumperlab.bumper.decision.stop_for_faults` turns faults into STOP, and
:func:`bumperlab.bumper.frame.bumper_decision` runs the monitor before
any processing.
"""

from __future__ import annotations

import math
import numpy as np
from numba import njit

from bumperlab.bumper.image_checks import frame_image_faults, named_images
from bumperlab.geometry import PointCloud

#: Points farther than this from the sensor are impossible, metres (beyond the
#: range of every modelled sensor: stereo 10 m, TOF 7.5 m, lidar 8 m).
MAX_RANGE_M = 50.0
#: Plausible heights in the vehicle frame, metres.
Z_LIMITS_M = (-5.0, 20.0)
#: Fewest points a 3D sensor's frame may hold: it sees at least the floor in
#: front of it (thousands of points in every rendered scene); fewer means the
#: sensor is blind, covered or pointed away.
MIN_3D_POINTS = 100
#: Earlier frames each input is compared with for the frozen test: a stuck
#: double or triple buffer repeats a frame two or three frames later.
FROZEN_HISTORY = 3

@njit(cache=True)
def _point_counts(p, origin, max_range2, z_lo, z_hi):
    # one pass instead of five NumPy ones over the cloud (the bumper judges
    # every frame's ~20 000 points): non-finite rows, rows beyond the range,
    # rows outside the z limits (the last two among finite rows only)
    bad = far = out_z = 0
    for i in range(p.shape[0]):
        x, y, z = p[i, 0], p[i, 1], p[i, 2]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            bad += 1
            continue
        dx, dy, dz = x - origin[0], y - origin[1], z - origin[2]
        far += dx * dx + dy * dy + dz * dz > max_range2
        out_z += z < z_lo or z > z_hi
    return bad, far, out_z


def point_faults(points, *, origin=None, max_range_m: float = MAX_RANGE_M,
                 z_limits_m: tuple[float, float] = Z_LIMITS_M, min_points: int = 1) -> list[str]:
    """Faults of one point cloud, judged on its own.

    Parameters
    ----------
    points : PointCloud or (n, 3) float or None
        Vehicle frame, metres.
    origin : (3,) float, optional
        Sensor origin for the range test; the cloud's own origin for a
        PointCloud, else the vehicle origin.
    max_range_m : float
        Points farther from the origin are impossible, metres.
    z_limits_m : (2,) float
        Plausible z range, metres.
    min_points : int
        Fewer points: the sensor is blind (a 3D sensor sees at least the
        floor). Use 0 for a planar lidar that may legitimately see nothing.

    Returns
    -------
    faults : list of str
    """
    if points is None:
        return ["missing: no point cloud"]
    if isinstance(points, PointCloud):
        origin = points.origin if origin is None else origin
        p = points.points
    else:
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3:
            return [f"implausible: points have shape {p.shape}, expected (n, 3)"]
    origin = np.zeros(3) if origin is None else np.asarray(origin, dtype=float).reshape(3)
    if not np.isfinite(origin).all():
        # the range test below would pass every point
        return [f"implausible: sensor origin {origin.tolist()} not finite"]
    if len(p) < min_points:
        return [f"missing: {len(p)} point(s), at least {min_points} expected"]
    bad, far, out_z = _point_counts(np.ascontiguousarray(p, dtype=np.float64), origin,
                                    float(max_range_m) ** 2, float(z_limits_m[0]),
                                    float(z_limits_m[1]))
    if bad:
        return [f"implausible: {bad} non-finite point(s) (NaN/inf)"]
    faults = []
    if far:
        faults.append(f"implausible: {far} point(s) beyond {max_range_m:g} m of the sensor")
    if out_z:
        faults.append(f"implausible: {out_z} point(s) with z outside "
                      f"[{z_limits_m[0]:g}, {z_limits_m[1]:g}] m")
    return faults


def age_faults(frame_timestamp_s: float | None, now_s: float, *, max_age_s: float,
               frame_period_s: float) -> list[str]:
    """Faults of a frame's age at ``now_s``, judged on its own.

    Parameters
    ----------
    frame_timestamp_s : float or None
        Capture time of the frame, seconds.
    now_s : float
        Time of the check, same clock, seconds.
    max_age_s : float
        A frame older than this is stale, seconds.
    frame_period_s : float
        A frame more than one period in the future is implausible, seconds.

    Returns
    -------
    faults : list of str
    """
    if frame_timestamp_s is None:
        return ["missing: no frame timestamp"]
    ts = float(frame_timestamp_s)
    if not (math.isfinite(ts) and math.isfinite(now_s)):
        return [f"implausible: timestamp {ts!r} or clock {now_s!r} not finite"]
    age = now_s - ts
    if age > max_age_s:
        return [f"stale: frame is {age:.3f} s old (max {max_age_s:.3f} s)"]
    if age < -frame_period_s:
        return [f"implausible: frame timestamp {-age:.3f} s in the future"]
    return []


def coverage_faults(section: np.ndarray, visible: np.ndarray | None) -> list[str]:
    """Fault when the sensor does not see the whole cross-section of the path.

    A sensor turned away from the path, tilted to the floor or mounted above
    the volume returns a plausible cloud without a point in the path: its
    CLEAR would vouch for space it never looked at.

    Parameters
    ----------
    section : (n, 3) float
        :meth:`~bumperlab.bumper.volume.DetectionVolume.far_section`.
    visible : (n,) bool or None
        Which of them the sensor's field of view holds
        (:meth:`bumperlab.sensors.base.Sensor.in_view`); None: unknown (no check).

    Returns
    -------
    faults : list of str
    """
    if visible is None:
        return []
    from bumperlab.bumper.coverage import checked_mask

    visible, faults = checked_mask(visible, len(section), "the field-of-view callback")
    if faults:
        return faults
    missed = int(np.count_nonzero(~visible))
    if not missed:
        return []
    x = float(section[0, 0]) if len(section) else float("nan")
    return [f"implausible: the field of view misses {missed} of {len(visible)} points of the "
            f"path's cross-section at x = {x:.2f} m: the sensor cannot vouch for the path"]


def _same(a: np.ndarray, b: np.ndarray | None) -> bool:
    """Byte-identical arrays (same shape, dtype and values)."""
    return b is not None and a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)


class FaultMonitor:
    """Watches one sensor's inputs frame after frame.

    Parameters
    ----------
    frame_rate_hz, latency_s : float
        The sensor's frame rate (Hz); the expected delay from exposure to the
        check (the detector's latency when it checks its output), s.
    max_age_s : float, optional
        Older at ``now_s``: stale (default ``latency_s + 2 / frame_rate_hz``).
    max_range_m, z_limits_m, min_points
        See :func:`point_faults`.
    image_options : dict, optional
        Keyword options for :func:`~bumperlab.bumper.image_checks.image_faults`.

    Notes
    -----
    Faults found:
    - missing: no timestamp, no input, fewer than ``min_points`` points;
    - stale: ``now_s - frame_timestamp_s > max_age_s``;
    - frozen: the timestamp did not advance, or an input byte-identical to
      one of its last :data:`FROZEN_HISTORY` copies (noise never repeats:
      A, dropout, A is frozen, and A, B, A, B too);
    - implausible: a timestamp not finite, going back or a frame period
      ahead; NaN/inf or impossible points; black, saturated, constant or
      textureless images (:func:`frame_image_faults`).

    The state is updated on every call, faulty or not; :meth:`reset` forgets it.

    Examples
    --------
    >>> mon = FaultMonitor(frame_rate_hz=25.0)
    >>> pts = np.array([[2.0, 0.0, 0.0], [3.0, 0.1, 0.5]])
    >>> mon.check(0.00, 0.01, points=pts)
    []
    >>> mon.check(0.04, 0.05, points=pts + 0.001)
    []
    >>> mon.check(0.08, 0.40, points=pts + 0.002)[0][:6]
    'stale:'
    """

    def __init__(self, *, frame_rate_hz: float, latency_s: float = 0.0,
                 max_age_s: float | None = None, max_range_m: float = MAX_RANGE_M,
                 z_limits_m: tuple[float, float] = Z_LIMITS_M, min_points: int = 1,
                 image_options: dict | None = None):
        if not (math.isfinite(frame_rate_hz) and frame_rate_hz > 0):
            raise ValueError(f"frame_rate_hz must be > 0, got {frame_rate_hz!r}")
        if not (math.isfinite(latency_s) and latency_s >= 0):
            raise ValueError(f"latency_s must be a finite number >= 0, got {latency_s!r}")
        if max_age_s is not None and not (math.isfinite(max_age_s) and max_age_s > 0):
            # a NaN or infinite limit would never call a frame stale
            raise ValueError(f"max_age_s must be a finite number > 0, got {max_age_s!r}")
        self.frame_period_s = 1.0 / frame_rate_hz
        self.max_age_s = (latency_s + 2.0 * self.frame_period_s) if max_age_s is None \
            else float(max_age_s)
        self.point_options = {"max_range_m": max_range_m, "z_limits_m": z_limits_m,
                              "min_points": min_points}
        self.image_options = dict(image_options or {})
        self.reset()

    def reset(self) -> None:
        """Forget the previous frame."""
        self._last_timestamp_s: float | None = None
        self._history: dict = {}   # input name -> its last FROZEN_HISTORY copies

    def check(self, frame_timestamp_s: float | None, now_s: float, *, images=None,
              points=None, min_points: int | None = None) -> list[str]:
        """Faults of this frame; empty when the input can be trusted.

        Parameters
        ----------
        frame_timestamp_s, now_s : float
            As in :func:`age_faults` (the timestamp may be None: missing).
        images : mapping of name to (h, w) array, or a capture, an array, a sequence, optional
            See :func:`named_images` (a depth sensor's intensity image is
            not judged).
        points : PointCloud or (n, 3) float, optional
        min_points : int, optional
            Replaces the monitor's ``min_points`` for this frame (the
            bumper's one rule, :func:`bumperlab.bumper.frame.bumper_decision`).

        Returns
        -------
        faults : list of str
        """
        faults = []
        if images is None and points is None:
            faults.append("missing: no images and no points")
        faults += self._timestamp_faults(frame_timestamp_s, now_s)

        frames = {}
        if images is not None:
            faults += frame_image_faults(images, **self.image_options)
            for name, img in named_images(images):
                if img is not None:
                    frames["image " + name] = np.array(img, copy=True)
        if points is not None:
            options = dict(self.point_options)
            if min_points is not None:
                options["min_points"] = int(min_points)
            faults += point_faults(points, **options)
            p = points.points if isinstance(points, PointCloud) else np.asarray(points, float)
            if p.size:
                frames["point cloud"] = np.array(p, copy=True)
        for what, frame in frames.items():
            # each input against its own last copies, kept while a frame lacks
            # it (A, none, A is frozen too), several of them (A, B, A, B)
            kept = self._history.setdefault(what, [])
            back = next((k for k, old in enumerate(kept) if _same(frame, old)), None)
            if back is not None:   # counted in frames that held this input
                faults.append(f"frozen: {what} identical to its "
                              + ("previous copy" if back == 0 else f"copy {back + 1} frames back"))
            kept.insert(0, frame)
            del kept[FROZEN_HISTORY:]
        return faults

    def _timestamp_faults(self, ts, now_s) -> list[str]:
        faults = age_faults(ts, now_s, max_age_s=self.max_age_s,
                            frame_period_s=self.frame_period_s)
        if ts is None or not math.isfinite(float(ts)):
            return faults
        ts = float(ts)
        last, self._last_timestamp_s = self._last_timestamp_s, ts
        if last is not None and ts < last:
            faults.insert(0, f"implausible: timestamp went backwards ({ts:.6f} s after "
                             f"{last:.6f} s)")
        elif last is not None and ts == last:
            faults.insert(0, f"frozen: timestamp not advancing ({ts:.6f} s)")
        return faults
