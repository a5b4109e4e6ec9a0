# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""A chair that brakes faster than it reverses (the WHILL Model CR's factory profile).

The range bound's fall-back is "back off at closing_speed_bound": the chair first brakes its
forward motion, then accelerates backward. A WHILL brakes at 1.25 m/s^2 and reverses at 0.34
(config/whill_model_cr.yaml). Taking the slower rate for both capped a full stick with nothing
in view at 72 % (issue 22); the two rates are the chair's and the bound's, analytic and in the
closed loop.
"""

import numpy as np
import pytest
import yaml

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.range_bound import ChairMotionBound, ChairResponse, stop_need
from zcbf_assist.core.whill_sim import WhillSimLogic, WhillSimParams
from zcbf_assist.interfaces import config_dir
from zcbf_assist.sim.closed_loop import LoopConfig, command_sign_flips, run_offline, summarize
from zcbf_assist.sim.scenario import parse_scenario

WHILL = ChairResponse(delay=0.1, acceleration=0.34, braking=1.25)


def test_the_stop_need_brakes_then_reverses() -> None:
    # from 1.25 m/s to -0.4 m/s against a hazard closing at 0.4 m/s: the gap shrinks by the
    # integral of (v + 0.4): ((1.65^2 - 0.4^2) / (2 x 1.25)) braking, (0.4^2 / (2 x 0.34))
    # reversing
    expected = (1.65 ** 2 - 0.4 ** 2) / 2.5 + 0.4 ** 2 / 0.68
    assert stop_need(1.25, 0.4, WHILL) == pytest.approx(expected)
    # one rate (braking 0): (v + c)^2 / (2 a), the rule before
    one = ChairResponse(0.1, 0.34)
    assert stop_need(1.25, 0.4, one) == pytest.approx(1.65 ** 2 / 0.68)
    # already reversing at -0.2: only the rest of the reverse at 0.34
    assert stop_need(-0.2, 0.4, WHILL) == pytest.approx(0.2 ** 2 / 0.68)
    assert stop_need(1.0, 0.4, ChairResponse()) == 0.0         # eq. (4.76): at once


def test_the_bound_brakes_forward_motion_at_the_braking_rate() -> None:
    # 1 m/s, then -0.4 from t = 1: after the 0.1 s delay the chair brakes at 1.25 m/s^2 to 0
    # (0.8 s, 0.4 m) and reverses at 0.34 m/s^2 (0.4 m/s after 1.18 s, -0.235 m)
    bound = ChairMotionBound(WHILL)
    bound.advance(0.0)
    bound.record(0.0, 1.0)
    bound.advance(1.0)
    bound.record(1.0, -0.4)
    bound.advance(5.0)
    braking = 1.0 ** 2 / 2.5
    reverse = 0.4 ** 2 / 0.68
    expected = 1.0 + 0.1 + braking - reverse - 0.4 * (5.0 - 1.1 - 0.8 - 0.4 / 0.34)
    assert bound.displacement(0.0, 5.0) == pytest.approx(expected)
    assert bound.velocity == pytest.approx(-0.4)


def test_the_fall_back_need_of_a_steady_command_is_the_delay_and_the_stop() -> None:
    bound = ChairMotionBound(WHILL)
    bound.advance(0.0)
    bound.record(0.0, 1.0)
    bound.advance(2.0)
    hold = 0.01
    need = bound.fallback_need(2.0, 1.0, hold, 0.4)
    assert need == pytest.approx((1.0 + 0.4) * (0.1 + hold) + stop_need(1.0, 0.4, WHILL))


def test_a_negative_braking_limit_is_refused_by_name() -> None:
    with pytest.raises(ParameterError, match='chair_braking_limit'):
        ChairResponse(0.1, 0.34, -1.0)
    with pytest.raises(ParameterError, match='chair_braking_limit'):
        AssistParams(chair_braking_limit=-1.0)


def test_the_simulated_whill_brakes_then_reverses_at_its_two_rates() -> None:
    chair = WhillSimLogic(WhillSimParams(acceleration_limit=0.34, braking_limit=1.25))
    chair.velocity = 1.0
    chair.on_joy(0.0, [0.0, -0.32])                  # -32 % = -0.4 m/s
    chair.step(0.4, 0.4)
    assert chair.velocity == pytest.approx(1.0 - 1.25 * 0.4)
    assert chair.position == pytest.approx(0.4 * (1.0 + 0.5) / 2)
    chair.step(1.0, 0.6)                              # 0 at 0.8 s, then reversing at 0.34
    assert chair.velocity == pytest.approx(-0.34 * 0.2)
    assert chair.position == pytest.approx(1.0 ** 2 / 2.5 - 0.5 * 0.34 * 0.2 ** 2)
    # speeding up forward stays at acceleration_limit
    start = WhillSimLogic(WhillSimParams(acceleration_limit=0.34, braking_limit=1.25))
    start.on_joy(0.0, [0.0, 1.0])
    start.step(1.0, 1.0)
    assert start.velocity == pytest.approx(0.34)


def _whill_params() -> dict:
    data = yaml.safe_load((config_dir() / 'whill_model_cr.yaml').read_text())
    return {node: dict(values['ros__parameters']) for node, values in data.items()}


def test_the_whill_config_passes_a_full_stick_with_nothing_in_view() -> None:
    # issue 22: with one rate (0.34) the command was capped at 71.7 %; the shipped WHILL
    # config now reaches the rider's 100 % within 3 s
    params = _whill_params()
    assert params['assist_node']['chair_braking_limit'] == 1.25
    scenario = parse_scenario({
        'name': 'open-space', 'duration': 4.0, 'obstacle': [{'from': 0.0, 'x': 'inf'}],
        'joystick': [{'from': 0.0, 'u': '100'}], 'params': params})
    config = LoopConfig.from_config(scenario)
    record = run_offline(scenario, config)
    total, t = record['cmd_total'], record['cmd_t']
    assert max(total[(t >= 0.0) & (t <= 3.0)]) >= 95.0
    assert min(total[t >= 3.0]) >= 95.0
    summary = summarize(scenario, record, config.assist, 'offline')
    assert summary['violations'] == 0


def test_the_whill_config_keeps_the_margin_before_a_still_wall() -> None:
    params = _whill_params()
    scenario = parse_scenario({
        'name': 'wall', 'duration': 12.0, 'obstacle': [{'from': 0.0, 'x': '4.0'}],
        'joystick': [{'from': 0.0, 'u': '100'}], 'params': params})
    config = LoopConfig.from_config(scenario)
    record = run_offline(scenario, config)
    summary = summarize(scenario, record, config.assist, 'offline')
    assert summary['violations'] == 0 and 0.0 < summary['min_h'] < 1.0     # it docks
    # docked at the range bound's standoff, the command never chatters forward and back
    assert summary['command_sign_flips'] == 0
    assert command_sign_flips(np.array([3.0, -0.5, 0.4, -2.0, 2.0])) == 2


def test_the_shipped_scenarios_report_their_command_reversals() -> None:
    scenario = parse_scenario({
        'name': 'rider-reverses', 'duration': 3.0, 'obstacle': [{'from': 0.0, 'x': 'inf'}],
        'joystick': [{'from': 0.0, 'u': '50'}, {'from': 1.0, 'u': '-50'},
                     {'from': 2.0, 'u': '50'}]})
    config = LoopConfig.from_config(scenario)
    summary = summarize(scenario, run_offline(scenario, config), config.assist, 'offline')
    assert summary['command_sign_flips'] == 2           # the rider's own, counted as well
