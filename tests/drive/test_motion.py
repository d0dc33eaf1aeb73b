"""The truck's kinematics, with numbers (bumperlab.drive.motion)."""

import math
from types import SimpleNamespace

import pytest

from bumperlab.drive.motion import (TruckState, advance, braking_deceleration, command, ramp,
                                    standstill)

RATED = 2.78
BRAKING = 5.0
A = RATED ** 2 / (2 * BRAKING)        # 0.77284 m/s²


def _motion(speed=RATED, slow=1.39, auto_restart=False):
    return SimpleNamespace(speed_mps=speed, slow_speed_mps=slow, auto_restart=auto_restart)


def _drive(state, motion, decisions, *, dt=1 / 15, reaction=0.1, latency=0.05):
    """Feed one decision per frame; returns the states after each frame."""
    t, states = 0.0, []
    for d in decisions:
        state = command(state, d, at_s=t + latency, motion=motion, reaction_s=reaction)
        state = advance(state, t, dt, A)
        t += dt
        states.append(state)
    return states


def test_braking_deceleration_stops_the_rated_speed_within_the_braking_distance():
    assert braking_deceleration(RATED, BRAKING) == pytest.approx(0.77284)
    with pytest.raises(ValueError):
        braking_deceleration(RATED, 0.0)


def test_ramp_is_exact_for_a_constant_rate_then_holds_the_target():
    assert ramp(0.0, 2.0, 0.0, 1.0, 5.0) == (2.0, 0.0)
    x, v = ramp(1.0, 1.0, 3.0, 0.5, 2.0)      # accelerating, not yet there
    assert (x, v) == (pytest.approx(1.0 + 2.0 + 1.0), pytest.approx(2.0))


@pytest.mark.parametrize("dt", [1 / 15, 1 / 7, 0.5])
def test_a_stop_from_2_78_mps_takes_reaction_then_the_braking_distance(dt):
    start = TruckState(0.0, RATED, RATED)
    states = _drive(start, _motion(), ["stop"] * 200, dt=dt)
    end = states[-1]
    # moved at full speed for latency + t2, then exactly B = v²/(2a) = 5 m
    assert end.speed_mps == 0.0 and standstill(end)
    assert end.x_m == pytest.approx(RATED * (0.05 + 0.1) + BRAKING, abs=1e-9)


def test_slow_goes_to_the_slow_speed_after_the_reaction_time():
    states = _drive(TruckState(0.0, RATED, RATED), _motion(), ["slow"] * 90)
    assert states[0].speed_mps == RATED       # not yet in effect (latency + t2 = 0.15 s)
    assert states[-1].speed_mps == pytest.approx(1.39)
    # from 2.78 to 1.39 at a: (2.78² − 1.39²) / (2a) = 3.75 m of ramp
    t_end = 90 / 15
    ramp_s = (RATED - 1.39) / A
    expected = RATED * 0.15 + 3.75 + 1.39 * (t_end - 0.15 - ramp_s)
    assert states[-1].x_m == pytest.approx(expected, abs=1e-9)


def test_no_restart_after_a_stop_without_auto_restart():
    states = _drive(TruckState(0.0, 1.0, 1.0), _motion(speed=1.0, slow=0.5),
                    ["stop"] * 3 + ["clear"] * 60)
    assert all(s.speed_mps == 0.0 for s in states[-30:])
    assert standstill(states[-1])


def test_auto_restart_resumes_on_clear_but_not_on_slow():
    m = _motion(speed=1.0, slow=0.5, auto_restart=True)
    slow_after = _drive(TruckState(0.0, 1.0, 1.0), m, ["stop"] * 40 + ["slow"] * 30)
    assert slow_after[-1].speed_mps == 0.0
    clear_after = _drive(TruckState(0.0, 1.0, 1.0), m, ["stop"] * 40 + ["clear"] * 40)
    assert clear_after[39].speed_mps == 0.0
    assert clear_after[-1].speed_mps == pytest.approx(1.0) and not clear_after[-1].stop_latched


def test_a_command_takes_effect_only_after_latency_and_reaction():
    state = command(TruckState(0.0, 1.0, 1.0), "stop", at_s=0.05, motion=_motion(),
                    reaction_s=0.1)
    state = advance(state, 0.0, 0.1, A)       # the brake is not on yet
    assert state.speed_mps == 1.0 and state.x_m == pytest.approx(0.1)
    state = advance(state, 0.1, 0.1, A)       # on from 0.15 s
    assert state.speed_mps == pytest.approx(1.0 - A * 0.05)
    assert not math.isclose(state.x_m, 0.2)
