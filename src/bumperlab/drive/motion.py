"""The truck's kinematics over one frame period, as plain functions.

The truck drives straight along x. A command (a target speed) issued by the
bumper at time t takes effect ``vehicle.truck_reaction_s`` later (t2 of the
stopping distance); the speed then ramps to the target at the braking
deceleration a = v_rated² / (2·B) (:func:`braking_deceleration`), and stays
there. The same rate is used to slow down on SLOW and to speed up again: the
truck has one modelled rate of change of speed (``docs/decisions/017``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def braking_deceleration(speed_mps: float, braking_distance_m: float) -> float:
    """The deceleration that stops the truck from ``speed_mps`` within ``braking_distance_m``.

    Parameters
    ----------
    speed_mps : float
        The rated speed the braking distance is given at, m/s (> 0).
    braking_distance_m : float
        The braking distance B at that speed, metres (> 0).

    Returns
    -------
    float
        a = v² / (2·B), m/s².

    Examples
    --------
    >>> round(braking_deceleration(2.78, 5.0), 4)
    0.7728
    """
    if not (speed_mps > 0 and braking_distance_m > 0):
        raise ValueError(f"speed_mps and braking_distance_m must be > 0, got {speed_mps!r}, "
                         f"{braking_distance_m!r}")
    return speed_mps * speed_mps / (2.0 * braking_distance_m)


def ramp(x_m: float, v_mps: float, target_mps: float, rate_mps2: float,
         dt_s: float) -> tuple[float, float]:
    """Position and speed after ``dt_s`` of ramping toward ``target_mps``.

    Parameters
    ----------
    x_m, v_mps : float
        Position (m) and speed (m/s, >= 0) at the start.
    target_mps : float
        The speed the truck changes to, m/s (>= 0).
    rate_mps2 : float
        The rate of change of speed, m/s² (> 0).
    dt_s : float
        Duration, seconds (>= 0).

    Returns
    -------
    (x_m, v_mps) : tuple of float
        Exact for a constant rate until the target is reached, then a
        constant speed.

    Examples
    --------
    >>> ramp(0.0, 2.0, 0.0, 1.0, 5.0)       # stops after 2 s and 2 m
    (2.0, 0.0)
    """
    if dt_s < 0 or rate_mps2 <= 0:
        raise ValueError(f"dt_s must be >= 0 and rate_mps2 > 0, got {dt_s!r}, {rate_mps2!r}")
    dv = target_mps - v_mps
    t_ramp = min(dt_s, abs(dv) / rate_mps2)
    a = math.copysign(rate_mps2, dv) if dv else 0.0
    x = x_m + v_mps * t_ramp + 0.5 * a * t_ramp * t_ramp
    v = v_mps + a * t_ramp
    if t_ramp >= abs(dv) / rate_mps2:
        v = target_mps                       # no rounding drift past the target
    return x + v * (dt_s - t_ramp), v


@dataclass(frozen=True)
class TruckState:
    """The truck between frames.

    Attributes
    ----------
    x_m, speed_mps : float
        True position of the vehicle origin along x (m) and speed (m/s).
    target_mps : float
        The speed the truck is changing to (the command in effect).
    pending : tuple of (float, float)
        Commands not yet in effect: (time they take effect, s; target, m/s).
    stop_latched : bool
        A STOP was commanded and no restart is allowed yet.
    """

    x_m: float
    speed_mps: float
    target_mps: float
    pending: tuple = ()
    stop_latched: bool = False


def command(state: TruckState, decision: str, *, at_s: float, motion,
            reaction_s: float) -> TruckState:
    """The truck's answer to one fused decision made at ``at_s``.

    Parameters
    ----------
    state : TruckState
    decision : {"stop", "slow", "clear"}
        The fused bumper's decision.
    at_s : float
        When the decision is made (capture time + the detector's latency), s.
    motion : bumperlab.scenario.Motion
        ``speed_mps``, ``slow_speed_mps`` and ``auto_restart``.
    reaction_s : float
        The truck's reaction time t2, seconds.

    Returns
    -------
    TruckState
        STOP: target 0, latched. SLOW / CLEAR: ``slow_speed_mps`` /
        ``speed_mps``, unless a STOP is latched (ISO 3691-4 §4.1.14: no
        automatic restart), which only ``auto_restart`` releases, on CLEAR.
    """
    latched = state.stop_latched
    if decision == "stop":
        target, latched = 0.0, True
    elif latched and not (motion.auto_restart and decision == "clear"):
        return state
    else:
        target, latched = (motion.slow_speed_mps if decision == "slow"
                           else motion.speed_mps), False
    last = state.pending[-1][1] if state.pending else state.target_mps
    if target == last and latched == state.stop_latched:
        return state                         # nothing new to tell the drive
    return TruckState(state.x_m, state.speed_mps, state.target_mps,
                      state.pending + ((at_s + reaction_s, target),), latched)


def advance(state: TruckState, t0_s: float, dt_s: float, rate_mps2: float) -> TruckState:
    """Drive from ``t0_s`` for ``dt_s``, applying the commands that fall due.

    Parameters
    ----------
    state : TruckState
    t0_s, dt_s : float
        Start of the interval and its length, seconds.
    rate_mps2 : float
        The rate of change of speed (:func:`braking_deceleration`), m/s².

    Returns
    -------
    TruckState
        Commands due before ``t0_s + dt_s`` are in effect from their time on.
    """
    x, v, target, t = state.x_m, state.speed_mps, state.target_mps, t0_s
    end = t0_s + dt_s
    pending = list(state.pending)
    while pending and pending[0][0] < end:
        due, new_target = pending.pop(0)
        if due > t:
            x, v = ramp(x, v, target, rate_mps2, due - t)
            t = due
        target = new_target
    x, v = ramp(x, v, target, rate_mps2, end - t)
    return TruckState(x, v, target, tuple(pending), state.stop_latched)


def standstill(state: TruckState) -> bool:
    """The truck stands after a STOP and nothing will move it again."""
    return state.stop_latched and state.speed_mps == 0.0 and not state.pending
