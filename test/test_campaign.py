# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The randomized campaign: generation, classification against hand-made cases, 500 cases."""

import json
import math

import numpy as np
import pytest
import yaml

from zcbf_assist.cli import main
from zcbf_assist.eval import campaign
from zcbf_assist.sim.closed_loop import LoopConfig
from zcbf_assist.sim.scenario import parse_scenario

CAMPAIGN_N = 500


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
    assert main(['campaign', '--n', str(CAMPAIGN_N), '--seed', '7', '--out', str(out)]) == 0
    return out, json.loads((out / 'campaign.json').read_text()), \
        json.loads((out / 'cases.json').read_text())['cases']


def test_reduced_campaign_keeps_the_feasible_cases_clear(reduced_campaign) -> None:
    out, result, rows = reduced_campaign
    assert result['n'] == CAMPAIGN_N == len(rows)
    assert result['errors'] == []                      # every generated case ran
    feasible, infeasible = result['feasible'], result['infeasible']
    assert feasible['cases'] + infeasible['cases'] == CAMPAIGN_N
    # both classes are populated, so the classification is exercised both ways
    assert feasible['cases'] > CAMPAIGN_N // 2 and infeasible['cases'] > CAMPAIGN_N // 20
    # where keeping clear is physically possible the chair never reaches the obstacle, and
    # it enters the safety margin by less than half the smallest margin drawn
    assert all(r['min_gap_m'] > 0.0 for r in rows if r['feasible'])
    assert feasible['min_gap_minus_margin_m'] > -0.5 * campaign.MARGIN_RANGE[0]
    # every entry into the margin is explained by sensing: no deeper than the largest error of
    # the velocity estimate (4.69) times the longest time one range was held
    for r in rows:
        if r['feasible'] and r['violations']:
            assert 0.0 < r['clearance_loss_m'] <= r['sensing_bound_m'], r['id']
    assert feasible['violations_within_sensing_bound'] == feasible['violations']
    assert feasible['within_sensing']['cases'] > CAMPAIGN_N // 5
    assert result['input_limit_violations'] == 0
    # the infeasible class does lose clearance (it is infeasible for a reason)
    assert infeasible['worst_clearance_loss_m'] > 0.0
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
