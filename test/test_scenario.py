# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Scenario files and the whitelisted expression parser."""

from pathlib import Path
import re

import numpy as np
import pytest
import yaml

from zcbf_assist.sim.expression import ExpressionError, compile_expression
from zcbf_assist.sim.scenario import (
    ScenarioError,
    load_scenario,
    parse_scenario,
    shipped_scenarios,
)

EXPECTED = {'paper-4.3', 'stationary-stop', 'fast-approach', 'appear-from-out-of-range',
            'too-close-start', 'joystick-reversing'}


def test_every_shipped_scenario_loads() -> None:
    assert EXPECTED <= set(shipped_scenarios())
    for name in shipped_scenarios():
        scenario = load_scenario(name)
        assert scenario.name == name
        assert scenario.duration > 0


def test_paper_scenario_is_the_dissertation_obstacle() -> None:
    scenario = load_scenario('paper-4.3')
    t = np.array([0.0, 2.9, 3.0, 9.0, 15.0])
    np.testing.assert_allclose(scenario.obstacle(t),
                               [2.0, 2.0, 2.0, 0.5, 2.0], atol=1e-12)
    assert scenario.joystick(5.0) == 15.0
    assert scenario.observer_z0 == (2.0, 0.0)


@pytest.mark.parametrize('text,t,value', [
    ('1 + 2*3', 0.0, 7.0), ('2**3', 0.0, 8.0), ('-t', 2.0, -2.0), ('sin(pi/2)', 0.0, 1.0),
    ('clip(t, 0, 1)', 5.0, 1.0), ('min(t, 3, 2)', 9.0, 2.0), ('max(1, t)', 4.0, 4.0),
    ('sqrt(abs(-4))', 0.0, 2.0), ('exp(log(3))', 0.0, 3.0), ('inf', 0.0, np.inf), (2.5, 0, 2.5),
])
def test_expression_values(text, t: float, value: float) -> None:
    assert compile_expression(text)(t) == pytest.approx(value)


@pytest.mark.parametrize('text', [
    '__import__("os").system("true")', 'open("/etc/passwd")', 't.__class__', '(1).real',
    'x', 'lambda: 1', '[1, 2]', '{"a": 1}', '1 if t else 2', 't < 1', 'sin(t, t)',
    'sin(x=t)', 'eval("1")', 'exec("1")', 'globals()', '"abc"', 'True', '(' * 300 + ')' * 300,
    'sin(' * 60 + 't' + ')' * 60, '1' * 600, '', 'not t', 't; 1', 'a := 1',
])
def test_hostile_expressions_are_rejected(text: str) -> None:
    with pytest.raises(ExpressionError):
        compile_expression(text)


def test_huge_exponent_is_inf_not_a_hang() -> None:
    assert compile_expression('10**10**10')(0.0) == np.inf


def _base() -> dict:
    return yaml.safe_load((Path(__file__).parents[1] / 'config' / 'scenarios' /
                           'paper-4.3.yaml').read_text())


@pytest.mark.parametrize('mutate,key', [
    (lambda d: d.pop('duration'), 'duration'),
    (lambda d: d.update(duration='long'), 'duration'),
    (lambda d: d.update(duration=-1), 'duration'),
    (lambda d: d.update(obstacle=[]), 'obstacle'),
    (lambda d: d['obstacle'][1].update({'from': 0.0}), 'obstacle[1].from'),
    (lambda d: d['obstacle'][0].update(x='import os'), 'obstacle[0].x'),
    (lambda d: d['joystick'][0].update(u='150'), 'joystick'),
    (lambda d: d['camera'].update(rate_hz=0), 'camera.rate_hz'),
    (lambda d: d['camera'].update(width=10.5), 'camera.width'),
    (lambda d: d['camera'].update(noise='yes'), 'camera.noise'),
    (lambda d: d.update(unknown=1), 'scenario'),
    (lambda d: d['observer'].update(z0=[1.0]), 'observer.z0'),
    (lambda d: d['obstacle'][0].update(x='nan*t'), 'obstacle'),
    (lambda d: d['camera'].update(blackouts=[[2.0, 1.0]]), 'camera.blackouts[0]'),
    (lambda d: d['camera'].update(blackouts=[3.0]), 'camera.blackouts[0]'),
    (lambda d: d['camera'].update(depth_scale=1.5), 'camera.depth_scale'),
    (lambda d: d.update(scene=[{'kind': 'dropoff', 'x': '2', 'dark': 'yes'}]),
     'scene[0].dark'),
    (lambda d: d.update(scene=[{'kind': 'step', 'x': '2', 'dark': True}]), 'scene[0]'),
    (lambda d: d.update(scene=[{'kind': 'step', 'x': '2', 'height': -0.1}]),
     'scene[0].height'),
])
def test_bad_scenarios_name_the_key(mutate, key: str) -> None:
    data = _base()
    mutate(data)
    with pytest.raises(ScenarioError) as error:
        parse_scenario(data)
    assert str(error.value).startswith(key)


def test_unknown_scenario_lists_the_shipped_ones(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match='paper-4.3'):
        load_scenario('no-such-scenario')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('name: [unclosed')
    with pytest.raises(ScenarioError, match='not valid YAML'):
        load_scenario(bad)


def test_yaml_is_loaded_safely(tmp_path: Path) -> None:
    evil = tmp_path / 'evil.yaml'
    evil.write_text('!!python/object/apply:os.system ["true"]\n')
    with pytest.raises(ScenarioError):
        load_scenario(evil)


@pytest.mark.parametrize('params, key', [
    ({'assist_node': {'eta1': -1.0}}, 'params.assist_node.eta1'),
    ({'assist_node': {'bogus': 1}}, 'params.assist_node.bogus'),
    ({'observer_node': {'epsilon': 'fast'}}, 'params.observer_node.epsilon'),
    ({'nodeX': {}}, 'params'),
    ({'assist_node': 3}, 'params.assist_node'),
])
def test_bad_parameter_overrides_name_the_key(params, key) -> None:
    from zcbf_assist.sim.closed_loop import LoopConfig

    data = {'name': 'p', 'duration': 1.0, 'obstacle': [{'from': 0.0, 'x': '2'}],
            'joystick': [{'from': 0.0, 'u': '10'}], 'params': params}
    with pytest.raises(ScenarioError, match=re.escape(key)):
        LoopConfig.from_config(parse_scenario(data))


def test_parameter_overrides_and_latency_apply() -> None:
    from zcbf_assist.sim.closed_loop import LoopConfig

    data = {'name': 'p', 'duration': 1.0, 'obstacle': [{'from': 0.0, 'x': '2'}],
            'joystick': [{'from': 0.0, 'u': '10'}], 'camera': {'latency': 0.03},
            'params': {'assist_node': {'eta1': 2.0}, 'observer_node': {'epsilon': 0.3}}}
    scenario = parse_scenario(data)
    config = LoopConfig.from_config(scenario)
    assert config.assist.eta1 == 2.0 and config.observer.epsilon == 0.3
    assert config.assist.margin == 0.3 and scenario.camera.latency == 0.03
