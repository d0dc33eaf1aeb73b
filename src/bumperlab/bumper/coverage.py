"""What a sensor vouches for: does it measure the end of its stop zone?

A sensor *measures* a vehicle-frame point when the point lies in its field of
view and at least its minimum range away (:attr:`bumperlab.sensors.base.Sensor.min_range_m`,
in the metric of :meth:`~bumperlab.sensors.base.Sensor.distance_m`). Its CLEAR
vouches for the stop zone only if it measures the path's whole cross-section
(:meth:`~bumperlab.bumper.volume.DetectionVolume.far_section`) over the last
stretch of the zone it can see, ``[x_e − δ, x_e]`` with

- ``x_e = min(stop zone end, sensor origin x + max range)``,
- ``δ = min(x_e − front_x_m, 2·v / f)``, the distance the truck drives in two
  frame periods:

an obstacle the truck drives towards crosses that window in at least two
frames and is seen there, in time. A sensor that does not measure it (nearer
than its minimum range, or below / beside its view) would never see such an
obstacle inside its stop zone, at any speed (slowing down shortens the zone
into the blind part): STOP. Why, and what is left out (an obstacle appearing
from the side inside the zone; a restart with something in the blind part):
``docs/decisions/002-what-a-sensor-vouches-for.md``.

The callbacks' results are checked: anything but what they promise (a bool
array of the right length; finite or infinite distances, never NaN) is an
``implausible:`` fault, never a pass.
"""

from __future__ import annotations

import math

import numpy as np

#: Cross-sections judged in the window ``[x_e − δ, x_e]`` (both ends included).
WINDOW_SAMPLES = 4
#: Frame periods the truck drives through the judged window: an obstacle
#: approached at full speed is inside it in at least this many frames.
WINDOW_FRAMES = 2.0


def reach_x_m(origin: np.ndarray, sensor_range_m: float | None) -> float:
    """x up to which the sensor measures straight ahead, metres: its origin
    plus its range (inf when the range is unknown); NaN for a NaN range."""
    if sensor_range_m is None:
        return math.inf
    return float(origin[0]) + float(sensor_range_m)


def checked_mask(result, n: int, what: str) -> tuple[np.ndarray | None, list[str]]:
    """A callback's per-point bool result, or the fault it is.

    Parameters
    ----------
    result : object
        What the callback returned for ``n`` points.
    n : int
        The number of points it was asked about.
    what : str
        The callback's name, for the message.

    Returns
    -------
    mask : (n,) bool or None
        None with a fault.
    faults : list of str
        ``implausible:`` unless ``result`` is a bool array of shape (n,)
        (a list of bools is taken; NaN, numbers, None or another length are
        faults: ``np.asarray(nan, bool)`` would read True).
    """
    if result is None:
        return None, [f"implausible: {what} returned None for {n} point(s): what the sensor "
                      "measures is unknown, it cannot vouch for the path"]
    arr = np.asarray(result)
    if arr.dtype != np.bool_ or arr.shape != (n,):
        return None, [f"implausible: {what} returned {arr.dtype} of shape {arr.shape} for {n} "
                      "point(s), expected bool of that length: it cannot vouch for the path"]
    return arr, []


def checked_distance(result, n: int, what: str) -> tuple[np.ndarray | None, list[str]]:
    """A callback's per-point distance, or the fault it is (as :func:`checked_mask`:
    a real array of shape (n,), no NaN; inf is allowed: never reached). Only
    real numbers are taken: text (``"5"``), complex numbers or bools would
    be read as distances by a float conversion."""
    try:
        raw = np.asarray(result)
        arr = raw.astype(float) if raw.dtype.kind in "iuf" else None
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (n,) or np.isnan(arr).any():
        shape = getattr(arr, "shape", None)
        return None, [f"implausible: {what} returned {type(result).__name__} {shape} for {n} "
                      "point(s), expected (n,) distances without NaN: it cannot vouch for "
                      "the path"]
    return arr, []


def window_x_m(volume, reach_x: float, *, speed_mps: float, frame_rate_hz: float) -> np.ndarray:
    """The x of the judged cross-sections, nearest first, metres.

    Parameters
    ----------
    volume : DetectionVolume
    reach_x : float
        :func:`reach_x_m`; an infinite or NaN reach ends the window at the
        stop zone's end (the range rule judges it, :func:`bumper_decision`).
    speed_mps, frame_rate_hz : float
        The vehicle's speed v and the sensor's frame rate f.

    Returns
    -------
    (WINDOW_SAMPLES,) float
        Evenly from ``x_e − δ`` to ``x_e`` (all ``x_e`` when v = 0).
    """
    x_e = volume.stop_end_x_m
    if math.isfinite(reach_x):
        x_e = min(x_e, reach_x)
    delta = min(x_e - volume.front_x_m, WINDOW_FRAMES * float(speed_mps) / float(frame_rate_hz))
    return np.linspace(x_e - max(delta, 0.0), x_e, WINDOW_SAMPLES)


def measured_end_faults(volume, *, in_view, floor_height_m: float, reach_x: float,
                        speed_mps: float, frame_rate_hz: float, distance=None,
                        min_range_m: float = 0.0) -> list[str]:
    """Faults unless the sensor measures the path's cross-section at the end
    of its stop zone (the module notes: the window ``[x_e − δ, x_e]``).

    Parameters
    ----------
    volume : DetectionVolume
    in_view : callable
        ``in_view(points) -> (n,) bool``
        (:meth:`bumperlab.sensors.base.Sensor.in_view`).
    floor_height_m : float
        The floor's height in the vehicle frame, metres.
    reach_x, speed_mps, frame_rate_hz
        See :func:`window_x_m`.
    distance : callable, optional
        ``distance(points) -> (n,) float``, metres
        (:meth:`bumperlab.sensors.base.Sensor.distance_m`); needed when
        ``min_range_m`` > 0.
    min_range_m : float
        The sensor's minimum range in that metric, metres.

    Returns
    -------
    faults : list of str
        One line: ``implausible:`` with where the sensor does not measure
        the section (how many of its points lie nearer than the minimum
        range, how many outside the view), or the callbacks' own faults.

    Raises
    ------
    ValueError
        ``min_range_m`` negative or not finite, or > 0 without ``distance``.
    """
    if not (math.isfinite(min_range_m) and min_range_m >= 0):
        raise ValueError(f"min_range_m must be a finite number >= 0, got {min_range_m!r}")
    if min_range_m > 0 and distance is None:
        raise ValueError("a min_range_m > 0 needs the sensor's distance callable")
    xs = window_x_m(volume, reach_x, speed_mps=speed_mps, frame_rate_hz=frame_rate_hz)
    sections = [volume.far_section(x_m=x, floor_height_m=floor_height_m) for x in xs]
    points = np.vstack(sections)
    seen, faults = checked_mask(in_view(points), len(points), "the field-of-view callback")
    if faults:
        return faults
    near = np.zeros(len(points), bool)
    if distance is not None:
        dist, faults = checked_distance(distance(points), len(points), "the distance callback")
        if faults:
            return faults
        near = dist < min_range_m
    missed = near | ~seen
    if not missed.any():
        return []
    k = int(np.flatnonzero(missed)[0]) // len(sections[0])     # the nearest section missed
    part = slice(k * len(sections[0]), (k + 1) * len(sections[0]))
    n_near, n_out = int(near[part].sum()), int((~seen[part]).sum())
    why = []
    if n_near:
        why.append(f"{n_near} lie nearer than its minimum range ({min_range_m:.2f} m)")
    if n_out:
        why.append(f"{n_out} outside its field of view")
    lo, hi = f"{xs[0]:.2f}", f"{xs[-1]:.2f}"
    span = f"x = {lo}" + ("" if lo == hi else f"..{hi}")
    return [f"implausible: the sensor does not measure the end of its stop zone ({span} m): "
            f"at x = {xs[k]:.2f} m, of the {len(sections[0])} points of the path's "
            f"cross-section ({volume.floor_margin_m:.2f}..{volume.vehicle_height_m:.2f} m "
            "above the floor), " + " and ".join(why) + "; an obstacle the truck drives "
            "towards would never be seen inside its stop zone: it cannot vouch for the path"]


#: Floor returns from this far before the stop zone's end on show that a
#: sensor of unknown field of view measures the path out to there, metres.
END_BAND_M = 0.5
#: Floor returns that band must hold (a handful could be stray points).
END_BAND_POINTS = 10


def floor_returns_at_end(points: np.ndarray, volume, *, floor_height_m: float = 0.0,
                         tolerance_m: float = 0.05) -> int:
    """Floor returns in the path from just before the stop zone's end on.

    For a sensor whose field of view is not known (a recorded cloud), the
    evidence that it measures the path out to where the stop zone ends: its
    points on the floor (within ``tolerance_m``) in the path's width from
    :data:`END_BAND_M` before ``volume.stop_end_x_m`` on.

    Parameters
    ----------
    points : (n, 3) float
        Vehicle frame, metres.
    volume : DetectionVolume
    floor_height_m, tolerance_m : float
        The floor's z and the band around it, metres.

    Returns
    -------
    int
        The number of such points.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    end = volume.stop_end_x_m
    inside = ((p[:, 0] >= end - END_BAND_M)
              & (np.abs(p[:, 1]) <= volume.path_width_m / 2)
              & (np.abs(p[:, 2] - floor_height_m) <= tolerance_m))
    return int(np.count_nonzero(inside))
