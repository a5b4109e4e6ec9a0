# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""The shipped assist profiles as AssistParams, read from their files (not copied).

The defaults are the footprint-aware scan mode (issue 23 item 6). Tests of the corridor mode
and of the scan mode's point barrier run those modes as they shipped before the switch:
config/corridor.yaml and config/point.yaml.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.params import build, load_params_file

CONFIG = Path(__file__).resolve().parents[1] / 'config'


def profile(name: str, **changes: Any) -> AssistParams:
    """Return config/<name>.yaml's assist_node parameters with changes (field names) on top."""
    values = load_params_file(CONFIG / f'{name}.yaml').get('assist_node', {})
    return replace(build(AssistParams, values), **changes)


def corridor(**changes: Any) -> AssistParams:
    """Return the corridor mode as it shipped as the default (config/corridor.yaml)."""
    return profile('corridor', **changes)


def point(**changes: Any) -> AssistParams:
    """Return the scan mode's point barrier as it shipped (config/point.yaml)."""
    return profile('point', **changes)


def ros_parameters(name: str, **changes: Any) -> list[Any]:
    """Return config/<name>.yaml's assist_node parameters (and changes) as rclpy Parameters.

    For AssistNode(parameter_overrides=...): a node of that profile in this process.
    """
    from rclpy.parameter import Parameter

    values = {**load_params_file(CONFIG / f'{name}.yaml').get('assist_node', {}), **changes}
    return [Parameter(key, value=value) for key, value in values.items()]
