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

from zcbf_assist.core.assist_params import AssistParams
from zcbf_assist.core.depth import DepthParams
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.observer_logic import ObserverParams
from zcbf_assist.core.parameters import Spec, nested_fields
from zcbf_assist.core.whill_sim import WhillSimParams
from zcbf_assist.interfaces import CONFIG_FILES, config_dir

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

def specs(cls: type) -> dict[str, Spec]:
    """Return field name -> Spec of a parameter dataclass (its single definition)."""
    return {f.name: f.metadata.get('spec', Spec()) for f in fields(cls)}


def _bound(value: float | None) -> str:
    if value is None:
        return ''
    return str(int(value)) if float(value).is_integer() and abs(value) >= 1e4 else f'{value:g}'


def parameter_table() -> str:
    """Return the docs/PARAMETERS.md's table (markdown), generated from the specs."""
    lines = ['| node | parameter | default | bounds | meaning (reason for the bounds) |',
             '|---|---|---|---|---|']
    for node, cls in NODES.items():
        lines += _table_rows(node, cls)
    return '\n'.join(lines)


def _table_rows(node: str, cls: type, prefix: str = '') -> list[str]:
    """Return the table's rows of one parameter dataclass (nested groups as PREFIX.FIELD)."""
    lines: list[str] = []
    defaults = cls()
    grouped = nested_fields(cls)
    for f in fields(cls):
        if f.name in grouped:
            group_cls, names_field = grouped[f.name]
            lines += _table_rows(node, group_cls, f'<{names_field} entry>.')
            continue
        s = f.metadata.get('spec', Spec())
        default = getattr(defaults, f.name)
        if isinstance(default, bool):
            shown = 'true' if default else 'false'
        elif default is None or default == []:
            shown = '[]'
        else:
            shown = f'{default:g}' if isinstance(default, float) else str(default)
        unit = f' {s.unit}' if s.unit else ''
        if s.choices:
            bounds = ', '.join(s.choices)
        elif s.low is not None or s.high is not None:
            bounds = f'[{_bound(s.low)}, {_bound(s.high)}]'
        else:
            bounds = ''
        meaning = s.description.replace('|', '\\|')
        if s.reason:
            meaning += f' (bound: {s.reason})'
        lines.append(f'| {node} | {prefix}{FIELD_TO_ROS.get(f.name, f.name)} | '
                     f'{shown}{unit} | {bounds} | {meaning} |')
    return lines


def ros_names(cls: type) -> dict[str, str]:
    """Return ROS parameter name -> field name for a parameter dataclass.

    A nested() field (named groups, NAME.FIELD) is not a ROS parameter itself: ros_values.
    """
    grouped = nested_fields(cls)
    return {FIELD_TO_ROS.get(f.name, f.name): f.name for f in fields(cls)
            if f.name not in grouped}


def ros_values(instance: Any) -> dict[str, Any]:
    """Return a parameter dataclass instance as ROS parameters: {ROS name: value}.

    Plain fields by their ROS names (None left out), each nested group's fields as
    NAME.FIELD (observation sources): what `-p name:=value` or a params file gives a node.
    """
    grouped = nested_fields(type(instance))
    out: dict[str, Any] = {}
    for f in fields(instance):
        value = getattr(instance, f.name)
        if f.name in grouped:
            for name, group in value:
                out.update({f'{name}.{key}': v for key, v in ros_values(group).items()})
        elif value is not None:
            out[FIELD_TO_ROS.get(f.name, f.name)] = value
    return out


def _build_groups(cls: type, values: dict[str, Any], current: Any,
                  kwargs: dict[str, Any]) -> dict[str, Any]:
    """Take the NAME.FIELD values of cls's nested() fields into kwargs; return the others.

    Each name listed (in values, else in current) gets its group built over its current one
    (or the group class's defaults); a group no longer listed is dropped. ParameterError names
    NAME.FIELD.
    """
    plain = dict(values)
    for field_name, (group_cls, names_field) in nested_fields(cls).items():
        listed = plain.get(FIELD_TO_ROS.get(names_field, names_field),
                           getattr(current, names_field))
        if not (isinstance(listed, (list, tuple)) and all(isinstance(n, str) for n in listed)):
            continue                  # the list itself is refused by the plain build
        before = dict(getattr(current, field_name))
        groups: dict[str, dict[str, Any]] = {name: {} for name in listed}
        for key in list(plain):
            head, dot, rest = key.partition('.')
            if dot and head in groups and key not in ros_names(cls):
                groups[head][rest] = plain.pop(key)
        built = []
        for name in listed:
            try:
                built.append((name, build(group_cls, groups[name], before.get(name))))
            except ParameterError as error:
                raise ParameterError(f'{name}.{error.name}', error.problem) from None
        kwargs[field_name] = tuple(built)
    return plain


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
    for ros_name, value in _build_groups(cls, values, current, kwargs).items():
        if ros_name not in names:
            head = ros_name.partition('.')[0]
            grouped = [names_field for _, names_field in nested_fields(cls).values()]
            if '.' in ros_name and grouped:
                raise ParameterError(ros_name, f'unknown parameter: {head!r} is not listed in '
                                     f'{", ".join(grouped)}')
            raise ParameterError(ros_name, f'unknown parameter (known: {sorted(names)})')
        field_name = names[ros_name]
        default = getattr(current, field_name)
        if isinstance(default, list):
            if not (isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)):
                raise ParameterError(ros_name, f'must be a list of strings, got {value!r}')
            value = list(value)
        elif field_name == 'initial_state':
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
            if isinstance(value, bool):
                raise ParameterError(ros_name, f'must be a string, got {value!r} (YAML reads a '
                                     "bare off / on / yes / no as a bool: quote it, 'off')")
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


def load_params_file(path: Path) -> dict[str, dict[str, Any]]:
    """Return the node sections of a ROS 2 params file: {node: {ros_name: value}}.

    Sections are node names (depth_node, /depth_node) or '/**' (every node); each value is
    checked against that node's definitions. Raises ParameterError naming the file, node and
    key when a section, key or value is wrong.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as error:
        raise ParameterError(str(path), f'cannot read: {error}') from None
    if not isinstance(data, dict):
        raise ParameterError(str(path), 'expected a mapping of node sections')
    out: dict[str, dict[str, Any]] = {}
    for section, body in data.items():
        node = str(section).lstrip('/')
        if node not in NODES and node != '**':
            raise ParameterError(f'{path}:{section}', f'unknown node (known: {sorted(NODES)}, '
                                 "or '/**')")
        if not isinstance(body, dict) or not isinstance(body.get('ros__parameters'), dict):
            raise ParameterError(f'{path}:{section}', 'needs a ros__parameters mapping')
        values = flatten(body['ros__parameters'])
        for target in (NODES if node == '**' else [node]):
            known = ros_names(NODES[target])
            chosen = values if node != '**' else {k: v for k, v in values.items() if k in known}
            try:
                build(NODES[target], chosen)
            except ParameterError as error:
                raise ParameterError(f'{path}:{section}.{error.name}', error.problem) from None
            out.setdefault(target, {}).update(chosen)
    return out


#: The dissertation's design (sec. 4.3) as a params file in config/.
DISSERTATION_FILE = 'dissertation.yaml'


def dissertation(node: str, base: T | None = None) -> T:
    """Return node's parameters (base or config/<node>.yaml) with config/dissertation.yaml."""
    start = base if base is not None else load_node_params(node)
    return apply_overrides(node, start, load_params_file(config_dir() / DISSERTATION_FILE))


def apply_overrides(node: str, base: T, overrides: dict[str, dict[str, Any]]) -> T:
    """Return base with the overrides of node (load_params_file) applied."""
    values = overrides.get(node)
    return build(type(base), values, base) if values else base
