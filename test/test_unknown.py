# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Issue 22: what the camera cannot see is not clear; consistent limits; the guarantee's edges."""


import math

import numpy as np
import pytest

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.free_space import SEEN_FREE_TURN_RAD, SeenFreeMemory
from zcbf_assist.core.observer_logic import ObserverParams
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.sim.camera import Box, SimCameraParams, SimulatedD435i
from zcbf_assist.sim.graph import GraphLogic
from zcbf_assist.sim.harness import Harness, HarnessConfig


@pytest.mark.parametrize('changes, name', [
    ({'dropoff_min_points': 100_000}, 'dropoff_min_points'),
    ({'stride': 8, 'dropoff_min_columns': 60}, 'dropoff_min_columns'),
    ({'object_min_rows': 40, 'row_stride': 8}, 'object_min_rows'),
])
def test_parameter_sets_that_switch_detection_off_are_refused(changes, name) -> None:
    # finding 5: each value within its own bounds, together a kind undetectable (the chair
    # drove at full speed into the hazard)
    with pytest.raises(ParameterError, match=name) as refused:
        DepthParams(**changes)
    assert 'would not be seen' in str(refused.value)


def test_the_shipped_and_coarse_parameter_sets_still_detect() -> None:
    for changes in ({}, {'stride': 8}, {'row_stride': 8}, {'camera_pitch': 0.3},
                    {'object_min_rows': 10, 'row_stride': 3}, {'dropoff_min_columns': 20}):
        DepthParams(**changes)


def test_the_closing_speed_bound_is_checked_against_the_input_limit() -> None:
    # finding 5: input_limit 30 % caps the assist's own reverse at 0.375 m/s, below the
    # default closing_speed_bound 0.4 m/s: an obstacle at 0.39 m/s came to 0.046 m
    with pytest.raises(ParameterError, match='closing_speed_bound') as refused:
        AssistParams(input_limit=30.0)
    assert 'input_limit 30' in str(refused.value) and '0.375' in str(refused.value)
    assert AssistParams(input_limit=30.0, closing_speed_bound=0.375).reverse_limit_pct == 30.0
    with pytest.raises(ParameterError, match='closing_speed_bound'):
        AssistParams(input_limit=20.0, closing_speed_bound=0.35)


@pytest.mark.parametrize('limit, bound, speed', [(30.0, 0.375, 0.37), (20.0, 0.25, 0.24)])
def test_a_low_input_limit_keeps_the_margin_against_an_obstacle_within_its_bound(
        limit, bound, speed) -> None:
    # the rider at full stick, an obstacle 3 m ahead closing at just under the bound from 4 s
    assist = AssistParams(input_limit=limit, closing_speed_bound=bound)
    harness = Harness(lambda t: 3.0 if t < 4.0 else 3.0 - speed * (t - 4.0),
                      lambda _t: 100.0, HarnessConfig(assist=assist))
    harness.run(14.0)
    assert harness.min_gap >= assist.margin, harness.min_gap
    assert all(abs(total) <= limit + 1e-9 for *_, total in harness.log)


# -- the chair, the simulated D435i and the nodes' logic (GraphLogic, as the nodes call it)
def _drive(render, hazard_x: float, u_h: float, seconds: float, pitch: float = 0.0,
           mode: str = 'corridor', **assist) -> dict:
    """Drive at u_h [%] toward a hazard at hazard_x [m]; return min gap and the commands.

    render(camera, gap, t) gives the frame with the hazard gap [m] ahead of the camera (the
    chair's front); the chair follows eq. (4.76) at once; camera 33 Hz, inputs 50 Hz.
    """
    camera = SimulatedD435i(SimCameraParams(width=424, height=240, camera_pitch=pitch,
                                            seed=7))
    fx, fy, cx, cy = camera.params.intrinsics
    graph = GraphLogic(DepthParams(camera_pitch=pitch), ObserverParams(),
                       AssistParams(mode=mode, **assist))
    graph.camera_info([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0], 424, 240)
    x, total, min_gap, commands, reasons = 0.0, 0.0, math.inf, [], set()
    for k in range(int(round(seconds / 0.01))):
        t = k * 0.01
        if k % 2 == 0:
            graph.odom(t, x, total * WHILL_GAIN_MPS_PER_PCT)
            graph.joy(t, [0.0, u_h / 100.0], [])
        if k % 3 == 0:
            frame = render(camera, hazard_x - x, t)
            graph.depth_image(t, '16UC1', 424, 240, 848, 0, frame.tobytes(), t)
        command = graph.watchdog(t)
        if command is not None:
            total = command.total
            commands.append(total)
            reasons.add(command.reason)
        x += total * WHILL_GAIN_MPS_PER_PCT * 0.01
        min_gap = min(min_gap, hazard_x - x)
    return {'min_gap': min_gap, 'x': x, 'commands': commands, 'reasons': reasons}


def _step_up(camera, gap, _t):
    # a 0.12 m kerb up (a pavement): its face, and the raised floor beyond
    return camera.render_boxes([Box(gap, -3.0, 3.0, 0.0, 0.12)], background_range=8.0,
                               dropoff_forward=gap, dropoff_depth=-0.12)


def _dark_dropoff(camera, gap, _t):
    # a 0.5 m drop whose lower level returns no depth (a dark stairwell): nothing beyond
    return camera.render_boxes([], background_range=8.0, dropoff_forward=gap,
                               dropoff_depth=0.5, dropoff_dark=True)


@pytest.mark.parametrize('pitch_deg', [0.0, 17.0])
def test_the_chair_stops_before_a_step_up_that_left_the_view(pitch_deg) -> None:
    # finding 1: the face drops out of the view (at 0.94 m, level camera 0.6 m up); the
    # raised floor's nearest visible part then stays ahead: the chair drove into the face
    margin = AssistParams().margin
    run = _drive(_step_up, 3.0, 60.0, 14.0, math.radians(pitch_deg))
    assert run['min_gap'] >= margin, run['min_gap']
    assert run['x'] > 3.0 - margin - 1.0          # it drove up to the kerb, not a crawl


def test_the_chair_stops_before_a_dark_drop_off() -> None:
    # finding 2: +Inf while the floor's no-data share reached 100 %: over the edge at 1.25 m/s
    margin = AssistParams().margin
    run = _drive(_dark_dropoff, 3.0, 100.0, 10.0, math.radians(17.0))
    assert run['min_gap'] >= margin, run['min_gap']
    assert any('seen-free floor ends' in reason for reason in run['reasons'])


@pytest.mark.parametrize('mode', ['corridor', 'scan'])
def test_a_covered_lens_stops_the_chair_in_both_modes(mode) -> None:
    # finding 3: all-zero depth from 1 s on, a wall 2.5 m ahead: the scan mode cleared its
    # memory on the NaN bearings and hit the wall at 1.25 m/s
    margin = AssistParams().margin

    def covered(camera, gap, t):
        frame = camera.render(gap)
        return frame if t < 1.0 else np.zeros_like(frame)

    run = _drive(covered, 2.5, 100.0, 8.0, mode=mode)
    assert run['min_gap'] >= margin, run['min_gap']
    assert run['commands'][-1] <= 0.0



def test_a_covered_lens_stops_the_whole_body_short_of_the_floor_last_seen_free() -> None:
    # the footprint (the defaults: the WHILL outline, its front 0.2925 m ahead of the
    # camera, 0.05 m clearance): the seen-free rule kept the camera's point margin (0.3 m)
    # short of the floor's end, so the body's clearance zone reached 0.04 m past it, and the
    # first frame after the cover showed the wall inside it (covered-lens: a 0.4 m/s retreat)
    params = AssistParams()
    body_ahead = params.body().front - params.camera_ahead + params.footprint_clearance

    def covered(camera, gap, t):
        frame = camera.render(gap)
        return frame if t < 1.0 else np.zeros_like(frame)

    run = _drive(covered, 2.5, 100.0, 8.0, mode='scan')
    assert body_ahead == pytest.approx(0.3425)
    assert run['min_gap'] >= body_ahead + params.range_error_bound, run['min_gap']
    assert run['commands'][-1] <= 0.0 and min(run['commands']) > -1.0   # stopped, no retreat

def test_the_seen_free_rule_costs_nothing_on_an_open_floor() -> None:
    # the rider's full stick on a floor seen free to 2 m: the defaults' chair (instant response)
    run = _drive(lambda camera, gap, t: camera.render_boxes([]), math.inf, 100.0, 3.0)
    assert min(run['commands'][5:]) == 100.0


def test_a_post_beside_the_chair_is_remembered_through_a_long_wait() -> None:
    # finding 6: after a 12 s wait (hazard_memory_time 10 s) a turn on the spot toward a post
    # beside the chair: the memory expired by time alone (the look-ahead point came to 0.42 m
    # of it here); points now expire only once the camera has also moved 1 m. Since the
    # remembered points' bound has no scan age in it (issue 23 item 3) the camera comes to
    # 0.449 m; expiring by time alone (KEEP_DISTANCE_M = KEEP_RADIUS_M = 0) it comes to 0.422
    from profiles import point

    from zcbf_assist.sim.closed_loop_2d import Loop2DConfig, run_2d
    from zcbf_assist.sim.scenarios2d import load_scenario_2d

    scenario = load_scenario_2d('long-wait-beside-post')
    summary = run_2d(scenario, 'scan', Loop2DConfig(assist=point()))['summary']
    assert summary['violations'] == 0
    assert summary['min_clearance_m'] + scenario.margin >= 0.435, summary


def test_the_seen_free_end_holds_only_for_the_heading_it_was_seen_at() -> None:
    # issue 27: the end is one number along the travel; a frame taken after a turn is judged
    # for its own heading (core/free_space.py)
    straight = SeenFreeMemory()
    straight.add(0.0, 2.5, 1.1, 0.0)
    straight.add(0.0, 1.1, 1.1, 0.0)                 # dark ahead, same heading: floor stays
    assert straight.distance(0.0) == pytest.approx(2.5)
    turned = SeenFreeMemory()
    turned.add(0.0, 2.5, 1.1, 0.0)
    turned.add(0.0, 1.1, 1.1, math.radians(90.0))    # turned toward the dark: none vouched
    assert turned.distance(0.0) == pytest.approx(0.0)
    assert turned.blind
    joined = SeenFreeMemory()
    joined.add(0.0, 2.5, 1.1, 0.0)
    joined.add(0.0, 1.5, 1.1, math.radians(90.0))    # turned: floor seen to 1.5 m only
    assert joined.distance(0.0) == pytest.approx(1.5)
    # docked 0.45 m from a wall (no floor in view), turned away: the floor along the wall
    # from the near edge of the view on is this heading's; the chair may drive off
    docked = SeenFreeMemory()
    docked.add(0.0, 0.0, 0.0, 0.0)                   # start: nothing seen, no forward motion
    docked.add(0.0, 0.45, 1.1, 0.0)                  # the wall hides the floor
    assert docked.distance(0.0) == pytest.approx(0.0)
    docked.add(0.0, 2.9, 1.1, math.radians(90.0))
    assert docked.distance(0.0) == pytest.approx(2.9)
    # a gradual turn on the spot: never more than SEEN_FREE_TURN_RAD stale
    gradual = SeenFreeMemory()
    gradual.add(0.0, 2.5, 1.1, 0.0)
    for degrees in range(1, 91):
        gradual.add(0.0, 1.5, 1.1, math.radians(degrees))
        assert abs(math.remainder(math.radians(degrees) - gradual.heading, math.tau)) <= \
            SEEN_FREE_TURN_RAD + 1e-12
    assert gradual.distance(0.0) == pytest.approx(1.5)
    # driving along a curve: every frame extends the end, the figures are the straight ones'
    curve = SeenFreeMemory()
    for k in range(60):
        curve.add(0.05 * k, 2.5, 1.1, math.radians(1.0 * k))
    assert curve.distance(0.05 * 59) == pytest.approx(2.5)
    # without odometry (heading NaN) the rule is as before: the turn is not followed
    blind_turn = SeenFreeMemory()
    blind_turn.add(0.0, 2.5, 1.1)
    blind_turn.add(0.0, 1.1, 1.1)
    assert blind_turn.distance(0.0) == pytest.approx(2.5)


def test_a_frame_before_the_first_odometry_does_not_switch_the_heading_rule_off() -> None:
    # found when the 2-D loop delivered odometry after the frame of the same instant, as the
    # replay does: the first frame, before any odometry, set the end with heading NaN; no
    # later frame joined it (a wall hides the floor), so the heading stayed NaN and the chair
    # that turned away from the wall could not drive off (3 s held at the wall). The first
    # frame with a heading is now judged for its own heading.
    docked = SeenFreeMemory()
    docked.add(0.0, 0.45, 1.1)                       # before odometry: the wall, no heading
    docked.add(0.0, 0.45, 1.1, 0.0)                  # odometry now: the same wall
    assert docked.distance(0.0) == pytest.approx(0.0)
    docked.add(0.0, 2.9, 1.1, math.radians(90.0))    # turned away: the floor along the wall
    assert docked.distance(0.0) == pytest.approx(2.9)
