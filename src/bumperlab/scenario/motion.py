"""The ``motion`` block: the truck drives (CONTRACT 1.1, issue 15).

Optional: a scenario without it is one still frame, as before. Its keys are
checked like the rest of the file, and so is what a drive derives from them
together with the ``vehicle`` block (:func:`motion_faults`): the number of
frames, the braking deceleration, the speeds against the rated one.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from bumperlab.scenario.fields import _Strict, _upto

#: Longest drive, seconds (also the end of an ``until: stop`` drive that
#: gives no ``duration_s`` and never stops).
MAX_DURATION_S = 600.0
#: Most frames one drive may render (``duration_s`` × ``frame_rate_hz``):
#: ~1 s of CPU a trinocular frame, so about five hours.
MAX_DRIVE_FRAMES = 18000
#: Farthest the truck may start from the world origin along x, metres.
MAX_START_M = 10.0


class Odometry(_Strict):
    """``motion.odometry``: the noise of the pose the bumper believes.

    Attributes
    ----------
    sigma_per_m : float
        σ of the travelled distance after one metre, metres per √metre (a
        random walk: after d metres σ = sigma_per_m·√d), in [0, 0.2].
    yaw_sigma_deg_per_m : float
        σ of the heading after one metre, degrees per √metre, in [0, 5].
    """

    sigma_per_m: _upto(0.2, zero=True) = 0.01
    yaw_sigma_deg_per_m: _upto(5, zero=True) = 0.1


class Motion(_Strict):
    """The ``motion`` block (:mod:`bumperlab.drive`).

    Attributes
    ----------
    speed_mps : float
        Cruise speed, m/s, in (0, 20] and at most ``vehicle.speed_mps`` (the
        bumper's stopping distance is sized at that speed).
    slow_speed_mps : float
        Speed on SLOW, m/s, in (0, speed_mps]; default half of ``speed_mps``.
    start_m : float
        The truck's x at t = 0, metres, in [−10, 10]; the rig stands
        ``rig.distance_m`` ahead of it.
    duration_s : float, optional
        Length of the drive, seconds, in (0, 600].
    until : {"stop"}, optional
        ``stop``: the drive ends at standstill after a STOP (or at
        ``duration_s``, else at :data:`MAX_DURATION_S`). One of the two is needed.
    frame_rate_hz : float
        Frames per second rendered and judged, in (0, 60].
    odometry : Odometry
    temporal : bool
        Obstacles confirmed over frames by the temporal bumper
        (:mod:`bumperlab.bumper.temporal`; its latency enters S). Off by
        default: it does not yet confirm a thin object crossing the path
        within the latency S assumes (decision 012, "Known limits").
    auto_restart : bool
        Resume after a STOP once the path is CLEAR again. Default false: ISO
        3691-4 §4.1.14 allows no automatic restart after a protective stop.
    """

    speed_mps: _upto(20)
    slow_speed_mps: _upto(20) | None = None   # filled in from speed_mps
    start_m: Annotated[float, Field(ge=-MAX_START_M, le=MAX_START_M)] = 0.0
    duration_s: _upto(MAX_DURATION_S) | None = None
    until: Literal["stop"] | None = None
    frame_rate_hz: _upto(60) = 15.0
    odometry: Odometry = Odometry()
    auto_restart: bool = False
    temporal: bool = False

    @model_validator(mode="before")
    @classmethod
    def _default_slow_speed(cls, data):
        # the default depends on another key: filled in here so that the
        # resolved scenario shows it
        if isinstance(data, dict) and "slow_speed_mps" not in data:
            speed = data.get("speed_mps")
            if isinstance(speed, (int, float)) and not isinstance(speed, bool):
                data = {**data, "slow_speed_mps": 0.5 * float(speed)}
        return data

    @model_validator(mode="after")
    def _an_end(self):
        if self.duration_s is None and self.until is None:
            raise ValueError("give duration_s (seconds) or until: stop")
        if self.slow_speed_mps is not None and self.slow_speed_mps > self.speed_mps:
            raise ValueError(f"slow_speed_mps ({self.slow_speed_mps:g} m/s) must not exceed "
                             f"speed_mps ({self.speed_mps:g} m/s)")
        return self

    @property
    def end_s(self) -> float:
        """The longest the drive lasts, seconds."""
        return MAX_DURATION_S if self.duration_s is None else float(self.duration_s)

    @property
    def n_frames(self) -> int:
        """The most frames the drive renders (frames at t = k / frame_rate_hz < end_s, and t = 0)."""
        return int(math.ceil(self.end_s * self.frame_rate_hz - 1e-9))


def motion_faults(motion: Motion, vehicle, environment=None) -> list[str]:
    """What a drive cannot run with this vehicle, one text per fault (key first).

    Parameters
    ----------
    motion : Motion
    vehicle : bumperlab.scenario.Vehicle
    environment : bumperlab.scenario.Environment, optional
        Its ``drop_off_m``: the truck must start on the floor.

    Returns
    -------
    list of str
        Empty when the drive can run: the braking deceleration
        v²/(2·B), from ``vehicle.speed_mps`` and ``braking_distance_m``, is
        finite and > 0; the cruise speed is at most the rated one; the frame
        count is at most :data:`MAX_DRIVE_FRAMES`.
    """
    faults = []
    if motion.speed_mps > vehicle.speed_mps:
        faults.append(f"motion.speed_mps: {motion.speed_mps:g} m/s is above vehicle.speed_mps "
                      f"({vehicle.speed_mps:g} m/s), the speed the bumper's stopping distance "
                      "is sized for")
    if vehicle.braking_distance_m <= 0 or vehicle.speed_mps <= 0:
        faults.append("motion: a drive needs vehicle.braking_distance_m > 0 and "
                      "vehicle.speed_mps > 0 (the braking deceleration is "
                      "speed_mps² / (2 braking_distance_m))")
    drop = getattr(environment, "drop_off_m", None)
    if drop is not None and motion.start_m >= drop:
        faults.append(f"motion.start_m: the truck would start at x = {motion.start_m:g} m, at "
                      f"or beyond environment.drop_off_m ({drop:g} m), where the floor has "
                      "ended")
    if motion.n_frames > MAX_DRIVE_FRAMES:
        faults.append(f"motion.frame_rate_hz: {motion.n_frames} frames "
                      f"({motion.end_s:g} s at {motion.frame_rate_hz:g} Hz) are more than "
                      f"the {MAX_DRIVE_FRAMES} a drive may render; lower duration_s or "
                      "frame_rate_hz")
    return faults
