# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Node logic: assist timeouts, ramp, saturation, bad input; observer re-initialisation."""

from dataclasses import replace
import math

from profiles import corridor
import pytest

from zcbf_assist.core.assist_command import Level
from zcbf_assist.core.assist_params import WATCHDOG_HOLD, AssistParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.observer_logic import ObserverLogic, ObserverParams
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.core.whill_sim import WhillSimLogic, WhillSimParams
from zcbf_assist.params import build, dissertation

RATE = 100.0
DECEL_PCT = 1.33 * 80.0     # %/s
#: The dissertation's design (config/dissertation.yaml): the tests of its rules use it.
DISSERTATION = dissertation('assist_node', corridor())


def _ready(logic: AssistLogic, now: float, u_h: float, distance: float = 2.5,
           velocity: float = 0.0) -> None:
    logic.on_joy(now, [0.0, u_h / 100.0], [])
    logic.on_range(now, distance)
    logic.on_estimate(now, velocity, True)


def test_clear_path_passes_the_joystick_through() -> None:
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 40.0, distance=math.inf)
    cmd = logic.step(0.01)
    assert cmd.total == 40.0 and not cmd.failsafe and cmd.level == Level.OK


def test_joystick_silence_gives_u_h_zero_after_joy_timeout() -> None:
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 40.0)
    logic.on_range(0.4, 2.5)
    logic.on_estimate(0.4, 0.0, True)
    assert logic.step(0.45).u_h == 40.0
    logic.on_range(0.55, 2.5)
    logic.on_estimate(0.55, 0.0, True)
    cmd = logic.step(0.51 + 0.05)
    assert cmd.u_h == 0.0 and 'joystick silent' in cmd.reason


@pytest.mark.parametrize('event,reason', [
    ('silent', 'range silent'), ('nan', 'NaN'),
    ('not_converged', 'not yet converged'), ('estimate_silent', 'estimate silent'),
])
def test_failsafe_ramps_forward_command_down_at_the_deceleration(event: str,
                                                                  reason: str) -> None:
    logic = AssistLogic(DISSERTATION)
    now = 0.0
    _ready(logic, now, 60.0)
    assert logic.step(now).total == 60.0
    totals = []
    for k in range(1, 200):
        now = k / RATE
        logic.on_joy(now, [0.0, 0.6], [])
        if event == 'silent':
            pass
        elif event == 'nan':
            logic.on_range(now, math.nan)
            logic.on_estimate(now, 0.0, True)
        elif event == 'not_converged':
            logic.on_range(now, 2.5)
            logic.on_estimate(now, 0.0, False)
        elif event == 'estimate_silent':
            logic.on_range(now, 2.5)
        cmd = logic.step(now)
        totals.append(cmd.total)
        if cmd.failsafe:
            assert reason in cmd.reason and cmd.level == Level.ERROR
    assert totals[-1] == 0.0
    steps = [a - b for a, b in zip([60.0] + totals[:-1], totals)]
    assert max(steps) <= DECEL_PCT / RATE + 1e-9        # never faster than 1.33 m/s^2
    assert any(s > 0 for s in steps)
    stop_time = totals.index(0.0) / RATE
    timeout = 0.2 if event in ('silent', 'estimate_silent') else 0.0
    assert stop_time == pytest.approx(timeout + 60.0 / DECEL_PCT, abs=0.03)


@pytest.mark.parametrize('min_range, camera_min_depth, retreats', [
    (0.28, 0.28, True), (0.5, 0.28, True), (5.0, 0.28, True), (0.9, 0.5, False)])
def test_too_close_to_measure_uses_min_range_as_the_range(min_range, camera_min_depth,
                                                          retreats) -> None:
    # -Inf: the obstacle is at most min(Range.min_range, camera_min_depth) away. Below the 0.3
    # m margin that is inside the margin: full retreat at once; above it the ramp, filtered on
    # that bound, applies. A Range message's own min_range never widens the bound (finding 8
    # of issue 10: min_range 0.9 or 5.0 gave a slow ramp).
    logic = AssistLogic(replace(DISSERTATION, camera_min_depth=camera_min_depth))
    _ready(logic, 0.0, 60.0)
    assert logic.step(0.0).total == 60.0
    logic.on_range(0.01, -math.inf, min_range)
    logic.on_estimate(0.01, 0.0, False)
    cmd = logic.step(0.01)
    assert cmd.failsafe and 'closer than min_range' in cmd.reason
    if retreats:
        assert cmd.total == -100.0 and cmd.intervening
    else:
        ramp = 60.0 - DECEL_PCT / RATE
        bound = min(min_range, camera_min_depth)
        filtered = logic.controller.evaluate_one(bound, 0.0, ramp)
        assert cmd.total == pytest.approx(min(ramp, float(filtered.total)))


def test_settling_observer_may_back_off_but_never_adds_forward() -> None:
    # an obstacle 0.6 m ahead closing at 0.8 m/s while the observer settles (4.69): the
    # fail-safe ramp alone would only stop the chair; the filter on the rough estimate backs
    logic = AssistLogic(DISSERTATION)
    _ready(logic, 0.0, 40.0, distance=2.5)
    logic.step(0.0)
    totals = []
    for k in range(1, 30):
        now = k / RATE
        logic.on_joy(now, [0.0, 0.4], [])
        logic.on_range(now, 0.6 - 0.8 * now)
        logic.on_estimate(now, -0.8, False)
        cmd = logic.step(now)
        assert cmd.failsafe and 'not yet converged' in cmd.reason
        totals.append(cmd.total)
    assert min(totals) < 0.0                       # it backs off
    ramp = [40.0 - DECEL_PCT * (k + 1) / RATE for k in range(len(totals))]
    assert all(t <= max(r, 0.0) + 1e-9 for t, r in zip(totals, ramp))


def test_negative_range_is_rejected_as_nan() -> None:
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 40.0, distance=-1e200)
    cmd = logic.step(0.0)
    assert cmd.failsafe and 'NaN' in cmd.reason and 'negative' in cmd.reason


def test_range_is_predicted_from_its_capture_time() -> None:
    # the same 1.0 m reading, captured 0.1 s before now while the chair drives at 40 %
    # (0.5 m/s) toward a still obstacle, is treated as 0.95 m: the filter acts harder
    fresh, late = AssistLogic(DISSERTATION), AssistLogic(DISSERTATION)
    for logic, stamp in ((fresh, 1.0), (late, 0.9)):
        logic.on_joy(1.0, [0.0, 0.4], [])
        logic.on_estimate(1.0, 0.0, True)
        logic.step(0.99)
        logic._last_total = 40.0
        logic.on_range(1.0, 1.0, 0.28, 1.0 - stamp)    # capture age [s]
    a, b = fresh.step(1.0), late.step(1.0)
    expected = fresh.controller.evaluate_one(1.0 - 0.5 * 0.1, 0.0, 40.0)
    assert b.total == pytest.approx(float(expected.total)) and b.total < a.total


def test_reversing_stays_allowed_in_failsafe() -> None:
    logic = AssistLogic(corridor())
    logic.on_joy(0.0, [0.0, -0.3], [])
    logic.on_range(0.0, math.nan)
    cmd = logic.step(0.0)
    assert cmd.failsafe and cmd.total == -30.0


def test_total_is_saturated_to_the_input_limit() -> None:
    logic = AssistLogic(DISSERTATION)
    _ready(logic, 0.0, 100.0, distance=0.32, velocity=-1.5)
    cmd = logic.step(0.0)
    assert cmd.total == -100.0 and cmd.intervening


def test_nan_and_short_joy_are_rejected_with_a_reason() -> None:
    logic = AssistLogic(corridor())
    assert 'axes' in logic.on_joy(0.0, [0.5], [])
    assert 'not finite' in logic.on_joy(0.0, [0.0, math.nan], [])
    assert 'not finite' in logic.on_twist(0.0, math.inf, 0.0)
    logic.on_range(0.0, math.inf)
    cmd = logic.step(0.0)
    assert cmd.u_h == 0.0 and cmd.level == Level.WARN and 'rejected' in cmd.reason


def test_enable_button_and_scale() -> None:
    logic = AssistLogic(corridor(require_enable_button=True, enable_button=0,
                                     scale_linear=0.5))
    logic.on_range(0.0, math.inf)
    logic.on_joy(0.0, [0.0, 1.0], [0])
    assert logic.step(0.0).total == 0.0
    logic.on_joy(0.01, [0.0, 1.0], [1])
    assert logic.step(0.01).total == 50.0


def test_bypass_publisher_is_an_error() -> None:
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 10.0, distance=math.inf)
    logic.bypass_publishers = 1
    cmd = logic.step(0.0)
    assert cmd.level == Level.ERROR and 'bypass' in cmd.reason


def test_twist_input_through_the_model() -> None:
    # REP 103: angular.z in rad/s; the turn is the Joy's axis, omega / turn_rate_full_scale
    # (issue 23 finding 5: 0.3 rad/s was taken as 0.3 of a full turn, 0.24 rad/s)
    logic = AssistLogic(corridor())
    logic.on_twist(0.0, 0.25, 0.3)
    logic.on_range(0.0, math.inf)
    cmd = logic.step(0.0)
    assert cmd.total == pytest.approx(20.0)
    assert cmd.turn == pytest.approx(0.3 / logic.params.turn_rate_full_scale)


def test_the_simulated_whill_takes_cmd_vel_in_rad_per_s() -> None:
    from zcbf_assist.core.unicycle import WHILL_TURN_RATE_LIMIT
    from zcbf_assist.core.whill_sim import WhillSimLogic, WhillSimParams

    chair = WhillSimLogic(WhillSimParams())
    assert chair.on_cmd_vel(0.0, 0.5, 0.4)
    assert chair.turn == pytest.approx(0.4 / WHILL_TURN_RATE_LIMIT)
    assert chair.on_joy(0.1, [0.5, 0.4])
    assert chair.turn == pytest.approx(0.5)                # the Joy's axis as it is


def test_recorded_twist_commands_are_in_rad_per_s(tmp_path) -> None:
    from rosbags.highlevel import AnyReader

    from zcbf_assist.bag.format import TYPESTORE, BagRecorder, BagWriter
    from zcbf_assist.core.depth import DepthParams

    logic = AssistLogic(corridor())
    logic.on_joy(0.0, [0.5, 0.2], [])
    logic.on_range(0.0, math.inf)
    cmd = logic.step(0.0)
    with BagWriter(tmp_path / 'bag', compress=False) as writer:
        BagRecorder(writer, DepthParams(), logic.params.turn_rate_full_scale).command(0.0, cmd)
    with AnyReader([tmp_path / 'bag'], default_typestore=TYPESTORE) as reader:
        twists = [reader.deserialize(raw, c.msgtype) for c, _t, raw in reader.messages()
                  if c.topic == '/whill/controller/cmd_vel']
    assert twists[0].angular.z == pytest.approx(0.5 * logic.params.turn_rate_full_scale)
    assert twists[0].linear.x == pytest.approx(0.2 * 100.0 / 80.0)


@pytest.mark.parametrize('name,value', [('eta1', 0.0), ('gamma', -1.0), ('input_limit', 150.0),
                                        ('scale_linear.x', 2.0), ('output', 'both!'),
                                        ('axis_linear.x', -1), ('joy_timeout', 0.0),
                                        ('thread_priority', 100), ('thread_priority', -1)])
def test_assist_parameters_rejected_with_their_ros_name(name: str, value) -> None:
    with pytest.raises(ParameterError) as error:
        build(AssistParams, {name: value})
    assert error.value.name == name


def test_unknown_and_mistyped_parameters() -> None:
    with pytest.raises(ParameterError, match='unknown parameter'):
        build(AssistParams, {'eta_1': 0.5})
    with pytest.raises(ParameterError, match='number'):
        build(AssistParams, {'eta1': 'fast'})


def test_each_command_names_the_frame_of_the_range_it_used() -> None:
    from zcbf_assist.core.assist_command import STATE_INDEX

    logic = AssistLogic(corridor())
    logic.on_joy(0.0, [0.0, 0.4], [])
    assert math.isnan(logic.step(0.0).range_stamp)          # no range yet
    logic.on_range(0.01, 2.0, 0.28, 0.004, 3.0, stamp=1797332641.125361)
    cmd = logic.step(0.011)
    assert cmd.range_stamp == 1797332641.125361
    assert cmd.vector()[STATE_INDEX['range_stamp']] == 1797332641.125361
    logic.on_joy(0.02, [0.0, 0.4], [])                     # a joystick step keeps it
    assert logic.step(0.02).range_stamp == 1797332641.125361


# -------------------------------------------------------------------------------- observer
def _observer(**kwargs) -> ObserverLogic:
    logic = ObserverLogic(ObserverParams(**kwargs))
    return logic


def test_observer_reinitialises_when_the_obstacle_appears() -> None:
    logic = _observer()
    assert logic.on_range(0.0, math.inf).reason == 'nothing in view'
    estimate = logic.on_range(0.1, 2.0)
    assert estimate.position == 2.0 and estimate.velocity == 0.0 and not estimate.converged
    assert 'appeared' in estimate.reason
    for k in range(2, 200):
        estimate = logic.on_range(0.1 + k / 90.0, 2.0)
    assert estimate.converged                   # after settle_time = 1.5 s


def test_observer_reinitialises_on_a_jump_and_after_a_gap() -> None:
    logic = _observer(epsilon=0.05, settle_time=0.1)
    for k in range(90):
        logic.on_range(k / 90.0, 2.0)
    jumped = logic.on_range(1.0 + 1 / 90.0, 1.0)
    assert 'jumped' in jumped.reason and jumped.position == 1.0 and jumped.velocity == 0.0
    back = logic.on_range(3.0, 1.0)
    assert 'gap' in back.reason
    assert logic.reinitialisations == 3


def test_observer_rejects_duplicate_and_backward_stamps() -> None:
    logic = _observer()
    assert logic.on_range(1.0, 2.0) is not None
    assert logic.on_range(1.0, 2.0) is None
    assert logic.on_range(0.5, 2.0) is None
    assert logic.rejected_stamps == 2


def test_observer_uses_odometry_for_the_obstacle_position() -> None:
    """A still obstacle seen from a moving chair has zero estimated velocity."""
    logic = _observer(initial_state=(3.0, 0.0))
    for k in range(900):
        t = k / 90.0
        chair = 0.2 * t
        logic.on_odom(t, chair, 0.2)
        estimate = logic.on_range(t, 3.0 - chair)
    assert estimate.converged and abs(estimate.velocity) < 1e-6
    assert estimate.position == pytest.approx(3.0, abs=1e-6)


def test_observer_falls_back_to_the_commanded_velocity() -> None:
    logic = _observer(initial_state=(3.0, 0.0))
    logic.on_command(0.0, 0.2)
    for k in range(1, 900):
        t = k / 90.0
        estimate = logic.on_range(t, 3.0 - 0.2 * t)
    assert abs(estimate.velocity) < 1e-3


def test_whill_sim_joy_scaling_and_hold() -> None:
    chair = WhillSimLogic()
    assert chair.on_joy(0.0, [0.1, 0.5])
    chair.step(1.0, 1.0)
    assert chair.position == pytest.approx(50.0 / 80.0)
    chair.step(2.0, 1.0)                        # holds the last command (no timeout)
    assert chair.position == pytest.approx(2 * 50.0 / 80.0)
    assert not chair.on_joy(2.0, [0.0])
    limited = WhillSimLogic(WhillSimParams(acceleration_limit=1.0, command_timeout=0.5))
    limited.on_joy(0.0, [0.0, 1.0])
    limited.step(0.1, 0.1)
    assert limited.velocity == pytest.approx(0.1)
    limited.step(1.0, 0.9)
    assert limited.velocity == pytest.approx(0.0, abs=1e-12)   # timed out, decelerated


@pytest.mark.parametrize('reserve_share, expected', [
    (1.1, 'forward'), (0.5, 'stop'), (-0.1, 'back off')])
def test_the_command_limit_stops_short_of_its_reserve_and_backs_off_only_for_the_bound(
        reserve_share: float, expected: str) -> None:
    # A chair at rest (instant response after actuation_delay d), the joystick full forward, a
    # fresh range: the fall-back of a command v needs cbar d + (v + cbar) tau (tau = the hold,
    # WATCHDOG_HOLD / rate), so at rest (v = 0) it needs n0 = cbar (d + tau). Forward needs
    # the reserve cbar L on top (L = late_reading_allowance): v = (a - cbar (d + L)) / tau -
    # cbar for available a = r - delta - margin. Between n0 and n0 + cbar L the chair stops
    # where it is (it used to creep on to a = n0 and back off at the next late reading);
    # below n0 the bound itself needs a retreat: v = (a - cbar d) / tau - cbar, as before.
    # eta1 10 1/s: the filter alone would allow more, so the limit is what binds.
    params = replace(corridor(), eta1=10.0, late_reading_allowance=0.1)
    tau = WATCHDOG_HOLD / params.rate
    cbar, d = params.closing_speed_bound, params.actuation_delay
    at_rest = cbar * (d + tau)
    available = at_rest + reserve_share * cbar * params.late_reading_allowance
    logic = AssistLogic(params)
    _ready(logic, 10.0, 100.0, distance=available + params.range_error_bound + params.margin)
    logic.step(10.0)
    limit = logic.command_limit_pct * WHILL_GAIN_MPS_PER_PCT      # m/s (eq. 4.76)
    if expected == 'forward':
        v = (available - cbar * (d + params.late_reading_allowance)) / tau - cbar
        assert v > 0.1 and limit == pytest.approx(v, abs=2e-3)
    elif expected == 'stop':
        assert limit == 0.0
    else:
        v = (available - cbar * d) / tau - cbar
        assert v < -0.1 and limit == pytest.approx(v, abs=2e-3)
