# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Issue 22: what the camera cannot see is not clear; consistent limits; the guarantee's edges."""


import pytest

from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import AssistParams
from zcbf_assist.sim.harness import Harness, HarnessConfig


@pytest.mark.parametrize('changes, name', [
    ({'dropoff_min_points': 100_000}, 'dropoff_min_points'),
    ({'stride': 8, 'dropoff_min_columns': 60}, 'dropoff_min_columns'),
    ({'object_min_rows': 40, 'row_stride': 8}, 'object_min_rows'),
])
def test_parameter_sets_that_switch_detection_off_are_refused(changes, name) -> None:
    # finding 5: each value within its own bounds, together a kind undetectable (the chair
    # drove at full speed into the hazard)
    with pytest.raises(ParameterError, match=name) as refused:
        DepthParams(**changes)
    assert 'would not be seen' in str(refused.value)


def test_the_shipped_and_coarse_parameter_sets_still_detect() -> None:
    for changes in ({}, {'stride': 8}, {'row_stride': 8}, {'camera_pitch': 0.3},
                    {'object_min_rows': 10, 'row_stride': 3}, {'dropoff_min_columns': 20}):
        DepthParams(**changes)


def test_the_closing_speed_bound_is_checked_against_the_input_limit() -> None:
    # finding 5: input_limit 30 % caps the assist's own reverse at 0.375 m/s, below the
    # default closing_speed_bound 0.4 m/s: an obstacle at 0.39 m/s came to 0.046 m
    with pytest.raises(ParameterError, match='closing_speed_bound') as refused:
        AssistParams(input_limit=30.0)
    assert 'input_limit 30' in str(refused.value) and '0.375' in str(refused.value)
    assert AssistParams(input_limit=30.0, closing_speed_bound=0.375).reverse_limit_pct == 30.0
    with pytest.raises(ParameterError, match='closing_speed_bound'):
        AssistParams(input_limit=20.0, closing_speed_bound=0.35)


@pytest.mark.parametrize('limit, bound, speed', [(30.0, 0.375, 0.37), (20.0, 0.25, 0.24)])
def test_a_low_input_limit_keeps_the_margin_against_an_obstacle_within_its_bound(
        limit, bound, speed) -> None:
    # the rider at full stick, an obstacle 3 m ahead closing at just under the bound from 4 s
    assist = AssistParams(input_limit=limit, closing_speed_bound=bound)
    harness = Harness(lambda t: 3.0 if t < 4.0 else 3.0 - speed * (t - 4.0),
                      lambda _t: 100.0, HarnessConfig(assist=assist))
    harness.run(14.0)
    assert harness.min_gap >= assist.margin, harness.min_gap
    assert all(abs(total) <= limit + 1e-9 for *_, total in harness.log)
