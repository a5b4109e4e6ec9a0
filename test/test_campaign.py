# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The randomized campaign: generation, classification against hand-made cases, 250 cases.

The full campaigns are commands (docs/TOOLS.md); 250 keeps every class and family populated
(seed 7: 99 feasible, 151 infeasible, each family at least 20 cases).
"""

import json
import math

import numpy as np
import pytest
import yaml

from zcbf_assist.cli import main
from zcbf_assist.eval import campaign
from zcbf_assist.sim.closed_loop import LoopConfig, run_offline
from zcbf_assist.sim.scenario import parse_scenario

CAMPAIGN_N = 250


def _scenario(obstacle, joystick='20', limit=100.0, margin=0.3):
    return parse_scenario({
        'name': 'hand', 'duration': 10.0, 'obstacle': obstacle,
        'joystick': [{'from': 0.0, 'u': joystick}],
        'params': {'assist_node': {'input_limit': limit, 'margin': margin}}})


@pytest.mark.parametrize('obstacle, limit, feasible, word', [
    ([{'from': 0.0, 'x': '3 - 1.0*t'}], 100.0, True, 'reverse'),       # 1.0 < 1.25 m/s
    ([{'from': 0.0, 'x': '3 - 1.5*t'}], 100.0, False, 'closes'),       # 1.5 > 1.25 m/s
    ([{'from': 0.0, 'x': '3 - 1.0*t'}], 60.0, False, 'closes'),        # 1.0 > 0.75 m/s
    ([{'from': 0.0, 'x': '0.25'}], 100.0, False, 'margin'),            # starts inside
    ([{'from': 0.0, 'x': 'inf'}, {'from': 2.0, 'x': '0.5'}], 100.0, False, 'margin'),
    ([{'from': 0.0, 'x': 'inf'}, {'from': 2.0, 'x': '2.0'}], 100.0, True, 'reverse'),
    ([{'from': 0.0, 'x': '2 + 0.5*cos(2*pi/4*t)'}], 100.0, True, 'reverse'),   # 0.79 m/s
    ([{'from': 0.0, 'x': '2 + 1.0*cos(2*pi/4*t)'}], 100.0, False, 'closes'),   # 1.57 m/s
])
def test_classification_of_hand_made_cases(obstacle, limit, feasible, word) -> None:
    # appearing at t = 2 s with u_h = 20 % the chair may be 2 * 0.25 = 0.5 m ahead: 0.5 m
    # appears at the chair, 2.0 m appears 1.5 m ahead
    scenario = _scenario(obstacle, limit=limit)
    verdict = campaign.classify(scenario, LoopConfig.from_config(scenario))
    assert verdict.feasible is feasible
    assert word in verdict.reason
    assert verdict.reverse_speed == pytest.approx(limit / 80.0)


@pytest.mark.parametrize('obstacle, joystick, feasible, word', [
    ([{'from': 0.0, 'x': '3 - 0.35*t'}], '20', True, 'within'),         # 0.35 <= 0.4 m/s
    ([{'from': 0.0, 'x': '3 - 0.5*t'}], '20', False, 'closes'),         # 0.5 > 0.4 m/s
    # closing at 1 m/s only while 5 m away (beyond the 3 m range), then still: feasible
    ([{'from': 0.0, 'x': '5 - 1.0*t'}, {'from': 1.0, 'x': '4'}], '0', True, 'within'),
    ([{'from': 0.0, 'x': '0.25'}], '20', False, 'room'),                 # starts inside
    # appears inside the margin ahead of where the chair can be at 2 s (0.5 m)
    ([{'from': 0.0, 'x': 'inf'}, {'from': 2.0, 'x': '0.5 + 0.29'}], '20', False, 'room'),
    ([{'from': 0.0, 'x': 'inf'}, {'from': 2.0, 'x': '2.0'}], '20', True, 'within'),
])
def test_sound_classification_of_hand_made_cases(obstacle, joystick, feasible, word) -> None:
    scenario = _scenario(obstacle, joystick=joystick)
    verdict = campaign.classify_sound(scenario, LoopConfig.from_config(scenario))
    assert verdict.feasible is feasible, verdict
    assert word in verdict.reason
    assert verdict.closing_speed_bound == pytest.approx(0.4)


def test_sound_classification_counts_the_detection_window_and_the_stop() -> None:
    # appearing 0.2 m beyond the margin ahead of a chair at 20 % (0.25 m/s): a frame every
    # 1/30 s with 0.05 s latency leaves room for an ideal chair, not for one that needs 0.3 s
    # and 0.5 m/s^2 to reach -0.4 m/s
    obstacle = [{'from': 0.0, 'x': 'inf'}, {'from': 2.0, 'x': '0.5 + 0.3 + 0.2'}]
    case = {'name': 'hand', 'duration': 6.0, 'obstacle': obstacle,
            'joystick': [{'from': 0.0, 'u': '20'}],
            'camera': {'rate_hz': 30.0, 'latency': 0.05}}
    ideal = parse_scenario(case)
    verdict = campaign.classify_sound(ideal, LoopConfig.from_config(ideal))
    assert verdict.feasible and 0.0 < verdict.detection_window_s <= 1 / 30 + 0.05 + 1e-6
    case['params'] = {'whill_sim_node': {'acceleration_limit': 0.5, 'actuation_delay': 0.3}}
    slow = parse_scenario(case)
    assert not campaign.classify_sound(slow, LoopConfig.from_config(slow)).feasible


def test_the_stop_is_sized_from_the_chairs_real_speed() -> None:
    # a chair limited to 0.3 m/s^2 under full stick has reached 0.3 m/s and 0.15 m at 1 s,
    # where an obstacle appears 1.85 m ahead of its start: room to stop from 0.3 m/s; sized
    # from the joystick's 1.25 m/s and 1.25 m it was infeasible (issue 22, finding 9)
    case = {'name': 'hand', 'duration': 4.0, 'joystick': [{'from': 0.0, 'u': '100'}],
            'obstacle': [{'from': 0.0, 'x': 'inf'}, {'from': 1.0, 'x': '1.85'}],
            'camera': {'rate_hz': 30.0},
            'params': {'whill_sim_node': {'acceleration_limit': 0.3},
                       'assist_node': {'chair_acceleration_limit': 0.3}}}
    scenario = parse_scenario(case)
    config = LoopConfig.from_config(scenario)
    t = np.arange(0.0, 2.0, 1e-3)
    x_max, speed = campaign.chair_bound(scenario, config, t)
    assert speed[1000] == pytest.approx(0.3, abs=1e-3)
    assert x_max[1000] == pytest.approx(0.15, abs=1e-3)
    verdict = campaign.classify_sound(scenario, config)
    assert verdict.feasible, verdict


def test_a_camera_silent_past_the_dead_camera_rule_while_the_hazard_closes_is_outside() -> None:
    # no frame for 1.5 s while the obstacle walks up at 0.3 m/s: the dead-camera rule stops
    # the chair (it does not back off blind), so the case is outside the claim; 0.8 s is not
    def scenario(blackout):
        return parse_scenario({
            'name': 'hand', 'duration': 6.0, 'joystick': [{'from': 0.0, 'u': '20'}],
            'obstacle': [{'from': 0.0, 'x': '4 - 0.3*t'}],
            'camera': {'rate_hz': 30.0, 'width': 212, 'height': 120, 'blackouts': [blackout]}})
    long, short = scenario([2.0, 3.5]), scenario([2.0, 2.8])
    verdict = campaign.classify_sound(long, LoopConfig.from_config(long))
    assert not verdict.feasible and 'no delivery for 1.5' in verdict.reason
    assert campaign.classify_sound(short, LoopConfig.from_config(short)).feasible
    record = run_offline(long, LoopConfig.from_config(long))
    stamps = record['frame_t']
    assert not np.any((stamps >= 2.0) & (stamps < 3.5))     # nothing captured in it
    assert np.any(stamps >= 3.5) and np.any(stamps < 2.0)


@pytest.mark.parametrize('scale, beyond', [(1.05, True), (1.0, False)])
def test_a_reading_beyond_delta_is_outside_the_claim(scale, beyond) -> None:
    # a depth unit 5 % long reads a board 2.5 m ahead about 0.06 m beyond the truth, twice
    # delta: (A2) of docs/BOUND.md fails, and the campaign says so per case
    case = {'name': 'hand', 'duration': 6.0, 'joystick': [{'from': 0.0, 'u': '60'}],
            'obstacle': [{'from': 0.0, 'x': '2.5'}],
            'camera': {'rate_hz': 30.0, 'width': 212, 'height': 120, 'depth_scale': scale}}
    scenario = parse_scenario(case)
    config = LoopConfig.from_config(scenario)
    overread = campaign.reading_overread(scenario, run_offline(scenario, config), config)
    assert (overread > config.assist.range_error_bound) is beyond, overread


def test_a_dark_drop_off_is_no_overread_the_floor_seen_free_ends_before_it() -> None:
    # the range reads +Inf over a dark stairwell; what the assist takes as clear is the
    # floor seen free, which ends before the edge: within (A2), and the chair stops short
    case = {'name': 'hand', 'duration': 8.0, 'joystick': [{'from': 0.0, 'u': '100'}],
            'obstacle': [{'from': 0.0, 'x': '3.6'}],
            'scene': [{'kind': 'dropoff', 'x': '3.0', 'depth': 0.5, 'dark': True}],
            'camera': {'rate_hz': 30.0, 'width': 212, 'height': 120}}
    scenario = parse_scenario(case)
    config = LoopConfig.from_config(scenario)
    record = run_offline(scenario, config)
    assert np.any(np.isposinf(record['frame_range']))
    assert campaign.reading_overread(scenario, record, config) <= \
        config.assist.range_error_bound
    gap, _ = campaign.contact_figures(record)
    assert gap >= config.assist.margin


def test_the_families_are_drawn_from_a_stream_of_their_own() -> None:
    cases = [campaign.generate_case(i, 0) for i in range(200)]
    families = [c['description'].split('family ')[1].split(',')[0] for c in cases]
    assert set(families) == {'none', *campaign.FAMILIES}
    assert 0.25 < 1 - families.count('none') / 200 < 0.55
    for case, family in zip(cases, families):
        scene = case.get('scene', [])
        if family == 'step':
            assert any(item['kind'] == 'step' for item in scene)
        if family == 'dark-dropoff':
            assert any(item.get('dark') for item in scene)
        if family == 'dropout-burst':
            assert case['camera']['blackouts']
        if family == 'reading-error':
            assert case['camera']['depth_scale'] != 1.0
        parse_scenario(case)


def test_classified_closing_speed_and_acceleration_are_the_analytic_ones() -> None:
    scenario = _scenario([{'from': 0.0, 'x': '2 + 0.5*cos(2*pi/4*t)'}])
    config = LoopConfig.from_config(scenario)
    verdict = campaign.classify(scenario, config)
    omega = 2 * math.pi / 4
    assert verdict.max_closing_speed == pytest.approx(0.5 * omega, rel=1e-3)
    assert verdict.max_closing_acceleration == pytest.approx(0.5 * omega**2, rel=1e-2)
    lag = 0.5 * omega**2 * config.observer.epsilon * config.observer.alpha1 / \
        config.observer.alpha2
    assert verdict.observer_lag == pytest.approx(lag, rel=1e-2)
    # 0.79 m/s + 0.93 m/s of lag > 1.25 m/s: feasible, but beyond what (4.69) tracks
    assert verdict.feasible and not verdict.within_sensing


@pytest.mark.parametrize('case_id', range(0, 60, 7))
def test_generated_cases_are_valid_and_reproducible(case_id) -> None:
    case = campaign.generate_case(case_id, 3)
    assert case == campaign.generate_case(case_id, 3)
    assert case != campaign.generate_case(case_id, 4)
    scenario = parse_scenario(yaml.safe_load(campaign.case_yaml(case_id, 3)))
    config = LoopConfig.from_config(scenario)          # every override is a valid parameter
    assert campaign.MARGIN_RANGE[0] <= config.assist.margin <= campaign.MARGIN_RANGE[1]
    assert campaign.EPSILON_RANGE[0] <= config.observer.epsilon <= campaign.EPSILON_RANGE[1]
    assert scenario.camera.rate_hz in campaign.CAMERA_RATES_HZ
    assert 0.0 <= scenario.camera.dropout <= 0.3 and 0.0 <= scenario.camera.latency <= 0.05
    t = np.linspace(0.0, scenario.duration, 501)
    assert np.all(np.abs(scenario.joystick(t)) <= 100.0)


@pytest.fixture(scope='module')
def reduced_campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp('campaign')
    # in this process: make test runs the files on a process per core already
    assert main(['campaign', '--n', str(CAMPAIGN_N), '--seed', '7', '--workers', '1',
                 '--out', str(out)]) == 0
    return out, json.loads((out / 'campaign.json').read_text()), \
        json.loads((out / 'cases.json').read_text())['cases']


def test_reduced_campaign_keeps_the_feasible_cases_clear(reduced_campaign) -> None:
    out, result, rows = reduced_campaign
    assert result['n'] == CAMPAIGN_N == len(rows)
    assert result['errors'] == []                      # every generated case ran
    feasible, infeasible = result['feasible'], result['infeasible']
    assert feasible['cases'] + infeasible['cases'] == CAMPAIGN_N
    # both classes are populated, so the classification is exercised both ways
    assert feasible['cases'] > CAMPAIGN_N // 5 and infeasible['cases'] > CAMPAIGN_N // 20
    # where the sound classifier says keeping clear is possible under sensing, the chair never
    # enters the margin (docs/BOUND.md), ideal and acceleration-limited chairs alike
    assert feasible['violations'] == 0 and feasible['min_h'] > 0.0
    assert all(r['violations'] == 0 for r in rows if r['feasible'])
    assert result['chairs']['limited']['cases'] > CAMPAIGN_N // 10
    # issue 22's families are run and classified; a case that reads beyond delta is not
    # counted feasible, whatever its outcome
    for family in campaign.FAMILIES:
        assert result['families'][family]['cases'] > CAMPAIGN_N // 40, family
    assert all(r['within_delta'] for r in rows if r['feasible'])
    assert result['beyond_delta']['max_overread_within_delta_m'] <= 0.03
    assert result['input_limit_violations'] == 0
    # the assist never backs the chair off faster than max_assist_reverse (0.4 m/s)
    assert result['max_assist_reverse_mps'] <= 0.4 + 1e-9
    # the earlier classes stay as a column
    assert result['input_limit_classes']['cases'] == CAMPAIGN_N
    # the infeasible class does lose clearance (it is infeasible for a reason); a contact is a
    # gap of 0, never more loss than the margin, and tells its closing speed
    assert infeasible['worst_clearance_loss_m'] > 0.0
    assert all(r['clearance_loss_m'] <= r['margin'] + 1e-12 for r in rows)
    touched = [r for r in rows if r['min_gap_m'] <= 0.0]
    assert all(r['contact_speed_mps'] > 0.0 for r in touched)
    assert all(r['contact_speed_mps'] is None for r in rows if r['min_gap_m'] > 0.0)
    assert [w['min_h'] for w in result['worst']] == sorted(w['min_h'] for w in result['worst'])
    assert (out / 'campaign.png').stat().st_size > 10_000


def test_replay_case_reruns_the_same_case(reduced_campaign, tmp_path) -> None:
    _out, result, rows = reduced_campaign
    worst = result['worst'][0]
    assert main(['campaign', '--replay-case', str(worst['id']), '--seed', '7',
                 '--out', str(tmp_path)]) == 0
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['min_h'] == pytest.approx(worst['min_h'], abs=1e-12)
    row = next(r for r in rows if r['id'] == worst['id'])
    assert summary['feasible'] is row['feasible']
    assert (tmp_path / f'case-7-{worst["id"]}.yaml').is_file()
    assert (tmp_path / 'closed_loop.png').is_file()


def test_the_same_seed_gives_the_same_campaign_in_process_and_on_a_local_cluster() -> None:
    alone = campaign.run_campaign(6, 11, workers=1)
    cluster = campaign.run_campaign(6, 11, workers=2)
    assert json.dumps(campaign.report(alone, 6, 11), sort_keys=True) == \
        json.dumps(campaign.report(cluster, 6, 11), sort_keys=True)
    assert json.dumps(alone, sort_keys=True) == json.dumps(cluster, sort_keys=True)


def test_a_contact_is_a_gap_of_zero_with_its_closing_speed() -> None:
    # the hazard closes at 1.5 m/s on a chair backing off at 0.4 m/s; 10 ms samples: the
    # sample after the contact lies 11 mm beyond it (the 1-D sim lets it pass through)
    t = np.array([0.0, 0.01, 0.02, 0.03])
    x = -0.4 * t
    x_o = 0.0265 - 1.5 * t
    record = {'truth_t': t, 'truth_x': x, 'truth_x_o': x_o, 'truth_v': np.full(4, -0.4)}
    gap, speed = campaign.contact_figures(record)
    assert gap == 0.0 and speed == pytest.approx(1.1)
    record['truth_x_o'] = x_o + 1.0
    gap, speed = campaign.contact_figures(record)
    assert gap == pytest.approx(1.0265 - 1.1 * 0.03) and speed is None


def test_a_replayed_case_runs_with_the_campaigns_params(tmp_path) -> None:
    # `campaign --params FILE --replay-case ID` replayed the case without FILE: the written
    # YAML lacked the --params, so it did not run what the campaign ran (case 4 with the
    # footprint: min_h -0.079 m in the campaign, +0.184 m replayed in the corridor mode)
    from zcbf_assist.interfaces import config_dir

    params = config_dir() / 'corridor.yaml'
    assert main(['campaign', '--seed', '0', '--params', str(params), '--replay-case', '4',
                 '--out', str(tmp_path)]) == 0
    assist = yaml.safe_load((tmp_path / 'case-0-4.yaml').read_text())['params']['assist_node']
    assert assist['mode'] == 'corridor' and assist['docking_error_weight'] == 0.05
    assert yaml.safe_load(campaign.case_yaml(4, 0))['params']['assist_node'].get('mode') \
        is None


def test_the_footprint_backs_off_a_board_coming_at_it_through_a_blackout() -> None:
    # case 139: a board comes at the chair at 0.37 m/s while no frame arrives for 0.9 s
    # (camera.blackouts). The corridor mode's bound backs the chair off blind for up to
    # BOUND_MAX_AGE_S; the scan mode's fail-safe dropped its command limit, so the chair
    # stood and the board ran 0.185 m into the body (991 samples of contact)
    # the footprint at config/footprint.yaml's eta1 2 /s (now the defaults' own; the case
    # draws eta1 otherwise)
    row = campaign.run_case(campaign.case_with(139, 0, {'assist_node': {'eta1': 2.0}}))
    assert row['feasible'] and row['min_body_clearance_m'] > 0.05, row['min_body_clearance_m']
