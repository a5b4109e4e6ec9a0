# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The guaranteed range lower bound and command limit (docs/BOUND.md).

Against analytic cases and as a property of the 1-D closed loop (issue 13 item 1).
"""

from dataclasses import replace
import math
import os

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from profiles import corridor
import pytest

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.range_bound import ChairMotionBound, ChairResponse, range_lower_bound
from zcbf_assist.core.whill_sim import WhillSimLogic, WhillSimParams
from zcbf_assist.params import dissertation

pytestmark = pytest.mark.unit
GAIN = 1.0 / 80.0


def test_ideal_chair_travel_is_the_integral_of_the_commands() -> None:
    bound = ChairMotionBound(ChairResponse())
    bound.advance(0.0)
    bound.record(0.0, 1.0)
    bound.advance(0.5)
    bound.record(0.5, -0.4)
    bound.advance(1.0)
    assert bound.displacement(0.0, 1.0) == pytest.approx(0.5 - 0.2)
    assert bound.displacement(0.25, 1.0) == pytest.approx(0.25 - 0.2)


def test_delay_and_acceleration_limit_give_the_braking_travel() -> None:
    # 1 m/s, then 0 at t = 1 s: after a 0.1 s delay the chair brakes at 1 m/s^2: the travel
    # after the command changed is 0.1 + 1/2 = 0.6 m
    bound = ChairMotionBound(ChairResponse(delay=0.1, acceleration=1.0))
    bound.advance(0.0)
    bound.record(0.0, 1.0)
    bound.advance(1.0)
    bound.record(1.0, 0.0)
    bound.advance(3.0)
    assert bound.displacement(1.0, 3.0) == pytest.approx(0.6)
    # and the fall-back need, planned at t = 1 s, is the same travel for an obstacle at rest
    plan = ChairMotionBound(ChairResponse(delay=0.1, acceleration=1.0))
    plan.advance(0.0)
    plan.record(0.0, 1.0)
    plan.advance(1.0)
    assert plan.fallback_need(1.0, 0.0, 0.0, 0.0) == pytest.approx(0.6)
    # with an obstacle closing at 0.5 m/s the chair must reach -0.5 m/s: (1.5)(0.1) + 1.5^2/2
    assert plan.fallback_need(1.0, -0.5, 0.0, 0.5) == pytest.approx(0.15 + 1.125)


def test_command_limit_is_the_largest_command_whose_fall_back_fits() -> None:
    bound = ChairMotionBound(ChairResponse())
    bound.advance(0.0)
    # ideal chair: need = (c + cbar) hold; 0.1 m available, hold 0.015 s, cbar 0.4 m/s
    limit = bound.command_limit(0.0, 0.1, 0.015, 0.4, -0.4, 1.25)
    assert limit == pytest.approx(0.1 / 0.015 - 0.4) or limit == 1.25
    assert bound.command_limit(0.0, 0.003, 0.015, 0.4, -0.4, 1.25) == \
        pytest.approx(0.003 / 0.015 - 0.4, abs=1e-5)
    assert bound.command_limit(0.0, -0.01, 0.015, 0.4, -0.4, 1.25) == -0.4


def test_range_lower_bound_is_the_formula() -> None:
    assert range_lower_bound(2.0, 0.03, 0.1, 0.05, 0.4) == pytest.approx(2.0 - 0.03 - 0.1 - 0.02)


def test_a_closing_speed_bound_above_the_reverse_limit_is_refused() -> None:
    with pytest.raises(ParameterError, match='closing_speed_bound'):
        corridor(closing_speed_bound=0.6, max_assist_reverse=0.4)
    assert corridor(closing_speed_bound=0.3).closing_speed == 0.3
    assert corridor().closing_speed == corridor().max_assist_reverse == 0.4


def _ready(logic: AssistLogic, now: float, u_h: float, distance: float) -> None:
    logic.on_joy(now, [0.0, u_h / 100.0], [])
    logic.on_range(now, distance, 0.28, 0.0, 2.95)
    logic.on_estimate(now, 0.0, True)


@pytest.mark.parametrize('allow', [True, False])
def test_too_close_to_measure_backs_off_at_most_at_max_assist_reverse(allow: bool) -> None:
    logic = AssistLogic(corridor(allow_assist_reverse=allow))
    _ready(logic, 0.0, 60.0, 2.0)
    logic.step(0.0)
    logic.on_range(0.01, -math.inf, 0.28, 0.0)
    cmd = logic.step(0.01)
    assert cmd.total == pytest.approx(-0.4 / GAIN if allow else 0.0)
    # the rider's own reverse is never limited
    logic.on_joy(0.02, [0.0, -1.0], [])
    assert logic.step(0.02).total == -100.0


def test_an_unconverged_observer_no_longer_stops_the_chair() -> None:
    # an obstacle appears 2 m ahead: the settling observer's fail-safe took 60 % to 0; with
    # the bound the filter on r_lb decides (here: no intervention needed at all)
    logic = AssistLogic(corridor())
    logic.on_joy(0.0, [0.0, 0.6], [])
    logic.on_range(0.0, 2.0, 0.28, 0.0)
    logic.on_estimate(0.0, 0.0, False)
    cmd = logic.step(0.0)
    assert not cmd.failsafe and cmd.total == pytest.approx(60.0)
    old = AssistLogic(replace(corridor(), robust_range_bound=False))
    old.on_joy(0.0, [0.0, 0.6], [])
    old.on_range(0.0, 2.0, 0.28, 0.0)
    old.on_estimate(0.0, 0.0, False)
    assert old.step(0.0).failsafe


def test_a_range_that_ages_shrinks_the_bound_and_the_command() -> None:
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 100.0, 0.6)
    fresh = logic.step(0.0)
    logic.on_joy(0.15, [0.0, 1.0], [])
    late = logic.step(0.15)                        # the same range, 0.15 s old
    assert late.total < fresh.total
    assert logic.range_lower_bound < 0.6 - 0.03 - 0.4 * 0.15 + 1e-9


def test_a_dead_camera_stops_the_chair_and_never_backs_it_blind() -> None:
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 60.0, 0.5)
    totals = [logic.step(k / 100.0).total for k in range(1, 400)
              if not logic.on_joy(k / 100.0, [0.0, 0.6], [])]
    assert min(totals[150:]) >= 0.0 and totals[-1] == 0.0


# ---------------------------------------------------------------- the invariant, as a property
#: Runs of the property (ZCBF_PROPERTY_RUNS=10000 for the figure of docs/BOUND.md).
PROPERTY_RUNS = int(os.environ.get('ZCBF_PROPERTY_RUNS', '200'))


@settings(max_examples=PROPERTY_RUNS, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), closing=st.floats(0.0, 0.4),
       latency=st.floats(0.0, 0.05), error=st.floats(0.0, 0.03),
       rate=st.sampled_from([30.0, 60.0, 90.0]), u_h=st.floats(20.0, 100.0),
       delay=st.sampled_from([0.0, 0.02]), accel=st.sampled_from([0.0, 1.25]))
def test_the_bound_holds_and_the_margin_is_never_entered(seed, closing, latency, error, rate,
                                                          u_h, delay, accel) -> None:
    """1-D model: r_lb <= r at every step, and r > margin throughout (docs/BOUND.md).

    An obstacle closing at up to cbar, readings 0.1 m under to delta over the truth, latency
    up to 0.05 s, dropout bursts up to 0.5 s; the chair may lag the command by the delay and
    brake at the acceleration limit the assist is told.
    """
    rng = np.random.default_rng(seed)
    params = corridor(range_error_bound=0.03, actuation_delay=delay,
                          chair_acceleration_limit=accel)
    logic = AssistLogic(params)
    chair = WhillSimLogic(WhillSimParams(acceleration_limit=accel, actuation_delay=delay))
    obstacle, dt = float(rng.uniform(0.9, 3.0)), 0.001
    speed = closing * rng.uniform(0.0, 1.0, 8)       # piecewise-constant closing speed
    frame, next_frame, pending = 1.0 / rate, 0.0, []
    dropout_until, next_step, t = -1.0, 0.0, 0.0
    while t < 6.0:
        obstacle -= speed[int(t)] * dt
        chair.step(t, dt)
        gap = obstacle - chair.position
        assert gap > params.margin, (t, gap)
        if t >= next_frame - 1e-12:
            next_frame += frame
            if rng.random() < 0.03:
                dropout_until = t + rng.uniform(0.0, 0.5)
            if t >= dropout_until:
                reading = gap + rng.uniform(-0.1, error)
                pending.append((t + latency * rng.uniform(0.0, 1.0), t, reading))
        while pending and pending[0][0] <= t:
            _, capture, reading = pending.pop(0)
            logic.on_range(t, reading, 0.28, t - capture, 2.95)
            logic.on_estimate(t, -closing, True, t - capture)
            cmd = logic.step(t)
            chair.on_joy(t, [0.0, cmd.total / 100.0])
        if t >= next_step - 1e-12:
            logic.on_joy(t, [0.0, u_h / 100.0], [])
            if logic.due(t):
                cmd = logic.step(t)
                chair.on_joy(t, [0.0, cmd.total / 100.0])
                assert logic.range_lower_bound <= gap + 1e-9 or \
                    not math.isfinite(logic.range_lower_bound)
            next_step += 0.01
        t += dt


def test_a_hazard_that_cannot_be_followed_closer_is_not_docked_at() -> None:
    # 0.2 m beyond the margin in front of a still hazard: docking (kappa 0.05) still creeps
    # forward; a drop-off seen only down to 0.6 m (its Range min_range) keeps the
    # dissertation's 1/4 and holds the chair back
    totals = {}
    for min_range in (0.28, 0.6):
        logic = AssistLogic(corridor())
        logic.on_joy(0.0, [0.0, 0.6], [])
        logic.on_range(0.0, 0.3 + 0.2 + 0.03, min_range, 0.0, 2.95)
        logic.on_estimate(0.0, 0.0, True)
        totals[min_range] = logic.step(0.0).total
    assert totals[0.28] > 0.0 >= totals[0.6]


def test_a_burst_of_commands_stays_bounded_and_still_bounds_the_travel() -> None:
    # 500 commands within 0.5 ms (a backlog delivered at once) with a 20 ms delay: the list
    # the fall-back walks stays short and the travel bound stays an upper bound
    from zcbf_assist.core.range_bound import MAX_PENDING
    bound = ChairMotionBound(ChairResponse(delay=0.02))
    bound.advance(0.0)
    velocities = [0.5 + 0.5 * math.sin(k) for k in range(500)]
    for k, v in enumerate(velocities):
        bound.advance(k * 1e-6)
        bound.record(k * 1e-6, v)
    assert len(bound._commands) <= MAX_PENDING
    bound.advance(0.1)
    exact = 0.1 - 0.02 - 499e-6                   # the last command acts from 20.5 ms on
    assert bound.displacement(0.0, 0.1) >= velocities[-1] * exact - 1e-9


def test_recent_max_is_the_largest_value_of_the_window() -> None:
    from zcbf_assist.core.recent import RecentMax, recent_max
    keeper = RecentMax(2.0)
    assert math.isnan(keeper.value(0.0))
    for t, value in [(0.0, 0.3), (0.5, 0.1), (1.0, 0.2), (2.1, 0.0)]:
        keeper.add(t, value)
    assert keeper.value(2.1) == 0.2          # 0.3 (t = 0) left the window at t = 2
    assert keeper.value(3.1) == 0.0          # only the newest is left
    assert keeper.value(10.0) == 0.0         # the newest value is always kept
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    assert recent_max(t, np.array([1.0, 0.0, 0.0, 0.5, 0.0]), 1.5).tolist() == \
        [1.0, 1.0, 0.0, 0.5, 0.5]


def _command(params: AssistParams, estimates: list[tuple[float, float]], now: float,
             distance: float, u_h: float = 60.0) -> float:
    """One step at now with a fresh range and the given (time, z2) estimates before it."""
    logic = AssistLogic(params)
    for t, velocity in estimates:
        logic.on_estimate(t, velocity, True)
    logic.on_joy(now, [0.0, u_h / 100.0], [])
    logic.on_range(now, distance, 0.28, 0.0, 2.95)
    return logic.step(now).total


def test_an_obstacle_that_just_stopped_is_not_docked_at_until_it_has_been_still() -> None:
    # z2 0.3 m/s until t = 1 s, then 0: kappa stays the moving obstacle's 1/4 for
    # docking_still_time (2 s), then docks (0.05); the filter on the range itself
    p = corridor()
    moving = [(k * 0.05, 0.3 if k * 0.05 < 1.0 else 0.0) for k in range(80)]
    controller = p.controller()

    def filtered(weight: float) -> float:
        return float(controller.evaluate_one(0.8, 0.0, 60.0, weight).total)

    assert filtered(0.25) < filtered(0.05) - 1.0          # the two are told apart
    early = [e for e in moving if e[0] <= 2.5]
    assert _command(p, early, 2.5, 0.8) == pytest.approx(filtered(0.25))
    assert _command(p, moving, 3.95, 0.8) == pytest.approx(filtered(0.05))
    # docking_still_time 0: the newest z2 alone
    assert _command(replace(p, docking_still_time=0.0), early, 2.5, 0.8) == \
        pytest.approx(filtered(0.05))


def _resting(params: AssistParams, distance: float, velocity: float, u_h: float = 0.0,
             seconds: float = 3.0) -> list[float]:
    """Return the commands [%] of a chair before a hazard at distance [m], z2 = velocity."""
    logic = AssistLogic(params)
    totals = []
    for k in range(int(seconds * 40) + 1):
        t = k / 40.0
        logic.on_joy(t, [0.0, u_h / 100.0], [])
        logic.on_range(t, distance, 0.28, 0.0, 2.95)
        logic.on_estimate(t, velocity, True)
        totals.append(logic.step(t).total)
    return totals


@pytest.mark.parametrize('distance', [0.36, 0.38, 0.40])
def test_a_still_hazard_outside_the_margin_never_backs_the_chair_off(distance: float) -> None:
    # issue 27: inside the ISCSf standoff (h < kappa/eta1 = 0.10 m at the docking weight) but
    # outside the margin, the filter (4.83) asked for a reverse to restore the standoff; a
    # still hazard cannot reach a chair at rest (dh/dt = 0 >= -alpha(h)), and the range
    # bound's limit carries the guarantee for an estimate that is wrong: the chair rests
    p = corridor()
    assert min(_resting(p, distance, 0.0)) >= 0.0
    assert min(_resting(p, distance, 0.0, u_h=-20.0)) == -20.0    # the rider's own reverse
    # a hazard that closes at 0.3 m/s is backed off from, as before
    assert min(_resting(p, distance, -0.3)) < -5.0
    # the dissertation's design (no range bound) keeps its standoff restore (4.79)
    assert min(_resting(dissertation('assist_node', p), distance, 0.0)) < 0.0


def test_a_hazard_closing_slower_than_still_is_held_at_the_margin_by_the_bound() -> None:
    # the rest trusts a z2 under MOVING_OBSTACLE_SPEED; a hazard creeping at 0.04 m/s that
    # the estimate calls still closes on the resting chair until the range bound's limit
    # (cbar, docs/BOUND.md) backs it off: the chair never enters the margin
    p = corridor()
    logic, chair = AssistLogic(p), WhillSimLogic(WhillSimParams())
    obstacle, worst = 0.50, math.inf
    for k in range(1, 801):
        t = k / 100.0
        obstacle -= 0.04 / 100.0
        chair.step(t, 0.01)
        gap = obstacle - chair.position
        worst = min(worst, gap - p.margin)
        if k % 3 == 0:
            logic.on_range(t, gap, 0.28, 0.0, 2.95)
            logic.on_estimate(t, 0.0, True)
        logic.on_joy(t, [0.0, 0.0], [])
        chair.on_joy(t, [0.0, logic.step(t).total / 100.0])
    assert obstacle < 0.3 + 0.2 and chair.position < -0.1     # it closed; the chair gave way
    assert worst >= 0.0


def test_the_filter_acts_on_the_range_and_the_bound_only_limits_it() -> None:
    # far from the margin the bound's limit does not bind: by default the command is the
    # filter on the range itself; filter_on_lower_bound evaluates it at r_lb = r - delta
    p = corridor()
    controller = p.controller()
    still = [(3.0, 0.0)]
    assert _command(p, still, 3.0, 0.9) == pytest.approx(
        float(controller.evaluate_one(0.9, 0.0, 60.0, 0.05).total))
    on_bound = replace(p, filter_on_lower_bound=True)
    assert _command(on_bound, still, 3.0, 0.9) == pytest.approx(
        float(controller.evaluate_one(0.9 - p.range_error_bound, 0.0, 60.0, 0.05).total))


def _silent_camera_run(silence: float, latency: float) -> float:
    """Return the least true gap beyond the margin [m] of the worst case within the bound.

    An obstacle 2 m ahead closing at cbar (0.4 m/s) throughout; every reading over-reads by
    delta (0.03 m) and arrives `latency` [s] after its capture (30 Hz); the velocity estimate
    says the obstacle is still (wrong, the bound is what keeps the margin); the rider at full
    stick; from 3 s no frame is captured for `silence` [s].
    """
    params = corridor(range_error_bound=0.03)
    logic, chair = AssistLogic(params), WhillSimLogic(WhillSimParams())
    obstacle, dt, frame = 2.0, 0.001, 1.0 / 30.0
    next_frame, next_step, t, worst, pending = 0.0, 0.0, 0.0, math.inf, []
    while t < 6.0:
        obstacle -= 0.4 * dt
        chair.step(t, dt)
        gap = obstacle - chair.position
        worst = min(worst, gap - params.margin)
        if t >= next_frame - 1e-12:
            next_frame += frame
            if not 3.0 <= t < 3.0 + silence:
                pending.append((t + latency, t, gap + 0.03))
        while pending and pending[0][0] <= t + 1e-12:
            _, capture, reading = pending.pop(0)
            logic.on_range(t, reading, 0.28, t - capture, 2.95)
            logic.on_estimate(t, 0.0, True, t - capture)
            chair.on_joy(t, [0.0, logic.step(t).total / 100.0])
        if t >= next_step - 1e-12:
            logic.on_joy(t, [0.0, 1.0], [])
            if logic.due(t):
                chair.on_joy(t, [0.0, logic.step(t).total / 100.0])
            next_step += 0.01
        t += dt
    return worst


def test_the_dead_camera_rule_is_timed_from_the_last_delivery() -> None:
    # issue 22 (finding 9): no frame for 0.96 s (deliveries 1.0 s apart) with 60 ms latency:
    # the newest capture was 1.06 s old before the next arrived; timed from the capture the
    # rule stopped the chair's retreat for the last 60 ms and it ended 6.8 mm inside the
    # margin. Timed from the delivery the fall-back goes on and the margin holds
    assert _silent_camera_run(0.96, 0.06) >= -1e-9
    assert _silent_camera_run(0.5, 0.06) >= -1e-9
    # a camera silent longer than BOUND_MAX_AGE_S is outside the claim: the chair stops, it
    # is not backed off blind (test_a_dead_camera_stops_the_chair_and_never_backs_it_blind)
