# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Shared node plumbing: validated parameters, diagnostics, stamps and a clean main()."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
import math
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
import rclpy
from rclpy.clock import JumpThreshold
from rclpy.duration import Duration
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter

from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.logic import CLOCK_SKEW_TOLERANCE_S, ClockJumpDetector
from zcbf_assist.params import FIELD_TO_ROS, build, ros_names, specs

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
        spec_by_name = specs(cls)
        for f in fields(cls):
            name = FIELD_TO_ROS.get(f.name, f.name)
            s = spec_by_name[f.name]
            unit = f' [{s.unit}]' if s.unit else ''
            descriptor = ParameterDescriptor(description=(s.description or f.name) + unit)
            default = getattr(defaults, f.name)
            if s.low is not None and s.high is not None and not isinstance(default, bool):
                low, high = s.low, s.high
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
        self._names = set(ros_names(cls))
        self._pending: Any = None
        # as ros2/demos: check in on_set, apply in post_set (after rclpy stored the values)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _changes(self, parameters: list[Parameter]) -> dict[str, Any]:
        return {p.name: (list(p.value) if isinstance(p.value, (list, tuple)) or
                         (p.name in ARRAY_FIELDS and p.value is not None) else p.value)
                for p in parameters if p.name in self._names}

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = self._changes(parameters)
        if not changes:
            return SetParametersResult(successful=True)
        try:
            self._pending = build(self.cls, changes, base=self.value)
        except ParameterError as error:
            self._pending = None
            self.node.get_logger().error(f'rejected parameter {error}')
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: list[Parameter]) -> None:
        if not self._changes(parameters) or self._pending is None:
            return
        self.value, self._pending = self._pending, None
        if self.on_change is not None:
            self.on_change(self.value)


class NodeClock:
    """The clock a node measures ages on, and its jumps.

    On wall time (use_sim_time false) ages are on the monotonic clock, so a step of the system
    clock changes none; the step itself is detected against the monotonic clock
    (ClockJumpDetector) and reported through on_jump. Under use_sim_time ages are on ROS time
    and rcl's jump callback reports /clock going back (or leaping forward).
    """

    def __init__(self, node: Node, on_jump: Callable[[float], None]) -> None:
        """Register the jump callback; on_jump(step [s]) is called on a jump."""
        self.node = node
        self.on_jump = on_jump
        self.sim_time = bool(node.get_parameter('use_sim_time').value)
        self.detector = ClockJumpDetector()
        threshold = JumpThreshold(min_forward=Duration(seconds=1.0),
                                  min_backward=Duration(nanoseconds=-int(
                                      CLOCK_SKEW_TOLERANCE_S * 1e9)), on_clock_change=False)
        self.jump_handle = node.get_clock().create_jump_callback(
            threshold, post_callback=self._on_rcl_jump)

    def _on_rcl_jump(self, jump: Any) -> None:
        self.on_jump(jump.delta.nanoseconds * 1e-9)

    def ros_now(self) -> float:
        """Return the node's ROS time [s] (the time base of header stamps)."""
        return self.node.get_clock().now().nanoseconds * 1e-9

    def now(self) -> float:
        """Return the time [s] ages are measured on; report a wall-clock step first."""
        if self.sim_time:
            return self.ros_now()
        monotonic = time.monotonic()
        step = self.detector.update(self.ros_now(), monotonic)
        if step:
            self.on_jump(step)
        return monotonic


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
