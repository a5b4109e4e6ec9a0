# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Issue 10's findings, each reproduced first.

Every path by which a glitch drove the chair forward into an obstacle: depth, clocks, stamps,
inputs, odometry, parameters and frame size.
"""

import math

from profiles import corridor
import pytest

from zcbf_assist.core import (
    AssistLogic,
    AssistParams,
    DepthParams,
    DepthProcessor,
    ObserverLogic,
    ObserverParams,
)
from zcbf_assist.core.assist_command import Level
from zcbf_assist.core.depth import DepthFormatError, Intrinsics, RawDepth, decode_depth_raw
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.params import build
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i
from zcbf_assist.sim.graph import GraphLogic, GraphOutputs
from zcbf_assist.sim.harness import FINDING_CASES, run_finding_case

FRAME_S = 1.0 / 30.0


def _processor(camera: SimulatedD435i, params: DepthParams | None = None) -> DepthProcessor:
    processor = DepthProcessor(params or DepthParams())
    fx, fy, cx, cy = camera.params.intrinsics
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, camera.params.width,
                                        camera.params.height))
    return processor


def _ready(logic: AssistLogic, now: float, u_h: float, distance: float = 2.5) -> None:
    logic.on_joy(now, [0.0, u_h / 100.0], [])
    logic.on_range(now, distance)
    logic.on_estimate(now, 0.0, True)


# ------------------------------------------------- 1: a close obstacle reads as "nothing"
@pytest.fixture(scope='module')
def camera() -> SimulatedD435i:
    return SimulatedD435i(SimCameraParams(width=424, height=240, seed=3))


def test_person_walking_under_the_minimum_depth_never_reads_clear(camera) -> None:
    # two 0.12 m legs 0.15 m apart, trunk above 0.9 m, a wall 4 m behind: below 0.28 m the
    # legs are no data while the wall between them is valid
    processor = _processor(camera)
    approach = [0.5, 0.4, 0.33, 0.30]
    readings = [processor.process_raw(RawDepth(camera.render_person(r), 0.001), k * FRAME_S)
                for k, r in enumerate(approach)]
    assert [r.value for r in readings] == pytest.approx(approach, abs=0.01)
    standing = []
    for k in range(len(approach), len(approach) + 150):          # 5 s at 0.27 .. 0.22 m
        r = max(0.22, 0.27 - 0.02 * (k - len(approach)))
        standing.append(processor.process_raw(RawDepth(camera.render_person(r), 0.001),
                                              k * FRAME_S))
    assert all(r.value == -math.inf for r in standing), {r.reason for r in standing}
    # the person leaves: clear again within close_hold_time (and one frame)
    start = len(approach) + 150
    left = [processor.process_raw(RawDepth(camera.render(math.inf), 0.001),
                                  (start + k) * FRAME_S) for k in range(60)]
    first_clear = next(k for k, r in enumerate(left) if r.value == math.inf)
    assert first_clear * FRAME_S <= DepthParams().close_hold_time + 2 * FRAME_S
    assert all(r.value == math.inf for r in left[first_clear:])


def test_a_range_jump_after_a_close_reading_is_too_close_whatever_the_support(camera) -> None:
    processor = _processor(camera)
    processor.process_raw(RawDepth(camera.render(0.45), 0.001), 0.0)
    # the board is gone from one frame to the next: physics cannot move it 2.5 m in 33 ms
    jumped = processor.process_raw(RawDepth(camera.render(3.0 - 0.1), 0.001), FRAME_S)
    assert jumped.value == -math.inf and 'too close to measure' in jumped.reason
    assert jumped.support >= DepthParams().min_points


def test_a_range_growing_as_fast_as_a_reversing_chair_is_measured(camera) -> None:
    processor = _processor(camera)
    values = [processor.process_raw(RawDepth(camera.render(0.40 + 1.25 * k * FRAME_S), 0.001),
                                    k * FRAME_S).value for k in range(20)]
    assert all(math.isfinite(v) for v in values)


def test_starting_next_to_a_person_under_the_minimum_depth_is_not_clear(camera) -> None:
    reading = _processor(camera).process_raw(RawDepth(camera.render_person(0.22), 0.001), 0.0)
    assert math.isnan(reading.value), reading        # tells nothing: the assist stops


# ------------------------------------------------------------ 2: the clock steps back
def test_assist_inputs_received_in_the_future_of_the_clock_are_stale() -> None:
    # under use_sim_time the assist's clock is ROS time: a /clock that goes back by 5 s must
    # not make the last estimate "fresh" for 5.2 s
    logic = AssistLogic(corridor())
    for k in range(100):
        _ready(logic, 10.0 + k * 0.01, 100.0, distance=1.5)
        logic.step(10.0 + k * 0.01)
    cmd = logic.step(5.0)
    assert cmd.failsafe and cmd.level == Level.ERROR and 'clock jumped' in cmd.reason
    totals = [logic.step(5.0 + k * 0.01).total for k in range(1, 150)]
    assert totals[-1] == 0.0 and max(totals) < 100.0


def test_observer_resynchronises_after_the_clock_steps_back() -> None:
    logic = ObserverLogic()
    for k in range(200):
        t = 10.0 + k / 30.0
        assert logic.on_range(t, 2.0, t) is not None
    # the clock (and the camera's stamps with it) step back by 5 s
    back = 10.0 + 200 / 30.0 - 5.0
    first = logic.on_range(back, 2.0, back)
    assert first is not None and 'jumped' in first.reason and first.converged
    estimates = [logic.on_range(back + k / 30.0, 2.0, back + k / 30.0) for k in range(1, 60)]
    assert all(e is not None for e in estimates)
    settled = [e for e in estimates if e.stamp - back >= ObserverParams().settle_time]
    assert settled and all(e.converged for e in settled)


# ------------------------------------------------------ 3: one Range stamped in the future
def test_one_range_stamped_in_the_future_does_not_block_the_correct_ones() -> None:
    logic = ObserverLogic()
    for k in range(30):
        logic.on_range(k / 30.0, 2.0, k / 30.0)
    assert logic.on_range(1000.0, 2.0, 1.0) is None and 'future' in logic.rejection
    after = [logic.on_range(1.0 + k / 30.0, 2.0, 1.0 + k / 30.0) for k in range(1, 10)]
    assert all(e is not None for e in after)


def test_assist_takes_a_future_stamped_range_as_no_information() -> None:
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 60.0, distance=math.inf)
    logic.on_range(0.01, math.inf, 0.28, capture_age=-1000.0)
    cmd = logic.step(0.01)
    assert cmd.failsafe and 'future' in cmd.reason and cmd.total < 60.0


# ----------------------------------------------------------- 4: human input sources
def test_cmd_vel_in_cannot_drive_without_the_enable_button() -> None:
    logic = AssistLogic(corridor(require_enable_button=True, enable_button=0))
    _ready(logic, 0.0, 0.0, distance=math.inf)
    logic.on_joy(0.0, [0.0, 0.0], [0])
    for k in range(60):                     # the joystick goes silent, cmd_vel_in 1.25 m/s
        logic.on_twist(k * 0.01, 1.25, 0.0)
        logic.on_range(k * 0.01, math.inf)
        cmd = logic.step(k * 0.01)
    assert cmd.total == 0.0


def test_the_joystick_at_rest_has_priority_over_cmd_vel_in() -> None:
    logic = AssistLogic(corridor())
    totals = []
    for k in range(200):                    # both at 50 Hz, interleaved, nothing in view
        now = k * 0.01
        if k % 2 == 0:
            logic.on_joy(now, [0.0, 0.0], [])
        else:
            logic.on_twist(now, 0.9, 0.0)
        logic.on_range(now, math.inf)
        totals.append(logic.step(now).total)
    assert max(totals) == 0.0
    logic.on_twist(2.55, 0.9, 0.0)          # the joystick falls silent: cmd_vel_in drives
    logic.on_range(2.6, math.inf)
    cmd = logic.step(2.6)
    assert cmd.total == pytest.approx(72.0) and cmd.source == 'cmd_vel_in'


def test_scales_apply_to_cmd_vel_in() -> None:
    logic = AssistLogic(corridor(scale_linear=0.5, scale_angular=0.25))
    logic.on_twist(0.0, 1.0, 0.4)              # 0.4 rad/s: half of turn_rate_full_scale
    logic.on_range(0.0, math.inf)
    cmd = logic.step(0.0)
    assert cmd.total == pytest.approx(40.0) and cmd.turn == pytest.approx(0.25 * 0.5)


# ------------------------------------------------------------------- 5: odometry health
def test_odometry_jump_is_re_anchored_not_taken_as_obstacle_motion() -> None:
    logic = ObserverLogic()
    velocities = []
    for k in range(300):                    # chair and obstacle still; odometry jumps 0.4 m
        t = k / 50.0
        logic.on_odom(t, 0.4 if t >= 3.0 else 0.0, 0.0)
        if k % 2 == 0:
            estimate = logic.on_range(t, 2.0, t)
            if t >= 3.0:
                velocities.append(estimate.velocity)
    assert max(abs(v) for v in velocities) < 0.01
    assert logic.odom_jumps == 1


def test_silent_odometry_is_diagnosed_and_dead_reckoned_from_the_command() -> None:
    logic = ObserverLogic()
    velocities = []
    for k in range(250):                    # chair at 0.5 m/s toward a still obstacle at 4 m
        t = k / 50.0
        x = 0.5 * t
        logic.on_command(t, 0.5)
        if t < 1.0:
            logic.on_odom(t, x, 0.5)
        if k % 2 == 0:
            estimate = logic.on_range(t, 4.0 - x, t)
            if t > 3.0:
                velocities.append(estimate.velocity)
                assert 'odometry silent' in estimate.reason
    assert max(abs(v) for v in velocities) < 0.02


def test_non_finite_odometry_is_rejected_with_a_reason() -> None:
    logic = ObserverLogic()
    assert 'not finite' in logic.on_odom(0.0, math.nan, 0.0)
    assert logic.odom_rejected == 1


# ------------------------------------------- 6: settings that would switch safety off
@pytest.mark.parametrize('cls,name,value', [
    (AssistParams, 'sensor_timeout', 10.0), (AssistParams, 'failsafe_deceleration', 0.05),
    (AssistParams, 'margin', 0.0), (AssistParams, 'joy_timeout', 10.0),
    (ObserverParams, 'settle_time', 0.0), (ObserverParams, 'gap_timeout', 100.0),
    (ObserverParams, 'jump_threshold', 100.0), (ObserverParams, 'settle_time', 0.5),
    (DepthParams, 'percentile', 90.0), (DepthParams, 'close_hold_time', 0.0),
])
def test_settings_that_weaken_safety_are_refused_naming_the_key(cls, name, value) -> None:
    with pytest.raises(ParameterError) as error:
        build(cls, {name: value})
    assert error.value.name == name


# ----------------------------------------------- 7: a run-time set keeps the state
def test_observer_parameter_set_keeps_the_estimate() -> None:
    logic = ObserverLogic()
    for k in range(90):
        estimate = logic.on_range(k / 30.0, 2.0, k / 30.0)
    assert estimate.converged
    logic.set_params(ObserverParams(initial_state=(2.0, 0.109), jump_threshold=0.6))
    after = logic.on_range(3.0, 2.0, 3.0)
    assert after.converged and abs(after.velocity) < 1e-3 and after.position == \
        pytest.approx(2.0, abs=1e-3)


def test_depth_parameter_set_keeps_the_close_hold(camera) -> None:
    processor = _processor(camera)
    processor.process_raw(RawDepth(camera.render_person(0.3), 0.001), 0.0)
    processor.set_params(DepthParams(percentile=4.0))
    reading = processor.process_raw(RawDepth(camera.render_person(0.24), 0.001), FRAME_S)
    assert reading.value == -math.inf


def test_a_longer_timeout_never_revives_an_expired_input() -> None:
    # found by the stateful adversary: the range went silent for 0.3 s (fail-safe), then a
    # set of sensor_timeout 0.5 s made the 0.3 s old range "fresh" again; an input still
    # fresh at the set lives as long as the new timeout says
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 60.0)
    logic.step(0.3)
    logic.set_params(corridor(sensor_timeout=0.5, joy_timeout=1.0))
    cmd = logic.step(0.31)
    assert cmd.failsafe and 'range silent' in cmd.reason and 'joystick silent' not in cmd.reason
    assert logic.step(0.9).u_h == 60.0             # 0.9 s old: fresh under the new 1.0 s
    assert logic.step(1.01).u_h == 0.0


def test_assist_parameter_set_keeps_the_inputs() -> None:
    logic = AssistLogic(corridor())
    _ready(logic, 0.0, 60.0, distance=math.inf)
    logic.set_params(corridor(eta1=0.6))
    assert logic.step(0.01).total == 60.0


# --------------------------------------------------------- 9: frames beyond the budget
def test_a_frame_beyond_the_pixel_budget_is_rejected_before_decoding() -> None:
    data = bytes(4000 * 3000 * 2)
    with pytest.raises(DepthFormatError, match='max_pixels'):
        decode_depth_raw('16UC1', 4000, 3000, 8000, 0, data, DepthParams().max_pixels)
    rejected: list[str] = []
    graph = GraphLogic(DepthParams(), ObserverParams(), corridor(),
                       GraphOutputs(on_rejected_image=lambda t, why: rejected.append(why)))
    assert graph.depth_image(0.0, '16UC1', 4000, 3000, 8000, 0, data) is None
    assert rejected and 'max_pixels' in rejected[0]
    assert decode_depth_raw('16UC1', 1280, 720, 2560, 0, bytes(1280 * 720 * 2),
                            DepthParams().max_pixels).values.shape == (720, 1280)


def test_public_api_is_exported_from_the_core() -> None:
    import zcbf_assist.core as core
    for name in ('AssistLogic', 'AssistParams', 'ObserverLogic', 'ObserverParams',
                 'DepthProcessor', 'DepthParams'):
            assert name in core.__all__ and hasattr(core, name)


# --------------------------------------- findings 1, 2 and 5 in closed loop (faults --offline)
@pytest.mark.parametrize('name', FINDING_CASES)
def test_closed_loop_cases_of_the_findings_keep_the_margin(name: str) -> None:
    # joystick +100 % against a still obstacle that approaches at 0.35 m/s from 4 s (the
    # assist reverses at up to 0.4 m/s), or a person who steps up to 0.25 m: the chair never
    # gets closer, and never backs off faster than max_assist_reverse
    # the corridor mode, where the findings were made (the default scan mode: below)
    harness = run_finding_case(name, corridor())
    reverse = corridor().max_assist_reverse / 0.0125
    assert min(total for _, _, _, total in harness.log) >= -reverse - 1e-9
    if name.startswith('person'):
        # under the margin from the step on: the fail-safe ramp from the last command
        # (1.33 m/s^2) is all the chair still moves, and nothing forward after it
        assert harness.min_gap >= 0.25 - 0.01, harness.min_gap
        # it backs off at the reverse limit (issue 13: not at -100 %, 1.25 m/s, blind)
        assert min(total for t, _, _, total in harness.log if t > 6.0) == \
            pytest.approx(-reverse)
    else:
        assert harness.min_gap > corridor().margin, harness.min_gap
    if name.startswith('clock'):
        assert harness.assist.clock_jumps >= 1 and harness.observer.clock_jumps >= 1


@pytest.mark.parametrize('name', [n for n in FINDING_CASES if not n.startswith('person')])
def test_the_default_scan_mode_keeps_the_body_off_in_the_findings_cases(name: str) -> None:
    # the harness feeds hazard_scan and odometry as assist_node takes them (the footprint,
    # the defaults): the body's front (0.2925 m ahead of the camera) plus its clearance
    # stays off the obstacle closing in at 0.35 m/s through the clock step, the odometry
    # jump and the dead camera, and without odometry the chair does not move
    from zcbf_assist.core.assist_params import AssistParams

    harness = run_finding_case(name)
    keep_out = AssistParams().keep_out_ahead
    reverse = AssistParams().max_assist_reverse / 0.0125
    assert min(total for _, _, _, total in harness.log) >= -reverse - 1e-9
    if name.startswith('odometry silent'):
        assert max(total for _, _, _, total in harness.log) == 0.0
    else:
        assert harness.min_gap > keep_out, (harness.min_gap, keep_out)


def test_the_default_scan_mode_never_closes_in_on_a_person_stepping_up() -> None:
    # a person at 0.25 m (inside the body outline, under the D435i minimum depth) is seen
    # between the legs as clear floor: the close hold reads those bins -Inf (core/scan.py),
    # where before the resting chair crept 11 mm on until the floor seen free ended
    harness = run_finding_case('person steps up to 0.25 m at 6 s')
    assert harness.min_gap >= 0.25 - 1e-3, harness.min_gap


def test_a_stop_only_assist_stops_for_a_person_stepping_up_and_never_reverses() -> None:
    harness = run_finding_case('person steps up to 0.25 m at 6 s',
                               corridor(allow_assist_reverse=False))
    after = [total for t, _, _, total in harness.log if t > 6.0]
    assert min(total for _, _, _, total in harness.log) >= 0.0
    assert max(after[10:]) <= 0.0 + 1e-9          # stopped within 10 steps of the step-up
    assert harness.min_gap >= 0.25 - 0.05
