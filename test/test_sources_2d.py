# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The 2-D loop with the chair's other sensors (issue 25 item 4 and its Done-when)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from zcbf_assist.core.sources import SourceParams
from zcbf_assist.interfaces import config_dir
from zcbf_assist.sim.closed_loop_2d import Loop2DConfig, run_2d
from zcbf_assist.sim.scenario import ScenarioError
from zcbf_assist.sim.scenarios2d import load_scenario_2d, parse_scenario_2d
from zcbf_assist.sim.sensors2d import SimSource, cast, render
from zcbf_assist.sim.world2d import Face, World

pytestmark = pytest.mark.unit

POINT = config_dir() / 'point.yaml'


def test_a_lidar_sees_the_faces_at_its_height_only() -> None:
    # a wall 2 m ahead, a table top (0.68-0.72 m) 1 m ahead: a lidar at 0.2 m sees the wall
    world = World((Face(2.0, -1.0, 2.0, 1.0, 0.0, 1.8), Face(1.0, -0.5, 1.0, 0.5, 0.68, 0.72)))
    angles = np.array([0.0, math.atan2(0.5, 2.0), math.pi])
    low = cast(world, 0.0, (0.0, 0.0), angles, 0.2, 10.0)
    assert low == pytest.approx([2.0, math.hypot(2.0, 0.5), math.inf])
    assert cast(world, 0.0, (0.0, 0.0), angles[:1], 0.7, 10.0)[0] == pytest.approx(1.0)
    sonar = SimSource('sonar', SourceParams(type='range', x=0.5, z=0.3, fov=0.4), noise=0.0)
    reading = render(sonar, world, (0.0, 0.0, 0.0), 0.0, np.random.default_rng(0))
    assert np.all(reading.ranges == pytest.approx(1.5))       # the wall, 1.5 m from it


def test_a_scenario_source_is_checked_naming_its_key() -> None:
    base = {'name': 'x', 'duration': 1.0, 'joystick': [{'from': 0.0, 'v': 0.0}],
            'world': {'room': 6.0}}
    for bad, key in (({'name': 'camera'}, 'sources[0].name'),
                     ({'name': 'l', 'type': 'sonar'}, 'sources[0].type'),
                     ({'name': 'l', 'z': 0.01}, 'sources[0].z'),
                     ({'name': 'l', 'bins': 1}, 'sources[0].bins')):
        with pytest.raises(ScenarioError, match='^' + re.escape(key)):
            parse_scenario_2d({**base, 'sources': [bad]})


def _run(name: str, footprint: bool = True) -> dict:
    config = Loop2DConfig.from_params_file(None if footprint else POINT)
    return run_2d(load_scenario_2d(name), 'scan', config)


@pytest.mark.parametrize('name', ['reverse-into-wall-rear-lidar', 'reverse-into-wall-rear-camera',
                                  'reverse-out-of-lift'])
def test_reversing_with_a_rear_source_keeps_the_body_off_what_is_behind(name: str) -> None:
    out = _run(name)
    summary, record = out['summary'], out['record']
    assert summary['body_contact_steps'] == 0, summary
    assert summary['min_body_clearance_m'] > 0.03
    assert np.min(record['x']) < record['x'][0] - 0.8        # it did reverse, a long way


def test_reversing_without_a_rear_source_is_unchanged_and_unchecked() -> None:
    # the README's limit: the rider's reverse passes; the body meets the wall behind
    summary = _run('reverse-into-wall')['summary']
    assert summary['body_contact_steps'] > 0
    assert summary['min_v_m_s'] == pytest.approx(-0.3)


@pytest.mark.parametrize('name', ['lidar-only', 'camera-dies-lidar-lives'])
def test_a_lidar_alone_keeps_the_body_off_still_hazards(name: str) -> None:
    out = _run(name)
    assert out['summary']['body_contact_steps'] == 0, out['summary']
    assert out['summary']['min_body_clearance_m'] > 0.05
    # the camera's death is not a fail-safe while the lidar sees ahead (at most the start)
    assert out['summary']['failsafe_s'] <= 0.05


def test_a_scenario_with_sources_is_not_recorded_into_a_bag_that_cannot_replay_it(
        tmp_path) -> None:
    from zcbf_assist.cli import main

    assert main(['sim2d', '--scenario', 'lidar-only', '--mode', 'scan', '--record',
                 '--out', str(tmp_path)]) == 2


def test_sources_pass_through_ros_parameters_and_a_bags_config(tmp_path) -> None:
    # what a ros-mode replay gives the nodes (-p NAME.FIELD), and what a bag stores (JSON)
    import json

    from zcbf_assist.bag.replay import config_json
    from zcbf_assist.bringup.processes import node_arguments
    from zcbf_assist.core.assist_params import AssistParams
    from zcbf_assist.core.depth import DepthParams
    from zcbf_assist.core.observer_logic import ObserverParams
    from zcbf_assist.params import build, ros_values

    params = Loop2DConfig.from_params_file(None).assist
    scenario = load_scenario_2d('camera-dies-lidar-lives')
    from zcbf_assist.sim.closed_loop_2d import with_sources
    chair = with_sources(params, scenario)
    values = ros_values(chair)
    assert values['observation_sources'] == ['camera', 'lidar'] and values['lidar.z'] == 0.2
    assert build(AssistParams, values) == chair
    args = node_arguments('assist_node', 'assist.yaml', [], values)
    assert 'observation_sources:=["camera", "lidar"]' in args
    assert not any(a.startswith('observation_sources') for a in node_arguments(
        'assist_node', 'assist.yaml', [], ros_values(AssistParams())))   # [] has no type
    stored = json.loads(config_json(DepthParams(), ObserverParams(), chair))['assist']
    assert stored['observation_sources'] == ['camera', 'lidar']
    # a bag's metadata holding that config gives the same parameters back
    import yaml

    from zcbf_assist.bag.replay import CONFIG_KEY, bag_config
    (tmp_path / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'custom_data': {CONFIG_KEY: config_json(DepthParams(), ObserverParams(), chair)}}}))
    assert bag_config(tmp_path)[2] == chair

