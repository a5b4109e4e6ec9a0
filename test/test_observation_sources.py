# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The scan mode with several observation sources (issue 25): health, coverage, reversing."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import pytest

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.footprint import WHILL_FOOTPRINT, Footprint
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.sources import (
    SourceParams,
    SourceScan,
    laser_scan,
    point_cloud,
    range_cone,
)
from zcbf_assist.core.unicycle import unicycle_step
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.params import build

pytestmark = pytest.mark.unit

#: The rear of the WHILL Model CR's footprint behind the drive axle [m].
REAR = Footprint.parse(WHILL_FOOTPRINT, 'footprint').corners[:, 0].min()
CAMERA = {'camera.type': 'depth_image', 'camera.topic': 'zcbf/hazard_scan', 'camera.x': 0.5,
          'camera.fov': 1.5}
#: a rear source of each type, at the back of the body looking back
REAR_SOURCES = {
    'depth_image': {'type': 'depth_image', 'x': -0.2, 'yaw': math.pi, 'fov': 1.5},
    'scan': {'type': 'scan', 'x': -0.2, 'z': 0.2, 'yaw': math.pi, 'fov': math.pi},
    'pointcloud': {'type': 'pointcloud', 'x': -0.2, 'z': 0.4, 'yaw': math.pi, 'fov': 1.5},
    'range': {'type': 'range', 'x': -0.2, 'z': 0.3, 'yaw': math.pi, 'fov': 0.5},
}


def _params(rear_type: str | None, **more: object) -> AssistParams:
    values: dict[str, object] = {'mode': 'scan', 'footprint': WHILL_FOOTPRINT,
                                 'observation_sources': ['camera'], **CAMERA, **more}
    if rear_type is not None:
        values['observation_sources'] = ['camera', 'rear']
        values.update({f'rear.{k}': v for k, v in REAR_SOURCES[rear_type].items()})
    return build(AssistParams, values)


def _wall_behind(source: SourceParams, pose: tuple[float, float, float], wall_x: float
                 ) -> SourceScan:
    """Return what `source` sees of a wall x = wall_x (odometry frame) behind the chair."""
    x, _, heading = pose
    sx = x + math.cos(heading) * source.x - math.sin(heading) * source.y
    if source.type == 'pointcloud':
        # the wall's points in the sensor frame (level, looking back along -x)
        ys = np.linspace(-1.0, 1.0, 201)
        depth = sx - wall_x
        pts = np.array([[depth, yy, zz] for yy in ys for zz in (-0.3, 0.0, 0.3)])
        return point_cloud(source, pts if depth > 0.0 else np.zeros((0, 3)))
    half = 0.5 * source.fov
    bearings = np.linspace(-half, half, 91)
    direction = heading + source.yaw + bearings
    with np.errstate(divide='ignore'):
        t = np.where(np.cos(direction) < -1e-9, (wall_x - sx) / np.cos(direction), np.inf)
    t = np.where(t > 0.0, t, np.inf)
    if source.type == 'range':
        return range_cone(source, source.fov, 0.02, 4.0, float(np.min(t)))
    if source.type == 'scan':
        return laser_scan(source, -half, source.fov / 90, t, 0.05, 10.0)
    return SourceScan(bearings, np.where(t < 6.0, t, np.inf), 0.28, 6.0, 0.28)


def _clear_ahead(pose: tuple[float, float, float]) -> SourceScan:
    return SourceScan(np.linspace(-0.7, 0.7, 64), np.full(64, math.inf), 0.28, 6.0, 1.1)


def _drive(logic: AssistLogic, seconds: float, joy: float, wall_x: float,
           rear_alive: Callable[[float], bool], start: float = 0.0,
           pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
           ) -> tuple[list, tuple[float, float, float], float]:
    """Run the chair at 100 Hz (scans at 15 Hz); return the commands, the pose, least gap."""
    commands, gap = [], math.inf
    rear = logic.health.get('rear') if len(logic.health.states) > 1 else None
    v = 0.0
    for k in range(int(round(seconds / 0.01))):
        now = start + k * 0.01
        logic.on_pose(now, *pose, v, 0.0)
        logic.on_joy(now, [0.0, joy], [])
        if k % 7 == 0:
            logic.on_source(now, 'camera', _clear_ahead(pose), 0.0)
            if rear is not None and rear_alive(now):
                logic.on_source(now, 'rear', _wall_behind(rear.params, pose, wall_x), 0.0)
        cmd = logic.step(now)
        commands.append(cmd)
        v = cmd.total * WHILL_GAIN_MPS_PER_PCT
        pose = unicycle_step(pose, v, cmd.turn * logic.params.turn_rate_full_scale, 0.01)
        gap = min(gap, pose[0] + REAR - wall_x)
    return commands, pose, gap


@pytest.mark.parametrize('rear_type', sorted(REAR_SOURCES))
def test_reversing_into_a_wall_is_stopped_short_of_it_by_a_rear_source(rear_type: str) -> None:
    # the rider reverses at 0.3 m/s toward a wall 1.2 m behind the body: a rear source of
    # each type stops the body short of it; the front camera alone lets the reverse pass
    wall_x = REAR - 1.2
    logic = AssistLogic(_params(rear_type))
    commands, pose, gap = _drive(logic, 8.0, -0.24, wall_x, lambda t: True)
    assert gap > 0.0, f'{rear_type}: the body reached the wall ({gap:.3f} m)'
    assert pose[0] < -0.5                       # it did reverse most of the way
    assert not any(c.failsafe for c in commands)
    blind = AssistLogic(_params(None))
    _, _, blind_gap = _drive(blind, 8.0, -0.24, wall_x, lambda t: True)
    assert blind_gap < 0.0                      # without a rear source: unchanged, unchecked


@pytest.mark.parametrize('rear_type', sorted(REAR_SOURCES))
def test_a_rear_source_timing_out_stops_only_reversing(rear_type: str) -> None:
    logic = AssistLogic(_params(rear_type))
    wall_x = REAR - 3.0                          # far behind: the reverse passes
    commands, pose, _ = _drive(logic, 1.0, -0.24, wall_x, lambda t: True)
    assert commands[-1].total < -20.0 and not commands[-1].failsafe
    # the rear source falls silent: after its source_timeout (0.2 s) the reverse ramps down,
    # the fail-safe naming it; the front camera is fresh, so ahead is not blind
    commands, pose, _ = _drive(logic, 1.0, -0.24, wall_x, lambda t: False, 1.0, pose)
    last = commands[-1]
    assert last.total == 0.0 and last.failsafe
    assert 'sees behind' in last.reason and 'rear (' in last.reason and 'silent' in last.reason
    # only the rear source is unknown; the camera's view still vouches for what it sees
    assert logic.health.stale(2.0) == {logic.health.get('rear').index}
    # ahead still works, with the rear's silence said (WARN, not the fail-safe)
    commands, pose, _ = _drive(logic, 1.0, 0.24, wall_x, lambda t: False, 2.0, pose)
    last = commands[-1]
    assert last.total > 20.0 and not last.failsafe
    assert 'what only it covers is unknown' in last.reason


def _camera_and_lidar() -> AssistLogic:
    return AssistLogic(build(AssistParams, {
        'mode': 'scan', 'observation_sources': ['camera', 'lidar'], **CAMERA,
        'lidar.type': 'scan', 'lidar.x': 0.3, 'lidar.z': 0.2}))


def _at_rest(logic: AssistLogic, steps: range, camera_until: float, lidar_until: float):
    """Step the chair at rest at 100 Hz, rider at 50 %; each source fed until its time."""
    lidar = logic.health.get('lidar').params
    for k in steps:
        now = k * 0.01
        logic.on_pose(now, 0.0, 0.0, 0.0, 0.0, 0.0)
        logic.on_joy(now, [0.0, 0.5], [])
        if k % 7 == 0 and now < camera_until:
            logic.on_source(now, 'camera', _clear_ahead((0.0, 0.0, 0.0)), 0.0)
        if k % 7 == 0 and now < lidar_until:
            logic.on_source(now, 'lidar', laser_scan(lidar, -math.pi, 2.0 * math.pi / 360,
                                                     np.full(360, math.inf), 0.05, 10.0), 0.0)
        cmd = logic.step(now)
    return cmd


def test_a_silent_front_camera_with_a_lidar_that_sees_ahead_keeps_driving() -> None:
    logic = _camera_and_lidar()
    cmd = _at_rest(logic, range(100), 0.3, math.inf)
    assert cmd.total == pytest.approx(50.0) and not cmd.failsafe
    assert 'camera (zcbf/hazard_scan) silent' in cmd.reason
    # the lidar falls silent too: nothing fresh sees ahead, the fail-safe names both
    cmd = _at_rest(logic, range(100, 160), 0.0, 0.0)
    assert cmd.failsafe and cmd.total < 50.0
    assert 'no fresh observation source sees ahead' in cmd.reason
    assert 'camera (zcbf/hazard_scan) silent' in cmd.reason and \
        'lidar (scan) silent' in cmd.reason


def test_a_source_does_not_clear_what_another_saw() -> None:
    # the camera saw a table top 1 m ahead; a 2-D lidar at 0.2 m sees under it (clear): the
    # table stays a hazard, and the chair stops short of it
    logic = _camera_and_lidar()
    lidar = logic.health.get('lidar').params
    bearings = np.linspace(-0.7, 0.7, 64)
    table = SourceScan(bearings, 1.0 / np.cos(bearings), 0.28, 6.0, 1.1)
    logic.on_pose(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    logic.on_source(0.0, 'camera', table, 0.0)
    for k in range(1, 30):
        now = k * 0.01
        logic.on_pose(now, 0.0, 0.0, 0.0, 0.0, 0.0)
        logic.on_source(now, 'lidar', laser_scan(lidar, -math.pi, 2 * math.pi / 360,
                                                 np.full(360, math.inf), 0.05, 10.0), 0.0)
    points = logic.scan.memory.points((0.0, 0.0, 0.0))
    assert len(points) >= 60 and np.min(points[:, 0]) == pytest.approx(1.5, abs=0.02)


def test_no_back_off_goes_into_a_rear_that_is_not_seen() -> None:
    # a wall 0.04 m ahead of the body's front: inside the margin, the filter and the command
    # limit back the chair off; with a rear lidar configured, only once it has seen behind
    params = _params('scan')
    logic = AssistLogic(params)
    bearings = np.linspace(-0.7, 0.7, 64)
    wall = SourceScan(bearings, 0.33 / np.cos(bearings), 0.28, 6.0, 0.3)
    rear = logic.health.get('rear').params
    totals = []
    for k in range(60):
        now = k * 0.01
        logic.on_pose(now, 0.0, 0.0, 0.0, 0.0, 0.0)
        logic.on_joy(now, [0.0, 0.0], [])
        if k % 3 == 0:
            logic.on_source(now, 'camera', wall, 0.0)
            if now >= 0.3:
                logic.on_source(now, 'rear', _wall_behind(rear, (0.0, 0.0, 0.0), REAR - 3.0),
                                0.0)
        cmd = logic.step(now)
        totals.append(cmd.total)
        if now < 0.3:
            assert cmd.total >= 0.0 and cmd.failsafe and 'sees behind' in cmd.reason
    assert min(totals[31:]) < -5.0                 # seen clear behind: the back-off comes


def test_new_parameters_keep_the_memory_unless_the_sources_change() -> None:
    # a new sensor_timeout (the default camera's timeout) must not forget what it saw
    logic = AssistLogic(AssistParams(mode='scan'))
    logic.on_pose(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    logic.on_source(0.0, 'camera', SourceScan(np.linspace(-0.7, 0.7, 64), np.full(64, 1.0),
                                              0.28, 6.0, 0.3), 0.0)
    kept = len(logic.scan.memory.points((0.0, 0.0, 0.0)))
    assert kept > 0
    logic.set_params(build(AssistParams, {'sensor_timeout': 0.3}, logic.params))
    assert logic.health.get('camera').params.source_timeout == 0.3
    assert len(logic.scan.memory.points((0.0, 0.0, 0.0))) == kept
    logic.set_params(_params('scan', mode='scan'))           # other sources: afresh
    assert [s.name for s in logic.health.states] == ['camera', 'rear']
    assert len(logic.scan.memory.points((0.0, 0.0, 0.0))) == 0



def test_a_silent_sources_points_are_bounded_as_remembered_ones() -> None:
    # a wall 1.5 m ahead seen by source 1 a second ago: fresh, its bound ages (cbar x 1 s
    # lowered); silent (stale), it is a remembered still point (delta only, for the limit)
    from zcbf_assist.core.hazard_memory import HazardMemory
    from zcbf_assist.core.scan_assist import ScanAssist
    from zcbf_assist.core.unicycle import TwoInputAssist

    delta, cbar = 0.03, 0.4
    scan = ScanAssist(TwoInputAssist(), HazardMemory(), None, range_error_bound=delta,
                      closing_speed=cbar, bound_horizon=0.1)
    bearings = np.linspace(-0.5, 0.5, 41)
    scan.add_scan(0.0, (0.0, 0.0, 0.0), bearings, 1.0 / np.cos(bearings), 0.05, 10.0,
                  source=1, mounting=(0.3, 0.0, 0.0))   # at the look-ahead point
    fresh = scan.command((0.0, 0.0, 0.0), 0.5, 0.0, 1.0)
    stale = scan.command((0.0, 0.0, 0.0), 0.5, 0.0, 1.0, frozenset({1}))
    margin = scan.assist.barrier.margin
    assert stale.travel == pytest.approx(1.0 - margin - delta, abs=1e-6)
    assert fresh.travel == pytest.approx(1.0 - margin - delta - cbar * 1.0, abs=1e-6)


def test_a_bearing_without_data_does_not_clear_what_its_source_saw() -> None:
    # a wall 1 m ahead, then a scan whose every bearing is NaN (no data: a covered lens, a
    # lost return) from the same place: the wall is still there; a scan that sees the
    # bearings clear (+Inf) clears it
    from zcbf_assist.core.hazard_memory import HazardMemory

    memory = HazardMemory()
    bearings = np.linspace(-0.5, 0.5, 41)
    memory.add_scan(0.0, (0.0, 0.0, 0.0), bearings, 1.0 / np.cos(bearings), 0.05, 10.0)
    seen = len(memory.points((0.0, 0.0, 0.0)))
    assert seen >= 40
    memory.add_scan(0.1, (0.0, 0.0, 0.0), bearings, np.full(41, np.nan), 0.05, 10.0)
    assert len(memory.points((0.0, 0.0, 0.0))) == seen
    # half the bearings told nothing: only the other half is cleared
    half = np.where(bearings < 0.0, np.nan, np.inf)
    memory.add_scan(0.2, (0.0, 0.0, 0.0), bearings, half, 0.05, 10.0)
    kept = memory.points((0.0, 0.0, 0.0))
    assert 15 <= len(kept) <= 25 and np.all(kept[:, 1] < 0.01)
    memory.add_scan(0.3, (0.0, 0.0, 0.0), bearings, np.full(41, np.inf), 0.05, 10.0)
    assert len(memory.points((0.0, 0.0, 0.0))) == 0


def test_a_rear_lidar_losing_its_returns_from_a_wall_it_saw_still_stops_the_reverse() -> None:
    # a rear lidar sees a wall 1 m behind, then reads no return (NaN: a dark or glass
    # cabinet) in the bearings within 60 deg of straight back, and nothing in range (+Inf)
    # beside them: the chair reversing at 30 % forgot the wall and drove into it
    logic = AssistLogic(_params('scan'))
    rear = logic.health.get('rear').params
    wall_x = REAR - 1.0
    pose, v, gap, commands = (0.0, 0.0, 0.0), 0.0, math.inf, []
    for k in range(600):
        now = k * 0.01
        logic.on_pose(now, *pose, v, 0.0)
        logic.on_joy(now, [0.0, -0.3], [])
        if k % 7 == 0:
            logic.on_source(now, 'camera', _clear_ahead(pose), 0.0)
            scan = _wall_behind(rear, pose, wall_x)
            if now >= 0.2:
                ranges = np.where(np.abs(scan.bearings) < 1.05, np.nan, np.inf)
                scan = SourceScan(scan.bearings, ranges, scan.range_min, scan.range_max,
                                  scan.near)
            logic.on_source(now, 'rear', scan, 0.0)
        cmd = logic.step(now)
        commands.append(cmd)
        v = cmd.total * WHILL_GAIN_MPS_PER_PCT
        pose = unicycle_step(pose, v, cmd.turn * logic.params.turn_rate_full_scale, 0.01)
        gap = min(gap, pose[0] + REAR - wall_x)
    assert gap > 0.0, gap                                # never reached the wall
    assert pose[0] < -0.3                               # it reversed toward it, not a freeze
    assert -3.0 < commands[-1].total <= 0.0    # docking at it: 30 % asked, under 3 % given


def test_a_source_whose_every_bearing_is_without_data_is_blind() -> None:
    # the camera's scans arrive but every bearing is NaN (a covered lens): after its
    # source_timeout the forward fail-safe acts and says why, as for a silent camera
    logic = AssistLogic(AssistParams(mode='scan'))
    bearings = np.linspace(-0.7, 0.7, 64)
    cmd = None
    for k in range(100):
        now = k * 0.01
        logic.on_pose(now, 0.0, 0.0, 0.0, 0.0, 0.0)
        logic.on_joy(now, [0.0, 0.5], [])
        if k % 7 == 0:
            ranges = np.full(64, math.inf if now < 0.3 else math.nan)
            logic.on_source(now, '', SourceScan(bearings, ranges, 0.28, 6.0, 1.1), 0.0)
        cmd = logic.step(now)
        if now < 0.3:
            assert not cmd.failsafe
    assert cmd is not None and cmd.failsafe and cmd.total < 50.0
    assert 'hazard scan blind longer than sensor_timeout' in cmd.reason
    state = logic.health.states[0]
    assert 'blind' in state.silence(1.0) and 'no bearing with data' in state.silence(1.0)
