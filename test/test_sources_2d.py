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

FOOTPRINT = config_dir() / 'footprint.yaml'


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
    config = Loop2DConfig.from_params_file(FOOTPRINT if footprint else None)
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
