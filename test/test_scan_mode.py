# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The assist's scan mode (issue 14 item 3): hazard_scan and odometry in, (v, turn) filtered."""

import math

import numpy as np
from profiles import corridor, point
import pytest

from zcbf_assist.core.assist_command import Level
from zcbf_assist.core.assist_params import WATCHDOG_HOLD, AssistParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.wheelchair import WHILL_GAIN_MPS_PER_PCT

BEARINGS = np.linspace(-0.75, 0.75, 61)       # about the D435i's 87 deg, as hazard_scan
#: the scan mode's point barrier, as it shipped (the rules below are the scan mode's own)
SCAN = point()


def _wall_scan(distance: float) -> np.ndarray:
    """Ranges [m] of a wall across the path `distance` ahead of the camera."""
    return distance / np.cos(BEARINGS)


def _drive(logic: AssistLogic, now: float, forward: float, turn: float,
           ranges: np.ndarray, pose: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    logic.on_pose(now, *pose)
    logic.on_joy(now, [turn, forward], [])
    logic.on_scan(now, BEARINGS, ranges, 0.28, 6.0, near=1.0)


def test_the_footprint_is_the_default_and_a_mode_is_checked_by_name() -> None:
    # issue 23 item 6: the scan mode with the WHILL Model CR's outline is the default;
    # config/corridor.yaml selects the corridor mode as it shipped before
    from zcbf_assist.core.footprint import WHILL_FOOTPRINT

    default = AssistParams()
    assert default.mode == 'scan' and default.footprint == WHILL_FOOTPRINT
    assert default.keep_out_ahead == pytest.approx(0.3425)
    assert corridor().mode == 'corridor' and corridor().eta1 == 0.5
    with pytest.raises(ParameterError, match='mode'):
        AssistParams(mode='sideways')
    # in the corridor mode scans are not read: nothing changes, nothing warns; odometry is
    # (the seen-free floor's heading, core/free_space.py), and bad odometry is refused
    logic = AssistLogic(corridor())
    assert logic.on_scan(0.0, BEARINGS, [math.nan] * 3, 0.28, 6.0) == ''
    assert 'not finite' in logic.on_pose(0.0, math.nan, 0.0, 0.0)
    assert logic.on_pose(0.0, 1.0, 0.0, 0.0) == ''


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
    same = SCAN.scan_assist()
    same.add_scan(0.0, (0.0, 0.0, 0.0), BEARINGS, _wall_scan(0.9), 0.28, 6.0, 1.0)
    expected = same.command((0.0, 0.0, 0.0), 0.8 * 100.0 * WHILL_GAIN_MPS_PER_PCT, 0.0, 0.01)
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
    # less turn, not a stop; and no reverse of the assist's own to make room for it (issue 23
    # item 3: behind the chair is floor the camera has not seen; it reversed 0.5 % before)
    assert into.intervening and 0.05 < into.turn < 1.0 and into.total == 0.0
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


def test_an_old_scan_brakes_as_a_fresh_one_of_the_wall_nearer_by_the_bound() -> None:
    # robust_range_bound per hazard: every range lowered by delta + cbar x (age + the hold
    # of the command: actuation_delay + WATCHDOG_HOLD / rate), so a scan captured 0.2 s ago
    # acts as a fresh one 0.03 + 0.4 x (0.2 + 0.05) m nearer
    delta, cbar = SCAN.range_error_bound, SCAN.closing_speed_bound
    age = 0.2
    horizon = SCAN.actuation_delay + WATCHDOG_HOLD / SCAN.rate
    logic = AssistLogic(SCAN)
    logic.on_pose(0.0, 0.0, 0.0, 0.0)
    logic.on_joy(0.0, [0.0, 0.8], [])
    logic.on_scan(0.0, BEARINGS, _wall_scan(1.2), 0.28, 6.0, near=1.0, capture_age=age)
    cmd = logic.step(0.0)
    fresh = point(robust_range_bound=False).scan_assist()
    fresh.add_scan(0.0, (0.0, 0.0, 0.0), BEARINGS,
                   _wall_scan(1.2 - delta - cbar * (age + horizon)), 0.28, 6.0, 1.0)
    expected = fresh.command((0.0, 0.0, 0.0), 0.8 * 100.0 * WHILL_GAIN_MPS_PER_PCT, 0.0, 0.0)
    assert cmd.total == pytest.approx(expected.v / WHILL_GAIN_MPS_PER_PCT, rel=1e-6)
    assert cmd.h == pytest.approx(expected.min_h, rel=1e-6)
    # without the bound: the dissertation's design on the newest points, a faster command
    design = AssistLogic(point(robust_range_bound=False))
    design.on_pose(0.0, 0.0, 0.0, 0.0)
    design.on_joy(0.0, [0.0, 0.8], [])
    design.on_scan(0.0, BEARINGS, _wall_scan(1.2), 0.28, 6.0, near=1.0, capture_age=age)
    assert design.step(0.0).total > cmd.total + 1.0


@pytest.mark.parametrize('creep', [0.05, 0.1])
def test_a_hazard_creeping_up_through_over_reading_scans_stays_beyond_the_margin(creep) -> None:
    # a table pushed toward the docked chair at 0.05-0.1 m/s (within closing_speed_bound) and
    # a camera reading delta beyond the truth: the design on the newest points lets it
    # 0.017 / 0.029 m into the margin. Through the node's logic (AssistLogic: the filter on
    # the per-hazard bound, and the command limit planned with cbar) it stays out; the
    # filter alone no longer backs off from what it takes for still (rest_at_still: the
    # table is no track at these speeds), the command limit does
    from zcbf_assist.core.unicycle import unicycle_step

    lookahead, margin = SCAN.camera_ahead, SCAN.margin
    for params, keeps in ((SCAN, True), (point(robust_range_bound=False),
                                         False)):
        logic = AssistLogic(params)
        pose, v, omega = (0.0, 0.0, 0.0), 0.0, 0.0
        worst, next_scan = math.inf, 0.0
        for k in range(1600):
            t = k * 0.01
            wall = 2.5 - creep * max(t - 8.0, 0.0)
            logic.on_pose(t, pose[0], pose[1], pose[2], v, omega)
            logic.on_joy(t, [0.0, 1.0], [])                  # the rider pushes full ahead
            if t + 1e-9 >= next_scan:
                next_scan += 1.0 / 15.0
                logic.on_scan(t, BEARINGS, _wall_scan(wall - pose[0] - lookahead)
                              + SCAN.range_error_bound, 0.28, 6.0, near=1.0)
            command = logic.step(t)
            v = command.total * WHILL_GAIN_MPS_PER_PCT
            omega = command.turn * params.turn_rate_full_scale
            pose = unicycle_step(pose, v, omega, 0.01)
            worst = min(worst, wall - pose[0] - lookahead - margin)
        assert (worst > 0.0) == keeps, (params.robust_range_bound, worst)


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


def test_the_scan_mode_plans_for_the_chairs_dynamics_against_the_papers_obstacle() -> None:
    # issue 23 item 4: the command limit (the fall-back with actuation_delay, the acceleration
    # and braking limits, docs/BOUND.md) ran in the corridor mode only; with the WHILL
    # Model CR's response (config/whill_model_cr.yaml) and sec. 4.3's obstacle (<= 0.39 m/s)
    # the scan mode, filtering as if the chair followed at once, was caught by the obstacle
    # (30 % stick: 1227 samples inside the margin, min clearance -0.766 m; corridor +0.279 m;
    # at this test's 424x240 and 30 Hz: 819 samples, -0.767 m before, +0.075 m after)
    from pathlib import Path

    import yaml

    from zcbf_assist.params import load_params_file
    from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize
    from zcbf_assist.sim.scenario import parse_scenario

    config_dir = Path(__file__).resolve().parents[1] / 'config'
    paper = yaml.safe_load((config_dir / 'scenarios' / 'paper-4.3.yaml').read_text())
    paper['camera'] = {**paper['camera'], 'width': 424, 'height': 240, 'rate_hz': 30.0}
    scenario = parse_scenario({**paper, 'joystick': [{'from': 0.0, 'u': '30'}]})
    scenario = scenario.with_params(load_params_file(config_dir / 'whill_model_cr.yaml'))
    scenario = scenario.with_params({'assist_node': {'mode': 'scan'}})
    config = LoopConfig.from_config(scenario)
    assert config.assist.mode == 'scan' and config.assist.actuation_delay == 0.1
    summary = summarize(scenario, run_offline(scenario, config), config.assist, 'offline')
    assert summary['violations'] == 0 and summary['min_clearance_m'] > 0.0, summary



@pytest.mark.parametrize('name', ['person-approach', 'paper-4.3'])
def test_the_footprint_meets_a_hazard_coming_at_it_with_the_chairs_own_dynamics(name) -> None:
    # the footprint's eta1 2 /s (the defaults), made for still door frames, let a WHILL Model CR
    # (config/whill_model_cr.yaml: 0.34 m/s^2 into reverse, 0.1 s delay) drive on toward a
    # person walking up at 0.6 m/s until it could no longer back away: 111 samples of body
    # contact, -0.130 m (corridor mode +0.484 m); approach_eta1 meets an approaching hazard
    # with the smaller gain. At 424x240 and 30 Hz
    from pathlib import Path

    import yaml

    from zcbf_assist.params import load_params_file
    from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize
    from zcbf_assist.sim.scenario import parse_scenario

    config_dir = Path(__file__).resolve().parents[1] / 'config'
    data = yaml.safe_load((config_dir / 'scenarios' / f'{name}.yaml').read_text())
    data['camera'] = {**data['camera'], 'width': 424, 'height': 240, 'rate_hz': 30.0}
    scenario = parse_scenario(data)
    scenario = scenario.with_params(load_params_file(config_dir / 'whill_model_cr.yaml'))
    config = LoopConfig.from_config(scenario)
    assert config.assist.body() is not None and config.assist.actuation_delay == 0.1
    summary = summarize(scenario, run_offline(scenario, config), config.assist, 'offline')
    assert summary['body_contact_samples'] == 0, summary
    assert summary['min_body_clearance_m'] > config.assist.footprint_clearance, summary


def test_a_chair_at_rest_before_a_wall_is_not_backed_off_by_dropped_frames() -> None:
    # sensor-dropout (a still wall, 40 % stick, 30 % of the 90 Hz frames lost) with the
    # footprint (the defaults, eta1 2 /s: the command limit, not the filter, brings
    # the chair to rest): it rested where the bound had no room to age, and each run of lost
    # frames backed it off in one step (37 commands down to -0.34 m/s, 16 sign flips); with
    # late_reading_allowance's reserve it stops and stays

    from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize
    from zcbf_assist.sim.scenario import load_scenario

    scenario = load_scenario('sensor-dropout')
    config = LoopConfig.from_config(scenario)
    assert config.assist.mode == 'scan' and config.assist.eta1 == 2.0
    summary = summarize(scenario, run_offline(scenario, config), config.assist, 'offline')
    assert summary['violations'] == 0 and summary['min_clearance_m'] > 0.0, summary
    assert summary['max_reverse_mps'] < 0.01 and summary['command_sign_flips'] == 0, summary
    assert summary['final_position_m'] > 2.0          # it did drive up to the wall


def test_the_1d_loop_measures_the_same_body_in_both_modes() -> None:
    # issue 23 item 6 needs the modes side by side on the same chair: the 1-D clearance is the
    # camera's beyond its 0.3 m margin, which the footprint does not keep; the body figure is
    # the WHILL Model CR's front (0.2925 m ahead of the camera at camera_ahead 0.5 m) to the
    # hazard, whatever the assist protects
    from pathlib import Path

    from zcbf_assist.params import load_params_file
    from zcbf_assist.sim.closed_loop import LoopConfig, run_offline, summarize
    from zcbf_assist.sim.scenario import load_scenario

    config_dir = Path(__file__).resolve().parents[1] / 'config'
    footprint = load_scenario('stationary-stop')
    corridor = footprint.with_params(load_params_file(config_dir / 'corridor.yaml'))
    figures = {}
    for name, scenario in (('corridor', corridor), ('footprint', footprint)):
        config = LoopConfig.from_config(scenario)
        assert config.assist.body_front_ahead == pytest.approx(0.2925)
        figures[name] = summarize(scenario, run_offline(scenario, config), config.assist,
                                  'offline')
    for summary in figures.values():
        assert summary['body_contact_samples'] == 0
        assert summary['min_body_clearance_m'] == pytest.approx(
            summary['min_clearance_m'] + summary['keep_out_m'] - 0.2925, abs=1e-12)
    # each run is judged on what it keeps hazards from: the camera's 0.3 m margin, or the
    # body's front and its 0.05 m clearance (a footprint run was judged on the camera margin
    # it does not use: in the 1-D campaign, whose cases draw margins up to 0.5 m, 19 of 65
    # feasible cases read as violating with the body 0.09-0.17 m off the hazard)
    assert figures['corridor']['keep_out_m'] == 0.3
    assert figures['footprint']['keep_out_m'] == pytest.approx(0.3425)
    # the footprint keeps its clearance around the body itself
    params = LoopConfig.from_config(footprint).assist
    assert figures['footprint']['min_body_clearance_m'] >= params.footprint_clearance


def test_the_1d_ideal_command_keeps_what_the_assist_keeps_hazards_from() -> None:
    # over-braking compares the command with the filter on the true range; with the footprint
    # that filter must keep the body's front and clearance (0.3425 m ahead of the camera), not
    # the camera's 0.3 m margin: at 0.3435 m from a still wall it allowed 6 % forward

    from zcbf_assist.sim.closed_loop import LoopConfig, ideal_command
    from zcbf_assist.sim.scenario import load_scenario

    scenario = load_scenario('stationary-stop')
    assist = LoopConfig.from_config(scenario).assist
    wall = float(scenario.nearest_hazard(np.array([0.0]))[0])
    assert assist.keep_out_ahead == pytest.approx(0.3425)
    record = {'cmd_t': np.array([0.0]), 'truth_t': np.array([0.0, 1.0]),
              'truth_x': np.full(2, wall - assist.keep_out_ahead - 0.001),
              'cmd_u_h': np.array([40.0])}
    _velocity, ideal = ideal_command(scenario, record, assist)
    assert ideal[0] <= 0.0                          # the body's zone is reached: no forward

def test_an_odometry_jump_moves_the_remembered_hazards_with_the_frame() -> None:
    # issue 23 item 4: the memory holds hazards in the odometry frame; odometry that jumps
    # (a reset, a localisation correction: the chair cannot move 1 m in 10 ms) left them
    # where the old frame had them, so a post beside the chair seemed 1 m behind it and a
    # turn on the spot swept the look-ahead point into it. They keep their place relative to
    # the chair across the jump now, and the command names the jump.
    logic = AssistLogic(SCAN)
    bearings = np.linspace(-0.75, 0.75, 1201)           # 1.25 mrad: the post one bin wide
    post = (0.5, 0.75)                        # odometry frame, beside the camera (left)
    t = 0.0
    for k in range(31):                       # drive up from x = -1 m, the post in view
        t, x = k / 30.0, -1.0 + k / 30.0
        logic.on_pose(t, x, 0.0, 0.0, 1.0, 0.0)
        rel = (post[0] - x - SCAN.camera_ahead, post[1])
        bearing, distance = math.atan2(rel[1], rel[0]), math.hypot(*rel)
        ranges = np.full(bearings.size, np.inf)
        if abs(bearing) <= bearings[-1]:
            ranges[np.argmin(np.abs(bearings - bearing))] = distance
        logic.on_scan(t, bearings, ranges, 0.28, 6.0, near=0.2)
    logic.on_pose(t + 0.01, 0.0, 0.0, 0.0, 0.0, 0.0)
    before = logic.scan.memory.points(logic.pose_at(t + 0.01))
    assert len(before) and np.min(np.hypot(*(before - [0.5, 0.75]).T)) < 0.03
    assert logic.odometry_jumps == 0          # driving at 1 m/s with its twist is no jump
    logic.on_pose(t + 0.02, 1.0, 0.0, 0.0, 0.0, 0.0)          # odometry jumps +1 m
    assert logic.odometry_jumps == 1
    logic.on_scan(t + 0.02, bearings, np.full(bearings.size, np.inf), 0.28, 6.0, near=0.2)
    after = logic.scan.memory.points(logic.pose_at(t + 0.02))
    assert np.min(np.hypot(*(after - [0.5, 0.75]).T)) < 0.03      # still beside the chair
    logic.on_joy(t + 0.02, [1.0, 0.0], [])                     # full turn left, on the spot
    command = logic.step(t + 0.02)
    assert command.turn < 0.9                 # the post 0.75 m to the camera's left counts
    assert 'odometry jumped 1.00 m' in command.reason and command.level >= Level.WARN


def test_the_filter_bound_holds_steady_between_scans_and_grows_past_a_late_one() -> None:
    # issue 23 item 3: every range lowered by delta + cbar x age made each barrier a
    # saw-tooth of cbar x the scan period (0.013 m at 30 Hz), which a chair resting at a wall
    # followed back and forth (201 mm of reverse at door-080's far wall with eta1 2 /s). The
    # filter's lowering is held at the age the newest scan will have when the next is due,
    # plus the command's hold (actuation_delay + WATCHDOG_HOLD / rate): steady between scans
    delta, cbar = SCAN.range_error_bound, SCAN.closing_speed_bound
    horizon = SCAN.actuation_delay + WATCHDOG_HOLD / SCAN.rate
    scan = SCAN.scan_assist()
    assert scan.filter_shrink(0.0) == pytest.approx(delta + cbar * horizon)   # no scan yet
    wall = _wall_scan(1.2)
    captures = [0.0, 1 / 30, 3 / 30, 4 / 30]          # every other interval twice as long
    for capture in captures:
        scan.add_scan(capture, (0.0, 0.0, 0.0), BEARINGS, wall, 0.28, 6.0, 1.0)
    latency = 0.02                                     # the newest scan's age at delivery
    first = scan.filter_shrink(captures[-1] + latency)
    expected_age = latency + 2 / 30                    # the longest of the recent intervals
    assert first == pytest.approx(delta + cbar * (expected_age + horizon))
    for age in np.linspace(latency, expected_age, 7):
        assert scan.filter_shrink(captures[-1] + age) == pytest.approx(first)
    # a scan later than expected: the bound follows its true age
    late = expected_age + 0.1
    assert scan.filter_shrink(captures[-1] + late) == pytest.approx(
        delta + cbar * (late + horizon))
    # the command limit's travel is lowered by the same held age (its plan adds the horizon
    # itself): steady between scans, the true age once a scan is late
    for age in np.linspace(latency, expected_age, 7):
        assert scan.held_shrink(captures[-1] + age) == pytest.approx(
            delta + cbar * expected_age)
    assert scan.held_shrink(captures[-1] + late) == pytest.approx(delta + cbar * late)
    # a gap longer than MAX_SCAN_INTERVAL_S is not taken for the rate
    scan.add_scan(5.0, (0.0, 0.0, 0.0), BEARINGS, wall, 0.28, 6.0, 1.0)
    assert scan.scan_interval == pytest.approx(2 / 30)
