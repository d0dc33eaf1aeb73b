"""A frame's age at the time of the decision, against what S assumes.

The stopping distance S counts the sensor's reaction time as
``t1 = latency + one frame period`` (:func:`bumperlab.bumper.stopping.sensor_reaction_time`):
an obstacle that appears just after an exposure is in the next frame, one
period later, and decided ``latency`` after that exposure. A decision made on
a frame older than ``latency`` therefore reacts later than S allows, however
fresh the frame was when the work began: it is judged when the decision is
made, not before the work.
"""

from __future__ import annotations

import math

#: Rounding slack of the comparison, seconds (a clock read as
#: ``timestamp + latency`` may land one ulp beyond it).
AGE_SLACK_S = 1e-9


def decision_age_faults(timestamp_s: float | None, now_s: float, *, latency_s: float,
                        frame_rate_hz: float) -> list[str]:
    """Faults of a frame's age at the decision.

    Parameters
    ----------
    timestamp_s : float or None
        Capture (exposure) time of the frame, seconds.
    now_s : float
        The clock when the decision is made, same clock, seconds.
    latency_s : float
        The exposure-to-decision latency S was computed with, seconds.
    frame_rate_hz : float
        The sensor's frame rate, Hz (for the message's t1).

    Returns
    -------
    faults : list of str
        ``stale:`` when ``now_s − timestamp_s > latency_s``, with the
        numbers; ``missing:`` / ``implausible:`` without a finite timestamp
        or clock.

    Examples
    --------
    >>> decision_age_faults(10.0, 10.04, latency_s=0.05, frame_rate_hz=30.0)
    []
    >>> decision_age_faults(10.0, 11.7, latency_s=0.05, frame_rate_hz=30.0)[0][:40]
    'stale: at the decision the frame is 1.70'
    """
    if timestamp_s is None:
        return ["missing: no frame timestamp: the frame's age at the decision cannot be judged"]
    ts, now = float(timestamp_s), float(now_s)
    if not (math.isfinite(ts) and math.isfinite(now)):
        return [f"implausible: timestamp {ts!r} or clock {now!r} at the decision not finite"]
    age = now - ts
    if age > latency_s + AGE_SLACK_S:
        t1 = latency_s + 1.0 / frame_rate_hz
        return [f"stale: at the decision the frame is {age:.3f} s old, more than the "
                f"{latency_s:.3f} s latency the stopping distance assumes (t1 = {t1:.3f} s "
                "with one frame period): the truck would react later than S allows"]
    return []
