"""Find the rig's reflector in a 2D scan and measure its centre.

The reflector is the run of adjacent beams whose intensity is far above
any Lambertian surface (which returns at most 1): retro-reflective sheeting
sends hundreds of times more light back to the source. Its centre is the
mean of the run's points; its direction (the strip's line) gives a first,
coarse yaw of the rig. The uncertainty of both follows from the range noise
and the angular step (:mod:`bumperlab.groundtruth.measurement`): the strip
must be wide enough to be hit by several beams (thesis: "wide enough to be
detected ... with a typical resolution of 0.25°").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bumperlab.errors import InputError
from bumperlab.groundtruth.measurement import BeamPoints, run_estimate

#: Intensity above which a return counts as the retro-reflector (a white
#: Lambertian surface face on returns 1).
REFLECTOR_INTENSITY = 2.0
#: Neighbouring returns further apart than this (metres) are different objects.
MAX_JUMP_M = 0.1


@dataclass(frozen=True)
class ReflectorMeasurement:
    """The reflector as the scan shows it (vehicle frame).

    Attributes
    ----------
    center : (2,) float
        Centre of the reflector's face (x, y), metres.
    covariance : (2, 2) float
        Covariance of ``center``, m².
    yaw : float
        The rig's yaw from the strip's direction, radians (the strip runs
        along the rig's y axis).
    yaw_variance : float
        rad².
    beams : (m,) int
        Indices of the beams on the reflector.
    """

    center: np.ndarray
    covariance: np.ndarray
    yaw: float
    yaw_variance: float
    beams: np.ndarray


def bright_runs(points: BeamPoints, *, threshold: float = REFLECTOR_INTENSITY,
                max_jump_m: float = MAX_JUMP_M) -> list[np.ndarray]:
    """Runs of adjacent beams with a bright return.

    Parameters
    ----------
    points : BeamPoints
    threshold : float
        Least intensity of a reflector return.
    max_jump_m : float
        Neighbours whose points are further apart start a new run, metres.

    Returns
    -------
    runs : list of (m,) int
        Beam indices of each run, in scan order.
    """
    idx = np.flatnonzero(points.valid & (points.intensities >= threshold))
    if len(idx) == 0:
        return []
    jump = np.linalg.norm(np.diff(points.xy[idx], axis=0), axis=1)
    cut = (np.diff(idx) > 1) | (jump > max_jump_m)
    return np.split(idx, np.flatnonzero(cut) + 1)


def require_bright(points: BeamPoints, *, threshold: float = REFLECTOR_INTENSITY,
                   source: str = "scan") -> list[np.ndarray]:
    """:func:`bright_runs`, refusing a scan without any.

    Parameters
    ----------
    points : BeamPoints
    threshold : float
        Least intensity of a reflector return (a white Lambertian surface
        face on returns 1).
    source : str
        Names the scan in the message.

    Returns
    -------
    runs : list of (m,) int
        As :func:`bright_runs` (default ``max_jump_m``); never empty.

    Raises
    ------
    InputError
        No return is bright enough to be the reflector.
    """
    runs = bright_runs(points, threshold=threshold)
    if not runs:
        top = np.max(points.intensities[points.valid]) if points.valid.any() else 0.0
        raise InputError(f"{source}: no reflector found: no return has intensity >= "
                         f"{threshold:g} (brightest {top:.2f}; {int(points.valid.sum())} of "
                         f"{len(points.ranges)} beams returned)")
    return runs


def strip_yaw(points: BeamPoints, beams: np.ndarray) -> tuple[float, float]:
    """The yaw of a strip from a line through its points, and its variance.

    Parameters
    ----------
    points : BeamPoints
    beams : (m,) int

    Returns
    -------
    yaw : float
        Radians; the strip is the rig's y axis, so yaw 0 is a strip along
        the vehicle's y. With one beam: facing the lidar, variance 0.25 rad².
    variance : float
        rad², from the range noise across the line.
    """
    p = points.xy[beams]
    if len(beams) < 2:
        rel = p[0] - points.origin
        return float(np.arctan2(rel[1], rel[0])), 0.25
    c = p - p.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    t = vt[0] if vt[0, 1] >= 0 else -vt[0]
    spread = float(np.sum((c @ t) ** 2))
    var = float(np.mean(points.sigma[beams] ** 2)) / max(spread, 1e-12)
    return float(np.arctan2(-t[0], t[1])), var


def find_reflector(points: BeamPoints, lidar, *, width_m: float,
                   threshold: float = REFLECTOR_INTENSITY,
                   source: str = "scan") -> ReflectorMeasurement:
    """Locate the reflector strip in a scan.

    Parameters
    ----------
    points : BeamPoints
        The scan's returns (:func:`bumperlab.groundtruth.measurement.beam_points`).
    lidar : bumperlab.sensors.lidar2d.Lidar2D
        The scanner's model (its spot size).
    width_m : float
        The strip's width, metres (the rig model's).
    threshold : float
        Least intensity of a reflector return.
    source : str
        Names the scan in messages.

    Returns
    -------
    ReflectorMeasurement

    Raises
    ------
    InputError
        No run of bright returns, or none as wide as the strip.
    """
    runs = require_bright(points, threshold=threshold, source=source)
    best, best_key = None, None
    for run in runs:
        r = float(np.nanmean(points.ranges[run]))
        spacing = r * points.step_rad
        extent = float(np.linalg.norm(points.xy[run[-1]] - points.xy[run[0]]))
        if extent > width_m + float(lidar.spot_diameter(r)) + 2.0 * spacing:
            continue  # wider than the strip can look: not the reflector
        key = (len(run), float(points.intensities[run].sum()))
        if best_key is None or key > best_key:
            best, best_key = run, key
    if best is None:
        raise InputError(f"{source}: no reflector found: {len(runs)} bright run(s), none as "
                         f"narrow as a {width_m:.2f} m strip")
    yaw, yaw_var = strip_yaw(points, best)
    r = float(np.nanmean(points.ranges[best]))
    tangent = np.array([-np.sin(yaw), np.cos(yaw)])
    center, cov = run_estimate(points, best, width_m=width_m,
                               spot_m=float(lidar.spot_diameter(r)), tangent=tangent)
    return ReflectorMeasurement(center=center, covariance=cov, yaw=yaw, yaw_variance=yaw_var,
                                beams=best)
