# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""One definition per parameter: default, unit, bounds, meaning and the reason for the bounds.

The core's parameter dataclasses declare each field with spec(); validate() checks an instance
against those declarations, the nodes build their ROS ParameterDescriptors from them and
docs/PARAMETERS.md's table is generated from them (zcbf_assist.params.parameter_table), so a
bound is written once. Bounds are inclusive. A bound that keeps safety on says why in `reason`.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields
import math
from typing import Any

from zcbf_assist.core.errors import ParameterError, UnknownNameError


@dataclass(frozen=True)
class Spec:
    """What a parameter is: unit, inclusive bounds (None: unbounded), choices and texts."""

    unit: str = ''
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    description: str = ''
    reason: str = ''


def spec(default: Any, *, unit: str = '', low: float | None = None, high: float | None = None,
         choices: tuple[str, ...] = (), description: str = '', reason: str = '') -> Any:
    """Return a dataclass field with default and its Spec in the field metadata."""
    meta = {'spec': Spec(unit, low, high, choices, description, reason)}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata=meta)
    return field(default=default, metadata=meta)


def nested(cls: type, names: str, description: str = '') -> Any:
    """Return a dataclass field holding named groups of cls parameters, default none.

    Its value is a tuple of (name, cls instance) pairs, one per name listed in the field
    `names` (a list of strings): ROS parameters NAME.FIELD, as Nav2's collision monitor
    declares its observation sources (NAME.type, NAME.topic, ...). It is not a ROS parameter
    itself (params.build, nodes/common.ValidatedParameters).
    """
    meta = {'spec': Spec(description=description), 'nested': cls, 'names': names}
    return field(default=(), metadata=meta)


def nested_fields(cls: type) -> dict[str, tuple[type, str]]:
    """Return field name -> (group class, names field) of a dataclass's nested() fields."""
    return {f.name: (f.metadata['nested'], f.metadata['names']) for f in fields(cls)
            if 'nested' in f.metadata}


def spec_of(cls: type, name: str) -> Spec:
    """Return the Spec of field name of a parameter dataclass (an empty Spec if it has none)."""
    for f in fields(cls):
        if f.name == name:
            found: Spec = f.metadata.get('spec', Spec())
            return found
    raise UnknownNameError(f'{cls.__name__} has no parameter {name!r}')


def _check_number(name: str, value: Any, s: Spec, integer: bool) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, f'must be a number, got {value!r}')
    if integer and not isinstance(value, int):
        raise ParameterError(name, f'must be an integer, got {value!r}')
    if not math.isfinite(float(value)):
        raise ParameterError(name, f'must be finite, got {value!r}')
    if s.low is not None and value < s.low or s.high is not None and value > s.high:
        why = f' ({s.reason})' if s.reason else ''
        raise ParameterError(name, f'must be in [{_fmt(s.low)}, {_fmt(s.high)}]'
                             f'{" " + s.unit if s.unit else ""}, got {value!r}{why}')


def _fmt(bound: float | None) -> str:
    return '-inf' if bound is None else f'{bound:g}'


def validate(instance: Any) -> None:
    """Check every spec'd field of a parameter dataclass; ParameterError names the field."""
    for f in fields(instance):
        s = f.metadata.get('spec')
        if s is None:
            continue
        value = getattr(instance, f.name)
        if value is None or 'nested' in f.metadata:
            continue
        if isinstance(f.default, list) or f.default_factory is not MISSING:
            if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
                raise ParameterError(f.name, f'must be a list of strings, got {value!r}')
        elif s.choices:
            if value not in s.choices:
                raise ParameterError(f.name, f'must be one of {", ".join(s.choices)}, got '
                                     f'{value!r}')
        elif isinstance(f.default, str):
            if not isinstance(value, str) or not value.strip():
                raise ParameterError(f.name, f'must be a non-empty string, got {value!r}')
        elif isinstance(f.default, bool):
            if not isinstance(value, bool):
                raise ParameterError(f.name, f'must be true or false, got {value!r}')
        elif isinstance(f.default, (int, float)):
            _check_number(f.name, value, s, integer=isinstance(f.default, int))
