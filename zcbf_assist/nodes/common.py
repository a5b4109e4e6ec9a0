# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""Shared node plumbing: validated parameters, diagnostics, stamps and a clean main()."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
import math
import os
import signal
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
from rclpy.exceptions import ParameterException, ParameterUninitializedException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from zcbf_assist.core.clocks import CLOCK_SKEW_TOLERANCE_S, ClockJumpDetector
from zcbf_assist.core.errors import ParameterError
from zcbf_assist.core.parameters import nested_fields
from zcbf_assist.interfaces import DIAGNOSTICS_TOPIC, NODE_TOPICS, TOPIC_ARGS, TOPICS, node_topic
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

    def __init__(self, node: Node, cls: type, on_change: Callable[[Any], None] | None = None,
                 load: bool = True):
        """Declare every field with a descriptor; load() them now unless load is False.

        A managed node (nodes/lifecycle.py) declares in its constructor and loads in
        on_configure: until then `value` is None and a set is checked against the declared
        values but applied only by the next load().
        """
        self.node, self.cls, self.on_change = node, cls, on_change
        self._lists = {FIELD_TO_ROS.get(f.name, f.name) for f in fields(cls)
                       if isinstance(getattr(cls(), f.name), list)}
        self._declare(cls)
        self.value: Any = None
        self._names = set(ros_names(cls))
        # the named groups (observation sources: NAME.type, ...), read at start-up
        for group_cls, names_field in nested_fields(cls).values():
            try:
                listed = self.node.get_parameter(FIELD_TO_ROS.get(names_field,
                                                                  names_field)).value
            except ParameterUninitializedException:
                listed = []
            for name in listed or []:
                if not (isinstance(name, str) and name.isidentifier()):
                    continue                    # refused, naming it, by load()
                self._names |= set(self._declare(group_cls, f'{name}.', read_only=True))
        self._pending: Any = None
        # as ros2/demos: check in on_set, apply in post_set (after rclpy stored the values)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)
        if load:
            self.load()

    def _declare(self, cls: type, prefix: str = '', read_only: bool = False) -> list[str]:
        """Declare the fields of cls (PREFIX + ROS name) with descriptors; return the names.

        A list of strings (observation_sources) is read only: the groups it names are declared
        from it once.
        """
        defaults = cls()
        spec_by_name = specs(cls)
        grouped = nested_fields(cls)
        declared: list[str] = []
        for f in fields(cls):
            if f.name in grouped:
                continue
            name = prefix + FIELD_TO_ROS.get(f.name, f.name)
            s = spec_by_name[f.name]
            unit = f' [{s.unit}]' if s.unit else ''
            default = getattr(defaults, f.name)
            descriptor = ParameterDescriptor(description=(s.description or f.name) + unit,
                                             read_only=read_only or isinstance(default, list))
            if s.low is not None and s.high is not None and not isinstance(default, bool):
                low, high = s.low, s.high
                if isinstance(default, int):
                    descriptor.integer_range = [IntegerRange(from_value=int(low),
                                                             to_value=int(high), step=1)]
                else:
                    descriptor.floating_point_range = [FloatingPointRange(
                        from_value=float(low), to_value=float(high), step=0.0)]
            if f.name in ARRAY_FIELDS:
                self.node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY, descriptor)
            elif isinstance(default, list):
                self.node.declare_parameter(name, Parameter.Type.STRING_ARRAY, descriptor)
            else:
                self.node.declare_parameter(name, default, descriptor)
            declared.append(name)
        return declared

    def declared(self) -> dict[str, Any]:
        """Return the node's current values of the declared fields (ROS names)."""
        values: dict[str, Any] = {}
        for name in self._names:
            try:
                value = self.node.get_parameter(name).value
            except ParameterUninitializedException:
                value = None
            if name in ARRAY_FIELDS or isinstance(value, (list, tuple)):
                value = list(value) if value is not None else None
            if value is None and name in self._lists:
                value = []
            values[name] = value
        return values

    def load(self) -> Any:
        """Build the parameters from the declared values; raise ParameterError naming a key."""
        self.value = build(self.cls, self.declared())
        return self.value

    def _changes(self, parameters: list[Parameter]) -> dict[str, Any]:
        return {p.name: (list(p.value) if isinstance(p.value, (list, tuple)) or
                         (p.name in ARRAY_FIELDS and p.value is not None) else p.value)
                for p in parameters if p.name in self._names}

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = self._changes(parameters)
        if not changes:
            return SetParametersResult(successful=True)
        try:
            if self.value is None:                 # not loaded yet (unconfigured)
                build(self.cls, {**self.declared(), **changes})
                return SetParametersResult(successful=True)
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
        self.jump_handle: Any = node.get_clock().create_jump_callback(
            threshold, post_callback=self._on_rcl_jump)

    def close(self) -> None:
        """Unregister the jump callback (a managed node's cleanup); again: nothing."""
        if self.jump_handle is not None:
            self.jump_handle.unregister()
            self.jump_handle = None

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
        self.publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)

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


#: How long an input may have no publisher before its node names it [s] (issue 24)
UNPUBLISHED_WARN_S = 5.0


class UnpublishedInputs:
    """Warn once per subscribed topic that has had no publisher for UNPUBLISHED_WARN_S.

    A node started alone (`ros2 run`) whose input nobody publishes otherwise waits in its
    fail-safe without saying for what. The node's OPTIONAL_INPUTS (short names, e.g. the
    assist's cmd_vel_in) are not named.
    """

    def __init__(self, node: Node, after_s: float = UNPUBLISHED_WARN_S) -> None:
        """Check once after_s [s] from now (a timer on the node's clock, steady time)."""
        self.node = node
        self.warned: set[str] = set()
        optional = getattr(node, 'OPTIONAL_INPUTS', ())
        self._optional = {node.resolve_topic_name(name) for name in optional}
        self._timer = node.create_timer(after_s, self._once) if after_s > 0.0 else None

    def _once(self) -> None:
        for line in self.check():
            self.node.get_logger().warning(line)
        if self._timer is not None:
            self._timer.cancel()

    def check(self) -> list[str]:
        """Return one line per input without a publisher not named before."""
        lines = []
        for subscription in self.node.subscriptions:
            name = subscription.topic_name
            if name in self.warned or name in self._optional or \
                    self.node.count_publishers(name) > 0:
                continue
            self.warned.add(name)
            msgtype = subscription.msg_type
            type_name = (f'{getattr(msgtype, "__module__", "?").split(".")[0]}/msg/'
                         f'{getattr(msgtype, "__name__", "?")}')
            lines.append(f'no publisher on {name} ({type_name}): waiting for it (remap with '
                         f'-r {name.lstrip("/")}:=TOPIC, or the launch file\'s <role>_topic)')
        return lines


def node_help(node_class: type) -> str:
    """Return the --help text of a node: what it does, its topics and its parameters."""
    module = sys.modules[node_class.__module__]
    name = node_class.NAME  # type: ignore[attr-defined]
    summary = (module.__doc__ or '').strip().splitlines()[0]
    lines = [summary if summary.startswith(name) else f'{name}: {summary}', '',
             f'usage: ros2 run zcbf_assist {name} [--ros-args [-p NAME:=VALUE] '
             '[--params-file FILE] [-r FROM:=TO]]', '']
    topics = NODE_TOPICS.get(name, {})
    if topics:
        lines.append("topics (relative names; in the root namespace the real stack's; move one "
                     'with -r NAME:=OTHER or the launch argument):')
        lines += [f'  {node_topic(name, short):<40} {TOPICS[role].msgtype:<30} '
                  f'{TOPIC_ARGS[role]}' for short, role in topics.items()]
        lines.append('')
    extra = getattr(node_class, 'HELP_PARAMETERS', ())
    if extra:
        lines.append('parameters (default: meaning):')
        lines += [f'  {name} = {default!r}: {meaning}' for name, default, meaning in extra]
    params_class = getattr(node_class, 'PARAMS', None)
    if params_class is not None:
        lines.append('parameters (default [unit]: meaning; bounds: zcbf-assist params):')
        defaults = params_class()
        for field_name, s in specs(params_class).items():
            unit = f' {s.unit}' if s.unit else ''
            lines.append(f'  {FIELD_TO_ROS.get(field_name, field_name)} = '
                         f'{getattr(defaults, field_name)!r}{unit}: {s.description}')
    return '\n'.join(lines)


def startup_line(node: Node, params: Any, keys: tuple[str, ...], what: str = 'started') -> None:
    """Log the one start-up line of a node: its name, domain and key parameters."""
    values = ', '.join(f'{FIELD_TO_ROS.get(k, k)}={getattr(params, k)!r}' for k in keys)
    node.get_logger().info(f'{what} (ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID", "0")}, '
                           f'use_sim_time={node.get_parameter("use_sim_time").value}): '
                           f'{values}')


def set_thread_priority(priority: int) -> str:
    """Put every thread of this process under SCHED_FIFO at priority (0: SCHED_OTHER).

    Threads started later inherit the policy from the thread that starts them (Linux's
    default). Return what was done, or why it could not be (EPERM without CAP_SYS_NICE or an
    rtprio limit; a platform without sched_setscheduler); the process keeps running either way.
    """
    if not hasattr(os, 'sched_setscheduler'):
        return f'normal scheduler (SCHED_FIFO {priority}: not available on this platform)'
    policy = os.SCHED_FIFO if priority > 0 else os.SCHED_OTHER
    threads = sorted(int(t) for t in os.listdir('/proc/self/task'))
    try:
        for tid in threads:
            os.sched_setscheduler(tid, policy, os.sched_param(priority))
    except PermissionError as error:
        for tid in threads:                 # none half-way: all back to normal
            try:
                os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
            except OSError:
                pass
        return f'normal scheduler (SCHED_FIFO {priority} not permitted: {error.strerror})'
    except ProcessLookupError:              # a thread ended meanwhile: its peers are set
        pass
    if priority == 0:
        return 'normal scheduler (thread_priority 0)'
    return f'SCHED_FIFO {priority} on {len(threads)} threads'


def unknown_overrides(node: Node) -> list[str]:
    """Return the names given to node (-p, a params file) that it does not declare."""
    given = getattr(node, '_parameter_overrides', {})     # rclpy keeps no public accessor
    return sorted(name for name in given if not node.has_parameter(name))


def refuse_unknown(node: Node) -> None:
    """Raise ParameterError for the first name given to node that it does not declare."""
    unknown = unknown_overrides(node)
    if unknown:
        raise ParameterError(unknown[0], f'is not a parameter of {node.get_name()} (given by '
                             f'-p or a params file; `{node.get_name()} --help` lists them)')


def _rclpy_parameter_error(error: ParameterException) -> str:
    """Return rclpy's start-time parameter error as 'name: problem' on one line.

    rclpy formats it as 'message: name'; a range error's message ends in 'Reason: ...'.
    """
    message, _, name = str(error).splitlines()[0].rpartition(': ')
    problem = message.split('Reason: ', 1)[-1]
    return f'{name}: {problem}'


def spin_node(factory: Callable[[], Node], args: list[str] | None = None,
              on_start: Callable[[Node], None] | None = None) -> int:
    """Init rclpy, spin the node until Ctrl-C or SIGTERM, and shut down cleanly.

    --help / -h (before --ros-args) prints node_help() and exits without starting anything.
    on_start(node) runs once the node exists, before spinning: what a node does only when it
    owns its process (the scheduling of assist_node's threads). SIGINT and SIGTERM end the
    spin with the context still valid, so a managed node leaves the active state through its
    shutdown transition (assist_node's stop to the WHILL) before rclpy shuts down. An error
    raised while the context is shutting down ends the node quietly; any other propagates.
    """
    argv = list(args if args is not None else sys.argv)
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    if '--help' in own or '-h' in own:
        print(node_help(factory))  # type: ignore[arg-type]
        return 0
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = _StopOnSignal()
    node = None
    try:
        node = factory()
        refuse_unknown(node)
        managed = hasattr(node, 'trigger_configure')
        params = getattr(getattr(node, 'params', None), 'value', None)
        if not managed:
            if params is not None:
                startup_line(node, params, getattr(node, 'KEY_PARAMS', ()))
            else:
                node.get_logger().info('started')
            UnpublishedInputs(node)           # its timer (and so it) lives with the node
        if on_start is not None:
            on_start(node)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.signal and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_WAKE_S)
        if managed and rclpy.ok():
            node.trigger_shutdown()           # type: ignore[attr-defined]
    except ParameterError as error:
        print(f'invalid parameter {error}', file=sys.stderr)
        return 2
    except ParameterException as error:
        # rclpy's own check of a declared range or type at start (-p margin:=0.1, :=wide)
        print(f'invalid parameter {_rclpy_parameter_error(error)}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
    finally:
        stop.restore()
        if node is not None:
            try:
                node.destroy_node()
            except Exception:       # noqa: BLE001 - already shutting down
                pass
        if rclpy.ok():
            rclpy.try_shutdown()
    return 0


#: The longest a SIGINT or SIGTERM waits for the spin to notice it [s].
SPIN_WAKE_S = 0.1


class _StopOnSignal:
    """SIGINT and SIGTERM set `signal` (the spin loop ends) instead of killing the context."""

    def __init__(self) -> None:
        self.signal = 0
        self._previous = {number: signal.signal(number, self._on_signal)
                          for number in (signal.SIGINT, signal.SIGTERM)}

    def _on_signal(self, number: int, _frame: Any) -> None:
        if self.signal:                   # a second one: stop waiting for a clean exit
            raise KeyboardInterrupt
        self.signal = number

    def restore(self) -> None:
        """Put the previous handlers back."""
        for number, handler in self._previous.items():
            signal.signal(number, handler)
