"""Stopping distance of a driverless truck (SPEC §5, thesis eq. 2.1).

.. math::

    S = w \\cdot (V_{max} (t_1 + t_2) + B) + Z_M + F

with :math:`w = 1.1` the brake-wear factor, :math:`t_1` the sensor system's
reaction time, :math:`t_2` the truck's, :math:`B` the maximum braking distance,
:math:`Z_M` the maximum measuring error and :math:`F` the foot clearance.
"""

from __future__ import annotations

import math

#: Brake-wear factor of eq. 2.1 (10 %, as in scanner manuals).
WEAR_FACTOR = 1.1
#: Maximum measuring error ZM, metres (typical scanner-manual margin).
MEASURING_ERROR_M = 0.1
#: Foot clearance F, metres (typical scanner-manual margin).
FOOT_CLEARANCE_M = 0.15


def _check_nonneg(**values: float) -> None:
    for name, v in values.items():
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")


def sensor_reaction_time(latency_s: float, frame_rate_hz: float, *,
                         detection_frames: int = 1) -> float:
    """Sensor system reaction time t1, seconds.

    Worst case: an obstacle appears just after a frame was exposed, so it is
    captured one frame period later and reported after the detector's latency.
    A detector that reports an obstacle only once it has seen it in
    ``detection_frames`` frames (a temporal filter,
    :mod:`bumperlab.bumper.temporal`) reports it that many frame periods later.

    Parameters
    ----------
    latency_s : float
        Time from exposure to decision (capture, matching, decision), seconds.
    frame_rate_hz : float
        Frames per second of the sensor (> 0).
    detection_frames : int
        Frames in which an obstacle must be seen before it is reported (>= 1).

    Returns
    -------
    t1 : float
        ``latency_s + detection_frames / frame_rate_hz``, seconds.

    Examples
    --------
    >>> round(sensor_reaction_time(0.1, 25.0), 6)
    0.14
    >>> round(sensor_reaction_time(0.1, 25.0, detection_frames=3), 6)
    0.22
    """
    _check_nonneg(latency_s=latency_s)
    if not (math.isfinite(frame_rate_hz) and frame_rate_hz > 0):
        raise ValueError(f"frame_rate_hz must be a finite number > 0, got {frame_rate_hz!r}")
    if isinstance(detection_frames, bool) or int(detection_frames) != detection_frames \
            or detection_frames < 1:
        raise ValueError(f"detection_frames must be an integer >= 1, got {detection_frames!r}")
    return float(latency_s) + int(detection_frames) / float(frame_rate_hz)


def stopping_distance(*, speed_mps: float, sensor_reaction_s: float, truck_reaction_s: float,
                      braking_distance_m: float, measuring_error_m: float = MEASURING_ERROR_M,
                      foot_clearance_m: float = FOOT_CLEARANCE_M,
                      wear_factor: float = WEAR_FACTOR) -> float:
    """Minimum distance S at which an obstacle must be detected (eq. 2.1).

    Parameters
    ----------
    speed_mps : float
        Maximum speed Vmax, m/s.
    sensor_reaction_s : float
        Sensor system reaction time t1, s (see :func:`sensor_reaction_time`).
    truck_reaction_s : float
        Truck reaction time t2, s.
    braking_distance_m : float
        Maximum braking distance B, m.
    measuring_error_m : float
        Maximum measuring error ZM, m.
    foot_clearance_m : float
        Foot clearance F, m.
    wear_factor : float
        Brake-wear factor (>= 1); 1.1 in the thesis.

    Returns
    -------
    S : float
        Metres, counted from the vehicle front.

    Examples
    --------
    Paper IV's AGV, 10 km/h, 5 m braking, t1 = 0.14 s, t2 = 0.1 s:

    >>> round(stopping_distance(speed_mps=10 / 3.6, sensor_reaction_s=0.14,
    ...                         truck_reaction_s=0.1, braking_distance_m=5.0), 4)
    6.4833
    """
    _check_nonneg(speed_mps=speed_mps, sensor_reaction_s=sensor_reaction_s,
                  truck_reaction_s=truck_reaction_s, braking_distance_m=braking_distance_m,
                  measuring_error_m=measuring_error_m, foot_clearance_m=foot_clearance_m)
    if not (math.isfinite(wear_factor) and wear_factor >= 1.0):
        raise ValueError(f"wear_factor must be a finite number >= 1, got {wear_factor!r}")
    travel = speed_mps * (sensor_reaction_s + truck_reaction_s) + braking_distance_m
    return float(wear_factor * travel + measuring_error_m + foot_clearance_m)


def from_vehicle(vehicle_cfg, *, detector_latency_s: float, frame_rate_hz: float,
                 detection_frames: int = 1) -> float:
    """Stopping distance S for a scenario's ``vehicle`` block and one sensor.

    Parameters
    ----------
    vehicle_cfg : bumperlab.scenario.Vehicle
        Anything with ``speed_mps``, ``braking_distance_m``,
        ``truck_reaction_s``, ``measuring_error_m`` and ``foot_clearance_m``.
    detector_latency_s : float
        The sensor's exposure-to-decision latency, seconds.
    frame_rate_hz : float
        The sensor's frame rate, Hz.
    detection_frames : int
        Frames an obstacle must be seen in before it counts (>= 1; see
        :func:`sensor_reaction_time`).

    Returns
    -------
    S : float
        Metres.
    """
    return stopping_distance(
        speed_mps=vehicle_cfg.speed_mps,
        sensor_reaction_s=sensor_reaction_time(detector_latency_s, frame_rate_hz,
                                               detection_frames=detection_frames),
        truck_reaction_s=vehicle_cfg.truck_reaction_s,
        braking_distance_m=vehicle_cfg.braking_distance_m,
        measuring_error_m=vehicle_cfg.measuring_error_m,
        foot_clearance_m=vehicle_cfg.foot_clearance_m,
    )
