# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Pure numerical core of zcbf_assist (numpy only, no rclpy)."""

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.class_k import QuadraticClassK, ReciprocalBeta, linear_class_k
from zcbf_assist.core.depth import DepthParams, DepthProcessor
from zcbf_assist.core.errors import InvalidBarrierError, ParameterError, ZcbfError
from zcbf_assist.core.filters import (
    ConstrainedResult,
    FilterResult,
    input_constrained_filter,
    iscsf_filter,
    iscsf_tv_filter,
    min_norm_filter,
    szcbf_filter,
    szcbf_filter_1d,
    tv_zcbf_filter,
)
from zcbf_assist.core.logic import AssistLogic
from zcbf_assist.core.observer import HighGainObserver, ObserverGains, observer_step
from zcbf_assist.core.observer_logic import ObserverLogic, ObserverParams
from zcbf_assist.core.wheelchair import (
    WHILL_GAIN_MPS_PER_PCT,
    WHILL_INPUT_LIMIT_PCT,
    AssistOutput,
    AssistStatus,
    WheelchairAssist,
    WheelchairBarrier,
    percent_to_velocity,
    velocity_to_percent,
    whill_step,
)

__all__ = [
    'AssistLogic', 'AssistOutput', 'AssistParams', 'AssistStatus', 'ConstrainedResult',
    'DepthParams', 'DepthProcessor', 'FilterResult', 'HighGainObserver', 'InvalidBarrierError',
    'ObserverGains', 'ObserverLogic', 'ObserverParams', 'ParameterError', 'QuadraticClassK',
    'ReciprocalBeta', 'WHILL_GAIN_MPS_PER_PCT', 'WHILL_INPUT_LIMIT_PCT', 'WheelchairAssist',
    'WheelchairBarrier', 'ZcbfError', 'input_constrained_filter', 'iscsf_filter',
    'iscsf_tv_filter', 'linear_class_k', 'min_norm_filter', 'observer_step',
    'percent_to_velocity', 'szcbf_filter', 'szcbf_filter_1d', 'tv_zcbf_filter',
    'velocity_to_percent', 'whill_step',
]
