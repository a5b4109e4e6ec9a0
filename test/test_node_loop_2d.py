# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The 2-D worlds through assist_node's own logic (sim/closed_loop_2d.py on GraphLogic)."""

import json
import math

import pytest

from zcbf_assist.cli import main
from zcbf_assist.eval.campaign2d import generate_case_2d
from zcbf_assist.sim.closed_loop_2d import Loop2DConfig, Scenario2D, run_2d
from zcbf_assist.sim.scenarios2d import load_scenario_2d, parse_scenario_2d, scenario_dir_2d

SHIPPED_2D = sorted(path.stem for path in scenario_dir_2d().glob('*.yaml'))
#: assist_node's modes
NODE_MODES = ('corridor', 'scan')
#: (world, mode) the mode is known not to keep, and why (docs/TURNING.md): the test asserts
#: that it still does not (strict), so a change that fixes or widens it is seen
KNOWN_LIMITS = {
    ('doorway-turn-after', 'corridor'): 'the corridor mode passes the turn through: the '
                                        'camera swings into the wall beside the door',
    ('parallel-park', 'corridor'): 'the corridor mode checks neither the turn nor the '
                                   "rider's reverse: the chair is backed through the bench",
    # issue 25: reversing is checked only in the scan mode with a rear source (README)
    ('reverse-into-wall', 'corridor'): "nothing senses behind: the rider's reverse passes",
    ('reverse-into-wall', 'scan'): "nothing senses behind: the rider's reverse passes",
    ('reverse-into-wall-rear-lidar', 'corridor'): 'the corridor mode takes no observation '
                                                  "sources: the rider's reverse passes",
    ('reverse-into-wall-rear-camera', 'corridor'): 'the corridor mode takes no observation '
                                                   "sources: the rider's reverse passes",
    ('reverse-out-of-lift', 'corridor'): 'the corridor mode takes no observation sources: '
                                         "the rider's reverse passes",
}


@pytest.mark.slow
@pytest.mark.parametrize('name, mode', [
    pytest.param(name, mode, marks=pytest.mark.xfail(strict=True, reason=KNOWN_LIMITS[name, mode]))
    if (name, mode) in KNOWN_LIMITS else (name, mode)
    for name in SHIPPED_2D for mode in sorted(NODE_MODES)])
def test_the_nodes_logic_keeps_the_margin_in_every_shipped_2d_world(name, mode) -> None:
    # the look-ahead point (the camera) never comes within the margin of a face or a
    # drop-off edge, whatever the node's fail-safes, range bound and seen-free rule do
    summary = run_2d(load_scenario_2d(name), mode)['summary']
    assert summary['violations'] == 0, summary
    assert summary['min_clearance_m'] > 0.0


def test_sim2d_runs_every_mode_and_reports_the_reverse(tmp_path, capsys) -> None:
    assert main(['sim2d', '--scenario', 'turn-away-from-wall', '--out', str(tmp_path)]) == 0
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert set(summary) == {'corridor', 'scan', 'zone-stop'}
    for run in summary.values():
        assert run['violations'] == 0
        assert {'reverse_m', 'failsafe_s', 'seen_free_s'} <= set(run)
    assert 'zone-stop' in capsys.readouterr().out


def _turn_toward_a_dark_drop_off(dark: bool) -> Scenario2D:
    # 1.5 m along an open floor, the floor ending 1.0 m to the left of the path (its lower
    # ground dark: a stairwell, water); stop, turn left on the spot through 90 deg, push on
    return parse_scenario_2d({
        'name': 'turn-toward-a-dark-drop-off', 'duration': 12.0,
        'start': {'x': -2.0, 'y': 0.0, 'theta_deg': 0.0},
        'joystick': [{'from': 0.0, 'v': 0.5, 'omega': 0.0},
                     {'from': 3.0, 'v': 0.0, 'omega': 0.0},
                     {'from': 4.0, 'v': 0.0, 'omega': 0.5},
                     {'from': 4.0 + math.pi, 'v': 0.5, 'omega': 0.0}],
        'world': {'room': 6.0, 'dropoffs': [{'from': [-3.0, 1.0], 'to': [3.0, 1.0],
                                             'depth': 0.5, 'dark': dark}]}})


@pytest.mark.slow
@pytest.mark.parametrize('mode', sorted(NODE_MODES))
def test_a_turn_toward_a_dark_drop_off_beside_the_path_stops_before_it(mode) -> None:
    # issue 27: the seen-free floor's end was one number along the travel; after the turn
    # every frame saw no floor (dark) and the end seen along the old heading stayed: the
    # chair drove 0.85 m over the edge in both modes. Judged for its own heading the turned
    # frame vouches nothing ahead: the chair stops after the turn, the margin kept
    dark = run_2d(_turn_toward_a_dark_drop_off(True), mode)['summary']
    assert dark['violations'] == 0, dark
    assert dark['seen_free_s'] > 1.0              # the seen-free rule held it, not the range
    # with the lower ground visible the range sees the edge: the margin kept as well
    visible = run_2d(_turn_toward_a_dark_drop_off(False), mode)['summary']
    assert visible['violations'] == 0, visible


def test_a_recorded_2d_run_replays_through_the_nodes_logic(tmp_path, capsys) -> None:
    # issue 23 item 1: `sim2d --record` (and `sim --scenario <2-D world> --record`) wrote no
    # bag; now each node mode's run is a bag of the live topics, and the offline replay
    # reproduces every output: the commands exactly, the rest to float rounding (the heading
    # goes through the Odometry quaternion)
    from zcbf_assist.bag.replay import replay_offline

    out = tmp_path / 'run'
    assert main(['sim', '--scenario', 'turn-away-from-wall', '--record', '--out', str(out)]) == 0
    assert 'bag (scan)' in capsys.readouterr().out
    for mode in NODE_MODES:
        replay = replay_offline(out / f'bag-{mode}', tmp_path / f'replay-{mode}')
        assert replay['ok'], replay
        assert replay['inputs']['/whill/odom'] == 701 and replay['inputs']['/joy'] == 350
        for topic, check in replay['deviation'].items():
            assert check['max_abs'] <= 1e-12, (topic, check)
        for topic in ('/whill/controller/joy', '/zcbf/obstacle_range', '/zcbf/hazard_scan'):
            assert replay['deviation'][topic]['max_abs'] == 0.0, topic
    assert not (out / 'bag-zone-stop').exists()      # the baseline publishes no command
    assert main(['sim2d', '--scenario', 'turn-away-from-wall', '--record', '--out',
                 str(out)]) == 2                     # the bags are there: refused, not mixed
    assert 'already exist' in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize('name', ['doorway-turn-after', 'turn-away-from-wall-parked',
                                  'turn-toward-wall-beside', 'long-wait-beside-post',
                                  'turn-toward-low-box', 'lift-drive-in', 'lift-turn-on-spot',
                                  'parallel-park',
                                  pytest.param('post-behind-at-start', marks=pytest.mark.xfail(
                                      strict=True, reason='what the camera never saw (a post '
                                      'behind the chair at start-up) is not kept clear: the '
                                      'README limit; a rear source (issue 25) would fix it'))])
def test_with_the_footprint_the_body_keeps_its_clearance_while_turning(name) -> None:
    # issue 23 item 2: the defaults (the WHILL outline, 0.05 m clearance): the body,
    # not only the camera, stays beyond the clearance less the range error bound (0.03 m)
    # while the rider turns on the spot or hard beside a wall, a door frame, a post or a box;
    # item 8: asks for a turn on the spot inside a 1.1 x 1.4 m lift, driven into or switched
    # on inside it (no turn fits: it is stopped; the corridor mode reverses 0.84 m out through
    # the door and its body meets the door frame), and reverses turning toward a bench it
    # passed (the point barrier puts the rear corner into it: 325 steps of contact)
    config = Loop2DConfig()
    assert config.assist.body() is not None and config.assist.footprint_clearance == 0.05
    summary = run_2d(load_scenario_2d(name), 'scan', config)['summary']
    assert summary['violations'] == 0, summary
    assert summary['body_contact_steps'] == 0, summary
    assert summary['min_body_clearance_m'] > 0.05 - 0.03, summary


@pytest.mark.slow
@pytest.mark.parametrize('case_id', [6085, 6637])
@pytest.mark.parametrize('sources', [
    pytest.param('camera', marks=pytest.mark.xfail(
        strict=True, reason='what the camera never saw is not kept clear: the face of a box '
        'beside a turn, outside the 87 deg view (6085) or beyond a remembered corner (6637); '
        "no seen-free region for the body's sweep (README limit, docs/TURNING.md)")),
    'camera+lidar', 'camera+ultrasonics'])
def test_a_box_beside_a_turn_that_the_camera_never_saw_is_kept_clear_by_a_side_source(
        case_id, sources) -> None:
    # the two body contacts of the n = 10,000 2-D campaign's still worlds (seed 0): a box on
    # the inside of a left turn whose face toward the chair the front camera never saw; the
    # same world and rider with a 2-D lidar or the ultrasonic ring (the campaign's source
    # sets) keeps the body clear, the camera alone does not (0.13 m into the box)
    scenario = parse_scenario_2d(generate_case_2d(case_id, 0, (sources,)))
    summary = run_2d(scenario, 'scan', Loop2DConfig())['summary']
    assert summary['body_contact_steps'] == 0, summary
    assert summary['min_body_clearance_m'] > 0.05 - 0.03, summary


def _riders_own_pass_time(scenario: Scenario2D) -> float:
    """Return when the rider alone (no assist) gets the camera across the pass line [s]."""
    from zcbf_assist.core.unicycle import unicycle_step
    from zcbf_assist.sim.closed_loop_2d import STEP_S

    pose, lookahead = scenario.start, Loop2DConfig().lookahead
    for k in range(int(round(scenario.duration / STEP_S)) + 1):
        t = k * STEP_S
        eye_x = pose[0] + lookahead * math.cos(pose[2])
        eye_y = pose[1] + lookahead * math.sin(pose[2])
        if (scenario.pass_x is not None and eye_x >= scenario.pass_x) or \
                (scenario.pass_y is not None and eye_y >= scenario.pass_y):
            return t
        # the first Joy arrives one step in, as in run_2d
        v, omega = scenario.joystick(t) if k else (0.0, 0.0)
        pose = unicycle_step(pose, v, omega, STEP_S)
    raise AssertionError(f'{scenario.name}: the rider alone never passes')


@pytest.mark.slow
@pytest.mark.parametrize('name, duration, slower', [
    ('door-080', 9.0, 2.0), ('door-080-askew', 9.0, 2.0), ('doorway', 9.0, 2.0),
    ('table-legs', 6.0, 2.0), ('corridor-120', 7.0, 1.0 / 0.6)])
def test_with_the_footprint_the_chair_passes_narrow_doors_at_walking_pace(
        name, duration, slower) -> None:
    # issue 23 item 3: the defaults (eta1 2 /s: the speed-dependent margin, a filter
    # bound steady between scans, the rest at still hazards) passes a 0.80 m door, square and
    # 15 deg askew, the 0.9 m door 20 deg askew and the 0.9 m gap between two tables on
    # 2.5 cm legs within 2x the rider's own time, and the 1.2 m corridor at >= 60 % of the
    # rider's pace, with the body beyond its clearance less
    # the range error bound; resting at the wall beyond, it does not back off (the saw-tooth
    # of the old bound: 201 mm at door-080). Before: door-080 and doorway never passed
    import dataclasses

    config = Loop2DConfig()
    scenario = dataclasses.replace(load_scenario_2d(name), duration=duration)
    summary = run_2d(scenario, 'scan', config)['summary']
    assert summary['body_contact_steps'] == 0, summary
    assert summary['min_body_clearance_m'] > 0.05 - 0.03, summary
    assert summary['pass_time_s'] is not None, summary
    assert summary['pass_time_s'] <= slower * _riders_own_pass_time(scenario), summary
    assert summary['reverse_m'] < 0.01, summary


def test_sim2d_takes_a_params_file_and_names_a_bad_key(tmp_path, capsys) -> None:
    bad = tmp_path / 'bad.yaml'
    bad.write_text('assist_node:\n  ros__parameters:\n    footprint: "[[1, 1], [2, 1], [2, 2]]"\n')
    assert main(['sim2d', '--scenario', 'turn-away-from-wall', '--mode', 'scan', '--params',
                 str(bad), '--out', str(tmp_path / 'out')]) == 2
    error = capsys.readouterr().err
    assert 'footprint' in error and 'base_link' in error
