# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The assist's scan mode (issue 14 item 3): hazard_scan and odometry in, (v, turn) filtered."""

from dataclasses import fields
import math

import numpy as np
import pytest

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import AssistLogic, AssistParams, Level
from zcbf_assist.core.unicycle import HazardMemory, ScanAssist
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT
from zcbf_assist.sim.closed_loop_2d import Loop2DConfig

BEARINGS = np.linspace(-0.75, 0.75, 61)       # about the D435i's 87 deg, as hazard_scan
SCAN = AssistParams(mode='scan')


def _wall_scan(distance: float) -> np.ndarray:
    """Ranges [m] of a wall across the path `distance` ahead of the camera."""
    return distance / np.cos(BEARINGS)


def _drive(logic: AssistLogic, now: float, forward: float, turn: float,
           ranges: np.ndarray, pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    logic.on_pose(now, *pose)
    logic.on_joy(now, [turn, forward], [])
    logic.on_scan(now, BEARINGS, ranges, 0.28, 6.0, near=1.0)


def test_the_corridor_mode_stays_the_default_and_a_mode_is_checked_by_name() -> None:
    assert AssistParams().mode == 'corridor'
    with pytest.raises(ParameterError, match='mode'):
        AssistParams(mode='sideways')
    # in the corridor mode scans and odometry are not read: nothing changes, nothing warns
    logic = AssistLogic()
    assert logic.on_scan(0.0, BEARINGS, [math.nan] * 3, 0.28, 6.0) == ''
    assert logic.on_pose(0.0, math.nan, 0.0, 0.0) == ''


def test_a_clear_scan_passes_the_rider_and_a_wall_ahead_brakes_as_scan_assist_does() -> None:
    logic = AssistLogic(SCAN)
    _drive(logic, 0.0, 0.8, 0.3, np.full(BEARINGS.size, np.inf))
    clear = logic.step(0.01)
    assert (clear.total, clear.turn) == (80.0, 0.3)
    assert not clear.failsafe and clear.level == Level.OK

    logic = AssistLogic(SCAN)
    _drive(logic, 0.0, 0.8, 0.0, _wall_scan(0.9))
    cmd = logic.step(0.01)
    assert 0.0 <= cmd.total < 80.0 and cmd.intervening and not cmd.failsafe
    # the same filter the 2-D simulation runs, on the same point set
    same = ScanAssist(SCAN.two_input_assist(), HazardMemory(10.0, 10.0))
    same.add_scan(0.0, (0.0, 0.0, 0.0), BEARINGS, _wall_scan(0.9), 0.28, 6.0, 1.0)
    expected = same.command((0.0, 0.0, 0.0), 0.8 * 100.0 * WHILL_GAIN_MPS_PER_PCT, 0.0)
    assert cmd.total == pytest.approx(expected.v / WHILL_GAIN_MPS_PER_PCT, abs=1e-9)
    assert cmd.h == pytest.approx(expected.min_h)


def test_turning_away_from_a_wall_ahead_is_not_stopped() -> None:
    # the corridor mode stops the chair at a wall even while the rider turns on the spot;
    # the scan mode lets the turn through (the camera sweeps along, not toward, the wall)
    logic = AssistLogic(SCAN)
    _drive(logic, 0.0, 0.0, 1.0, _wall_scan(0.45))
    cmd = logic.step(0.01)
    assert cmd.turn > 0.5 and cmd.total <= 0.0


def test_a_turn_into_a_box_beside_the_camera_is_filtered_a_turn_away_is_not() -> None:
    # a box 0.35 m to the camera's left, just outside the margin: turning left swings the
    # look-ahead point into it, turning right away from it
    ranges = np.full(BEARINGS.size, np.inf)
    ranges[-3:] = 0.35 / np.sin(BEARINGS[-3:])
    left, right = AssistLogic(SCAN), AssistLogic(SCAN)
    _drive(left, 0.0, 0.0, 1.0, ranges)
    _drive(right, 0.0, 0.0, -1.0, ranges)
    into, away = left.step(0.01), right.step(0.01)
    # minimal in the rider's input: a little less turn and a little reverse, not a stop
    assert into.intervening and into.turn < 1.0 and into.total < 0.0 and into.turn > 0.5
    assert not away.intervening and (away.total, away.turn) == (0.0, -1.0)


def test_a_silent_scan_or_odometry_ramps_the_chair_down_and_stops_the_turn() -> None:
    for silent in ('scan', 'odometry'):
        logic = AssistLogic(SCAN)
        _drive(logic, 0.0, 0.8, 0.5, np.full(BEARINGS.size, np.inf))
        assert logic.step(0.01).total == 80.0
        now, cmd = 0.01, None
        while now < 1.5:
            now += 0.01
            logic.on_joy(now, [0.5, 0.8], [])
            if silent == 'odometry':
                logic.on_scan(now, BEARINGS, np.full(BEARINGS.size, np.inf), 0.28, 6.0)
            else:
                logic.on_pose(now, 0.0, 0.0, 0.0)
            cmd = logic.step(now)
        assert cmd is not None and cmd.failsafe and cmd.total == 0.0 and cmd.turn == 0.0
        assert silent in cmd.reason and cmd.level == Level.ERROR


def test_a_scan_before_the_first_odometry_waits_for_it() -> None:
    # at start-up the first scan may come before the first odometry: it is placed then
    logic = AssistLogic(SCAN)
    assert 'before any odometry' in logic.on_scan(0.0, BEARINGS, _wall_scan(1.0), 0.28, 6.0)
    assert len(logic.scan.memory.points((0.0, 0.0, 0.0))) == 0
    logic.on_pose(0.01, 0.0, 0.0, 0.0)
    assert len(logic.scan.memory.points((0.0, 0.0, 0.0))) > 0
    logic.on_joy(0.01, [0.0, 0.5], [])
    assert not logic.step(0.02).failsafe


def test_bad_scans_and_poses_are_ignored_by_name() -> None:
    logic = AssistLogic(SCAN)
    assert 'not finite' in logic.on_pose(0.0, math.nan, 0.0, 0.0)
    logic.on_pose(0.0, 0.0, 0.0, 0.0)
    assert '3 ranges for 61 bearings' in logic.on_scan(0.0, BEARINGS, [1.0] * 3, 0.28, 6.0)
    assert 'range_max' in logic.on_scan(0.0, BEARINGS, _wall_scan(1.0), 0.28, math.nan)
    assert 'future' in logic.on_scan(0.0, BEARINGS, _wall_scan(1.0), 0.28, 6.0,
                                     capture_age=-1.0)
    # nothing taken: the scan is still silent, the command a fail-safe
    logic.on_joy(0.0, [0.0, 0.5], [])
    assert logic.step(0.01).failsafe


def test_a_hazard_out_of_view_is_remembered_in_the_odometry_frame() -> None:
    # a post 1 m ahead of the camera; the chair then turns 90 deg left (odometry): the post is
    # beside it, out of view, and still a hazard point where it was
    logic = AssistLogic(SCAN)
    ranges = np.full(BEARINGS.size, np.inf)
    ranges[30] = 1.0
    _drive(logic, 0.0, 0.0, 0.0, ranges)
    logic.on_pose(1.0, 0.0, 0.0, math.pi / 2)
    logic.on_scan(1.0, BEARINGS, np.full(BEARINGS.size, np.inf), 0.28, 6.0, near=1.0)
    points = logic.scan.memory.points((0.0, 0.0, math.pi / 2))
    assert len(points) == 1
    np.testing.assert_allclose(points[0], [0.0, -1.5], atol=1e-9)


def test_the_2d_simulation_runs_the_assist_nodes_defaults() -> None:
    # what docs/TURNING.md and the 2-D campaign measure is the scan mode as shipped
    sim, node = Loop2DConfig(), SCAN.two_input_assist()
    assert (sim.eta1, sim.gamma, sim.error_weight, sim.max_reverse, sim.lookahead) == (
        SCAN.eta1, SCAN.gamma, node.error_weight, node.max_reverse, node.lookahead)
    assert sim.memory_s == sim.memory_near_s == SCAN.hazard_memory_time
    assert {f.name for f in fields(Loop2DConfig)} >= {'eta1', 'gamma', 'error_weight'}


@pytest.mark.parametrize('name', ['stationary-stop', 'dropoff-ahead', 'thin-pole', 'paper-4.3',
                                  'person-approach'])
def test_the_scan_mode_in_the_1d_closed_loop_keeps_the_margin(name) -> None:
    # the whole offline graph (depth -> hazard_scan -> assist in scan mode -> chair), as
    # assist_node with -p mode:=scan, on shipped 1-D scenarios: still hazards, and the
    # dissertation's moving obstacle and a person walking up, which the scan mode keeps only
    # with its per-track observer (4.69) (without it: 1307 and 711 samples inside the margin)
    from dataclasses import replace

    from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize
    from zcbf_assist.sim.scenario import load_scenario

    scenario = load_scenario(name)
    config = LoopConfig.from_config(scenario)
    config = replace(config, assist=replace(config.assist, mode='scan'))
    record = run_offline(scenario, config)
    summary = summarize(scenario, record, config.assist, 'offline')
    assert summary['violations'] == 0 and summary['min_clearance_m'] > 0.0, summary
    assert summary['intervention_fraction'] > 0.0
