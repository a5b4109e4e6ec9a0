# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Issue 27: turning away from a near object is not "too close" (core/close_hold.py)."""

import math

import numpy as np
from profiles import corridor as corridor_profile
import pytest

from zcbf_assist.core.close_hold import ODOM_JUMP_M, ODOM_MAX_GAP_S, OdomHistory
from zcbf_assist.core.depth import DepthParams, DepthProcessor, Intrinsics, RawDepth
from zcbf_assist.sim.camera import SimCameraParams, SimulatedD435i
from zcbf_assist.sim.closed_loop_2d import Loop2DConfig, run_2d
from zcbf_assist.sim.scenarios2d import load_scenario_2d, room
from zcbf_assist.sim.world2d import World, WorldCamera, box_faces

FRAME_S = 1.0 / 30.0
TURN = math.radians(30.0)             # rad/s, from frame 10
CAMERA_AHEAD = DepthParams().camera_ahead
#: a 0.5 m wide, 0.3 m deep box whose face is 0.45 m ahead of the camera, in a 12 m room
FACE_X = CAMERA_AHEAD + 0.45
WORLD = World(faces=tuple(box_faces(FACE_X + 0.15, 0.0, 0.3, 0.5)) + room(6.0))


@pytest.fixture(scope='module')
def camera() -> SimulatedD435i:
    return SimulatedD435i(SimCameraParams(width=424, height=240, seed=3))


def _processor(camera: SimulatedD435i) -> DepthProcessor:
    processor = DepthProcessor(DepthParams())
    fx, fy, cx, cy = camera.params.intrinsics
    processor.set_intrinsics(Intrinsics(fx, fy, cx, cy, camera.params.width,
                                        camera.params.height))
    return processor


def _heading(k: int) -> float:
    return 0.0 if k < 10 else TURN * (k - 10) * FRAME_S


def _face_in_corridor(heading: float, half_width: float) -> bool:
    """Whether any point of the box's face is in the camera's corridor (the truth)."""
    c, s = math.cos(heading), math.sin(heading)
    for y in np.linspace(-0.25, 0.25, 51):
        dx, dy = FACE_X - CAMERA_AHEAD * c, y - CAMERA_AHEAD * s
        forward, left = c * dx + s * dy, -s * dx + c * dy
        if forward > 0.0 and abs(left) <= half_width:
            return True
    return False


def _turn_away(camera: SimulatedD435i, odometry: bool, frames: int = 90) -> list:
    processor = _processor(camera)
    eye = WorldCamera(camera, CAMERA_AHEAD)
    readings = []
    for k in range(frames):
        t, heading = k * FRAME_S, _heading(k)
        if odometry:
            processor.on_odom(t, 0.0, 0.0, heading, 0.0, 0.0 if k < 10 else TURN)
        readings.append(processor.process_raw(
            RawDepth(eye.render(WORLD, (0.0, 0.0, heading), t), 0.001), t))
    return readings


def test_turning_away_from_a_box_ends_the_close_hold_once_it_left_the_corridor(camera) -> None:
    # the chair turns on the spot at 30 deg/s from frame 10; the frames are rendered from its
    # pose, so the box sweeps across the view and leaves the corridor (truth: frame `gone`)
    half_width = DepthParams().corridor_half_width
    gone = next(k for k in range(10, 200) if not _face_in_corridor(_heading(k), half_width))
    readings = _turn_away(camera, odometry=True)
    assert all(math.isfinite(r.value) for r in readings[:gone - 3])      # the box, measured
    after = readings[gone:]
    assert not any(r.value == -math.inf for r in after), [r.reason for r in after[:5]]
    assert all(r.value == math.inf for r in after)      # nothing else within max_range
    # without odometry the hold cannot tell the turn from a box gone under the minimum
    # depth: -Inf for close_hold_time after it left (the 1 s blind reverse)
    blind = _turn_away(camera, odometry=False)[gone:]
    assert sum(r.value == -math.inf for r in blind) * FRAME_S >= 0.8


def test_a_held_place_beside_the_view_reads_its_distance_not_too_close(camera) -> None:
    # between leaving the view and leaving the corridor the box is remembered where it is:
    # a finite range of about its distance, never -Inf
    readings = _turn_away(camera, odometry=True)
    held = [r for r in readings if 'beside the view' in r.reason]
    assert held, 'no frame between the view and the corridor at 30 deg/s'
    assert all(0.3 <= r.value <= 0.5 for r in held), [r.value for r in held]


def test_a_box_gone_from_the_image_while_odometry_says_it_is_ahead_is_too_close(camera) -> None:
    # the synthetic frames: the box for 10 frames, then nothing within 4 m while the
    # odometry shows the 30 deg/s turn. The turn cannot have taken it out of the corridor
    # for the first 28 frames (truth), so a box gone from view is one that came nearer
    # than the minimum depth or left: -Inf, as without odometry; after it, no -Inf.
    processor = _processor(camera)
    eye = WorldCamera(camera, CAMERA_AHEAD)
    empty = World(faces=room(6.0))
    half_width = DepthParams().corridor_half_width
    gone = next(k for k in range(10, 200) if not _face_in_corridor(_heading(k), half_width))
    values = []
    for k in range(gone + 20):
        t = k * FRAME_S
        processor.on_odom(t, 0.0, 0.0, _heading(k), 0.0, 0.0 if k < 10 else TURN)
        frame = eye.render(WORLD if k < 10 else empty, (0.0, 0.0, _heading(k)), t)
        values.append(processor.process_raw(RawDepth(frame, 0.001), t).value)
    assert values[:10] == pytest.approx([0.45] * 10, abs=0.01)
    assert all(v == -math.inf for v in values[10:30])
    assert not any(v == -math.inf for v in values[gone:])


def test_driving_up_to_a_box_under_the_minimum_depth_stays_too_close(camera) -> None:
    # straight on at 0.3 m/s with odometry: the box is still ahead, in view, nearer than
    # the camera can measure: the hold keeps its purpose (-Inf), the odometry changes nothing
    processor = _processor(camera)
    out = []
    for k in range(40):
        t = k * FRAME_S
        x = 0.3 * t
        processor.on_odom(t, x, 0.0, 0.0, 0.3, 0.0)
        distance = 0.55 - x
        frame = camera.render(distance) if distance >= 0.28 else camera.render(math.inf)
        out.append(processor.process_raw(RawDepth(frame, 0.001), t).value)
    first_gone = next(k for k in range(40) if 0.55 - 0.3 * k * FRAME_S < 0.28)
    assert all(v == -math.inf for v in out[first_gone:]), out[first_gone:]


def test_a_person_walking_up_to_a_standing_chair_stays_too_close_with_odometry(camera) -> None:
    processor = _processor(camera)
    approach = [0.5, 0.4, 0.33, 0.30]
    out = []
    for k in range(len(approach) + 60):
        t = k * FRAME_S
        processor.on_odom(t, 0.0, 0.0, 0.0)                   # the chair stands
        r = approach[k] if k < len(approach) else 0.24
        out.append(processor.process_raw(RawDepth(camera.render_person(r), 0.001), t).value)
    assert all(v == -math.inf for v in out[len(approach):])


def test_odometry_history_interpolates_and_refuses_what_it_does_not_cover() -> None:
    odom = OdomHistory()
    assert odom.pose_at(0.0) is None
    odom.add(0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
    odom.add(0.1, 0.1, 0.0, 0.05, 1.0, 0.5)
    assert odom.pose_at(0.05) == pytest.approx((0.05, 0.0, 0.025))
    x, y, heading = odom.pose_at(0.2)                          # moved on by the twist
    assert heading == pytest.approx(0.1) and x > 0.19 and y > 0.0
    assert odom.pose_at(0.1 + ODOM_MAX_GAP_S + 0.01) is None   # odometry silent: no pose
    assert odom.pose_at(-0.01) is None                          # before the history
    odom.add(1.0, 5.0, 0.0, 0.0)                                # a gap over ODOM_MAX_GAP_S
    assert odom.pose_at(0.5) is None
    assert 'not finite' in odom.add(1.1, math.nan, 0.0, 0.0)
    odom.add(0.5, 9.0, 0.0, 0.0)                                # the clock went back
    assert odom.pose_at(0.5) == pytest.approx((9.0, 0.0, 0.0))
    assert odom.pose_at(0.6) == pytest.approx((9.0, 0.0, 0.0))  # moved on: twist 0


def test_an_odometry_jump_ends_the_places_held_before_it(camera) -> None:
    # a box 0.45 m ahead, then odometry that jumps 2 m sideways (a reset) while the frames
    # show the box gone: the held place is not moved across the jump (it would leave the
    # corridor and end the hold): the time rule holds, -Inf
    processor = _processor(camera)
    for k in range(5):
        processor.on_odom(k * FRAME_S, 0.0, 0.0, 0.0)
        processor.process_raw(RawDepth(camera.render(0.45), 0.001), k * FRAME_S)
    t = 5 * FRAME_S
    assert 'jumped' in processor.on_odom(t, 0.0, 2.0, 0.0)
    assert 2.0 > ODOM_JUMP_M
    gone = processor.process_raw(RawDepth(camera.render(math.inf), 0.001), t)
    assert gone.value == -math.inf, gone.reason


def test_headings_across_the_wrap_interpolate_the_short_way() -> None:
    odom = OdomHistory()
    odom.add(0.0, 0.0, 0.0, math.pi - 0.1, 0.0, 2.0)
    odom.add(0.1, 0.0, 0.0, -math.pi + 0.1)
    assert math.remainder(odom.pose_at(0.05)[2] - math.pi, math.tau) == pytest.approx(0.0,
                                                                                    abs=1e-9)


@pytest.mark.slow
def test_turning_away_from_a_wall_never_reverses_in_the_corridor_mode() -> None:
    # the scenario of issue 27: docked 0.45 m from a wall, turn away on the spot, drive off.
    # The corridor mode's hold reversed at the 0.4 m/s limit (45 mm); then the ISCSf standoff
    # (4.79) backed off 22 mm at up to 0.031 m/s when the straight corridor's corner neared the
    # wall mid-turn (range 0.448 -> 0.388 m, h inside kappa/eta1 but outside the margin). A
    # still hazard outside the margin is rested at, never backed off from (CorridorMode)
    scenario = load_scenario_2d('turn-away-from-wall')
    run = run_2d(scenario, 'corridor', Loop2DConfig(assist=corridor_profile()))
    corridor, record = run['summary'], run['record']
    assert corridor['violations'] == 0
    turning = record['omega_h'] != 0.0
    assert turning.sum() > 200 and np.min(record['v'][turning]) >= 0.0
    assert corridor['reverse_m'] == 0.0
    without = run_2d(scenario, 'corridor', Loop2DConfig(assist=corridor_profile(),
                                                        depth_odometry=False))['summary']
    # depth_node without /whill/odom: the straight-motion hold's blind retreat (213 mm)
    assert without['min_v_m_s'] < -0.2 and without['reverse_m'] > 0.1


@pytest.mark.slow
def test_turning_away_from_a_wall_never_reverses_in_the_scan_mode() -> None:
    # the scan mode's wall points beside the nearest one come closer in a turn on the spot;
    # their own ISCSf conditions inside the standoff backed the chair off (28 mm at up to
    # 0.10 m/s); relaxed toward the nearest point's over a held command
    # (TwoInputAssist.command_hold) the chair turns away and never goes below 0 (since
    # issue 23 item 3 the filter adds no reverse of its own at still hazards: rest_at_still)
    scenario = load_scenario_2d('turn-away-from-wall')
    run = run_2d(scenario, 'scan')
    scan, record = run['summary'], run['record']
    assert scan['violations'] == 0
    turning = record['omega_h'] != 0.0
    assert turning.sum() > 200 and np.min(record['v'][turning]) >= 0.0
    # docked before the turn, the docking standoff settles by 0.1 mm (at -0.001 m/s)
    assert scan['reverse_m'] < 0.001
