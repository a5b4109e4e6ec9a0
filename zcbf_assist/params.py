# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Node parameters: ROS parameter names <-> the core's parameter dataclasses, and config/*.yaml.

A key is written as ROS names it (dotted for nested YAML, e.g. axis_linear.x). Unknown keys and
bad values raise ParameterError naming the key.
"""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path
from typing import Any, TypeVar

import yaml

from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import AssistParams, ObserverParams, WhillSimParams
from zcbf_assist.core.scenario import config_dir

T = TypeVar('T')

#: ROS parameter name -> dataclass field, where they differ (teleop_twist_joy names).
RENAMES = {
    'axis_linear.x': 'axis_linear', 'scale_linear.x': 'scale_linear',
    'axis_angular.yaw': 'axis_angular', 'scale_angular.yaw': 'scale_angular',
}
FIELD_TO_ROS = {v: k for k, v in RENAMES.items()}

NODES: dict[str, type] = {
    'depth_node': DepthParams, 'observer_node': ObserverParams, 'assist_node': AssistParams,
    'whill_sim_node': WhillSimParams,
}
CONFIG_FILES = {'depth_node': 'depth.yaml', 'observer_node': 'observer.yaml',
                'assist_node': 'assist.yaml', 'whill_sim_node': 'whill_sim.yaml'}

#: Descriptions of the parameters (the nodes' ParameterDescriptor texts).
DESCRIPTIONS = {
    'eta1': 'alpha(h) = eta1 h + eta2 h|h|, eq. (4.85) [1/s]',
    'eta2': 'quadratic class-K gain, eq. (4.85) [1/(m s)]',
    'gamma': 'beta(h) = gamma/h, eqs. (4.81)-(4.82) [m^2/s]',
    'margin': 'safe set x + margin < x_o, eq. (4.77) [m]',
    'curvature': 'L of the barrier (4.79) [1/m^2]',
    'simplified_barrier': 'use the p = 1 approximation (4.80) instead of (4.79)',
    'input_limit': '|u + u_h| limit, eq. (4.76) [%]',
    'rate': 'timer / publish rate [Hz]',
    'joy_timeout': 'joystick silent longer than this -> u_h = 0 [s]',
    'sensor_timeout': 'range or estimate silent longer than this -> fail-safe [s]',
    'failsafe_deceleration': 'fail-safe ramp of the forward command [m/s^2]',
    'axis_linear': 'Joy axis of the forward command (u_h = 100 scale axes[i] %)',
    'scale_linear': 'scale of the forward axis [-]',
    'axis_angular': 'Joy axis of the turn command', 'scale_angular': 'scale of the turn axis',
    'enable_button': 'Joy button that enables motion (with require_enable_button)',
    'require_enable_button': 'zero the command unless enable_button is held',
    'alpha1': 'observer gain, s^2 + alpha1 s + alpha2 Hurwitz, eq. (4.69)',
    'alpha2': 'observer gain, eq. (4.69)', 'epsilon': 'observer high-gain parameter [s]',
    'jump_threshold': 'range jump that re-initialises the observer [m]',
    'gap_timeout': 'range gap that re-initialises the observer [s]',
    'settle_time': 'time after re-initialisation before the estimate is converged [s]',
    'odom_timeout': 'odometry older than this is not used [s]',
    'initial_state': 'initial observer state [z1 m, z2 m/s]; empty = from the first range',
    'min_range': 'REP 117 min_range [m]', 'max_range': 'REP 117 max_range [m]',
    'percentile': 'percentile of the corridor forward distances [%]',
    'min_points': 'supporting pixels needed for a reading',
    'stride': 'pixel subsampling', 'corridor_half_width': 'corridor lateral half width [m]',
    'corridor_min_height': 'corridor lower bound above the floor [m]',
    'corridor_max_height': 'corridor upper bound above the floor [m]',
    'camera_height': 'camera height above the floor [m]',
    'camera_pitch': 'camera pitch, down positive [rad]',
    'window_fraction': 'central window size without camera_info [-]',
    'close_hold_time': 'a close reading explains a dark region this long [s]',
    'close_threshold': 'readings below this make a dark region -Inf [m]',
    'acceleration_limit': 'WHILL acceleration limit, 0 = none [m/s^2]',
    'command_timeout': 'stop after this silence, 0 = hold like the real driver [s]',
    'x0': 'initial chair position [m]',
    'output': 'command outputs: joy (/whill/controller/joy), twist (cmd_vel) or both',
}


#: Declared ranges (ParameterDescriptor floating_point_range / integer_range), inclusive.
RANGES: dict[str, tuple[float, float]] = {
    'eta1': (1e-6, 1000.0), 'eta2': (0.0, 1000.0), 'gamma': (1e-9, 10.0), 'margin': (0.0, 5.0),
    'curvature': (1e-6, 10.0), 'input_limit': (1.0, 100.0), 'rate': (1.0, 1000.0),
    'joy_timeout': (0.01, 10.0), 'sensor_timeout': (0.01, 10.0),
    'failsafe_deceleration': (0.05, 10.0), 'scale_linear': (0.0, 1.0),
    'scale_angular': (0.0, 1.0), 'alpha1': (1e-6, 1e6), 'alpha2': (1e-6, 1e6),
    'epsilon': (1e-4, 100.0), 'jump_threshold': (0.01, 100.0), 'gap_timeout': (0.01, 100.0),
    'settle_time': (0.0, 100.0), 'odom_timeout': (0.001, 10.0), 'min_range': (0.01, 10.0),
    'max_range': (0.1, 100.0), 'percentile': (0.0, 100.0), 'min_points': (1, 10_000_000),
    'stride': (1, 64), 'window_fraction': (0.01, 1.0), 'acceleration_limit': (0.0, 100.0),
    'command_timeout': (0.0, 100.0), 'axis_linear': (0, 64), 'axis_angular': (0, 64),
}


def ros_names(cls: type) -> dict[str, str]:
    """Return ROS parameter name -> field name for a parameter dataclass."""
    return {FIELD_TO_ROS.get(f.name, f.name): f.name for f in fields(cls)}


def flatten(data: dict[str, Any], prefix: str = '') -> dict[str, Any]:
    """Flatten nested YAML mappings into dotted ROS parameter names."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(flatten(value, name + '.'))
        else:
            out[name] = value
    return out


def build(cls: type[T], values: dict[str, Any], base: T | None = None) -> T:
    """Return cls from ROS-named values over base (or defaults); ParameterError names a key."""
    names = ros_names(cls)
    kwargs: dict[str, Any] = {}
    current = base if base is not None else cls()
    for ros_name, value in values.items():
        if ros_name not in names:
            raise ParameterError(ros_name, f'unknown parameter (known: {sorted(names)})')
        field_name = names[ros_name]
        default = getattr(current, field_name)
        if field_name == 'initial_state':
            if value in (None, [], ()):
                value = None
            elif not (isinstance(value, (list, tuple)) and len(value) == 2):
                raise ParameterError(ros_name, f'must be [z1, z2] or empty, got {value!r}')
            else:
                value = (float(value[0]), float(value[1]))
        elif isinstance(default, bool):
            if not isinstance(value, bool):
                raise ParameterError(ros_name, f'must be true or false, got {value!r}')
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(ros_name, f'must be an integer, got {value!r}')
        elif isinstance(default, str):
            if not isinstance(value, str):
                raise ParameterError(ros_name, f'must be a string, got {value!r}')
        elif isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(ros_name, f'must be a number, got {value!r}')
            value = float(value)
        kwargs[field_name] = value
    try:
        return replace(current, **kwargs)  # type: ignore[type-var]
    except ParameterError as error:
        raise ParameterError(FIELD_TO_ROS.get(error.name, error.name), error.problem) from None


def load_node_params(node: str, path: Path | None = None) -> Any:
    """Return the parameters of node from config/<node>.yaml (ROS 2 params file format)."""
    path = path or config_dir() / CONFIG_FILES[node]
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as error:
        raise ParameterError(str(path), f'cannot read: {error}') from None
    section = data.get(node, data.get('/**', {}))
    if not isinstance(section, dict) or 'ros__parameters' not in section:
        raise ParameterError(f'{path}:{node}', 'needs a ros__parameters mapping')
    return build(NODES[node], flatten(section['ros__parameters']))
