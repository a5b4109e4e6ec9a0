# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Shared node plumbing: validated parameters, diagnostics, stamps and a clean main()."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
import math
import sys
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
import rclpy
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.params import DESCRIPTIONS, FIELD_TO_ROS, RANGES, build

ARRAY_FIELDS = {'initial_state'}


def stamp_to_seconds(stamp: Any) -> float:
    """Return a builtin_interfaces/Time as seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def seconds_to_stamp(seconds: float, msg_stamp: Any) -> Any:
    """Fill a builtin_interfaces/Time from seconds and return it."""
    sec = math.floor(seconds)
    msg_stamp.sec = int(sec)
    msg_stamp.nanosec = int(round((seconds - sec) * 1e9)) % 1_000_000_000
    return msg_stamp


class ValidatedParameters:
    """Declare a parameter dataclass as ROS parameters; validate at start and on every set."""

    def __init__(self, node: Node, cls: type, on_change: Callable[[Any], None] | None = None):
        """Declare every field with a descriptor; raise ParameterError on a bad start value."""
        self.node, self.cls, self.on_change = node, cls, on_change
        defaults = cls()
        values: dict[str, Any] = {}
        for f in fields(cls):
            name = FIELD_TO_ROS.get(f.name, f.name)
            descriptor = ParameterDescriptor(description=DESCRIPTIONS.get(f.name, f.name))
            default = getattr(defaults, f.name)
            if f.name in RANGES and not isinstance(default, bool):
                low, high = RANGES[f.name]
                if isinstance(default, int):
                    descriptor.integer_range = [IntegerRange(from_value=int(low),
                                                             to_value=int(high), step=1)]
                else:
                    descriptor.floating_point_range = [FloatingPointRange(
                        from_value=float(low), to_value=float(high), step=0.0)]
            if f.name in ARRAY_FIELDS:
                node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY, descriptor)
                try:
                    value = node.get_parameter(name).value
                except ParameterUninitializedException:
                    value = None
                values[name] = list(value) if value is not None else None
            else:
                node.declare_parameter(name, default, descriptor)
                values[name] = node.get_parameter(name).value
        self.value = build(cls, values)
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = {p.name: (list(p.value) if isinstance(p.value, (list, tuple)) or
                            (p.name in ARRAY_FIELDS and p.value is not None) else p.value)
                   for p in parameters}
        try:
            new_value = build(self.cls, changes, base=self.value)
        except ParameterError as error:
            self.node.get_logger().error(f'rejected parameter {error}')
            return SetParametersResult(successful=False, reason=str(error))
        self.value = new_value
        if self.on_change is not None:
            self.on_change(new_value)
        return SetParametersResult(successful=True)


class Diagnostics:
    """Publish diagnostic_msgs/DiagnosticArray on /diagnostics for one status name."""

    def __init__(self, node: Node, name: str) -> None:
        """Create the publisher."""
        self.node = node
        self.name = name
        self.publisher = node.create_publisher(DiagnosticArray, '/diagnostics', 10)

    def publish(self, level: int, message: str, values: dict[str, Any] | None = None) -> None:
        """Publish one status (level OK=0, WARN=1, ERROR=2)."""
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        status = DiagnosticStatus()
        status.level = bytes([int(level)])
        status.name = self.name
        status.message = message[:500]
        status.hardware_id = 'zcbf_assist'
        status.values = [KeyValue(key=str(k), value=str(v)) for k, v in (values or {}).items()]
        msg.status = [status]
        self.publisher.publish(msg)


def spin_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Init rclpy, spin the node until Ctrl-C or SIGTERM, and shut down cleanly."""
    rclpy.init(args=args if args is not None else sys.argv)
    node = None
    try:
        node = factory()
        rclpy.spin(node)
    except ParameterError as error:
        print(f'invalid parameter {error}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
    return 0
