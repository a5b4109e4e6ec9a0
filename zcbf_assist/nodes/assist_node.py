# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""assist_node: the ISCSf-ZCBF filter (4.83)-(4.85) between the joystick and the WHILL.

Event-driven (step_on_input): a command on every range and joystick message, with the timer at
`rate` as a watchdog that steps whenever the last step is half a period old, so no reaction
waits for a tick and the WHILL is never left without a command; timer-only otherwise. Ages of
inputs are measured on the monotonic clock (ROS time under use_sim_time), so a step of the
system clock changes none; the step itself is detected and makes every input stale
(AssistLogic.on_clock_jump).
assist/state is a std_msgs/Float64MultiArray with layout labels STATE_LABELS.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
import math
from typing import Any

from geometry_msgs.msg import Point32, PolygonStamped, Twist
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Joy, LaserScan, PointCloud2, Range
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import MarkerArray

from zcbf_assist.core.assist_command import STATE_LABELS
from zcbf_assist.core.assist_params import SCAN_MODE_LIMIT, AssistParams
from zcbf_assist.core.errors import SourceFormatError
from zcbf_assist.core.logic import JOY_FLOOD_HZ, JOY_STEP_MIN_S, AssistLogic
from zcbf_assist.core.sources import (
    DEFAULT_SOURCE,
    MAX_CLOUD_POINTS,
    SourceParams,
    SourceScan,
    cloud_stride,
    cloud_xyz,
    laser_scan,
    point_cloud,
    range_cone,
)
from zcbf_assist.core.unicycle import heading_of
from zcbf_assist.interfaces import FOOTPRINT_TOPIC, node_topic
from zcbf_assist.nodes.common import (
    Diagnostics,
    NodeClock,
    ValidatedParameters,
    set_thread_priority,
    spin_node,
    stamp_to_seconds,
)
from zcbf_assist.nodes.lifecycle import ManagedNode
from zcbf_assist.nodes.markers import assist_markers, scan_markers, source_markers

#: How long leaving the active state waits for the stop to be acknowledged [s].
STOP_ACK_WAIT_S = 0.5
#: Ranges without a seen-free floor for this long [s]: the node says the rule is off.
FREE_WAIT_S = 2.0


#: this node's topic names (zcbf_assist.interfaces.NODE_TOPICS), relative
topic = partial(node_topic, 'assist_node')


class AssistNode(ManagedNode):
    """Subscribe to joy, cmd_vel_in and the sensors of its mode; publish commands.

    Corridor mode: obstacle_range and obstacle_estimate; scan mode: hazard_scan and odom.
    """

    #: inputs a stack may leave unpublished: a navigation stack's velocity to filter
    OPTIONAL_INPUTS = ('cmd_vel_in',)

    NAME = 'assist_node'
    PARAMS = AssistParams
    KEY_PARAMS = ('margin', 'input_limit', 'rate', 'sensor_timeout', 'require_enable_button',
                  'output')

    def __init__(self, **options: Any) -> None:
        """Declare the parameters; with autostart (default) configure and activate.

        options: rclpy Node's (parameter_overrides: the parameters a params file would give,
        observation_sources and its groups among them).
        """
        super().__init__(self.NAME, **options)
        self.params = ValidatedParameters(self, AssistParams, self._apply, load=False)
        self._owns_process = False
        self.scheduling = 'in a host process (thread_priority not applied)'
        self.start()

    def configure(self) -> None:
        """Validate the parameters; create the logic, topics and timers (on_configure)."""
        self.logic = AssistLogic(self.params.load())
        self.diagnostics = Diagnostics(self, 'zcbf_assist: assist_node')
        self.clock = NodeClock(self, self._on_clock_jump)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.joy_pub = self.create_publisher(Joy, topic('whill/controller/joy'), qos)
        self.twist_pub = self.create_publisher(Twist, topic('whill/controller/cmd_vel'),
                                                qos)
        self.state_pub = self.create_publisher(Float64MultiArray, topic('assist/state'), 10)
        self.marker_pub = self.create_publisher(MarkerArray, 'assist/markers', 1)
        self.footprint_pub = self.create_publisher(PolygonStamped, FOOTPRINT_TOPIC, 1)
        #: (the scan filter, its outline): the outline changes only with the parameters
        self._outline: tuple[object, Any] = (None, None)
        self._steps = 0
        # depth 1: the newest joystick state wins (a flood drops the older ones)
        self.create_subscription(Joy, topic('joy'), self._on_joy, 1)
        self._joy_flood_said = False
        self.create_subscription(Twist, 'cmd_vel_in', self._on_twist, 10)
        self.create_subscription(Range, topic('obstacle_range'), self._on_range, 10)
        self.create_subscription(Range, topic('obstacle_range/free'), self._on_free, 10)
        self.create_subscription(Odometry, topic('obstacle_estimate'), self._on_estimate,
                                 10)
        # the chair's pose in both modes: the seen-free floor's heading (core/free_space.py)
        self.create_subscription(Odometry, topic('odom'), self._on_odom, 10)
        # scan mode (AssistParams.mode): the hazard scan, subscribed only once the mode is
        # chosen
        self._scan_subscriptions: list[Any] = []
        self._strided: set[str] = set()         # sources whose clouds are read at a stride
        self._subscribe_for(self.params.value)
        self.timer = self.create_timer(1.0 / self.params.value.rate, self._watchdog)
        self.create_timer(1.0, self._check_bypass)
        self._last_level = -1
        self._last_diag = 0.0
        self._ranges_since: float | None = None
        self._seen_free = 'waiting for obstacle_range/free'
        self._warn_mode(self.params.value)
        if self._owns_process:
            self._set_priority(self.params.value.thread_priority)

    def leaving_active(self) -> None:
        """Send one stop before the command publishers go quiet (deactivate, shutdown).

        An inactive assist publishes nothing, as Nav2's collision monitor does; but the
        WHILL (and whill_sim_node with command_timeout 0) holds its last command, so leaving
        the active state without a stop would leave the chair moving at the last command
        sent. The stop is the same zero a fail-safe sends; the logic records it, so the
        command limit after a re-activation starts from a chair commanded to rest.
        """
        now = self._now()
        self._publish_command(0.0, 0.0)
        self.logic.stop_sent(now)
        # reliable: wait (briefly) until every matched reader has it, so a process that exits
        # next does not take the stop down with it
        acked = all(publisher.wait_for_all_acked(Duration(seconds=STOP_ACK_WAIT_S))
                    for publisher in (self.joy_pub, self.twist_pub))
        self.get_logger().info(
            'leaving active: sent a stop on '
            f'{self.resolve_topic_name(topic("whill/controller/joy"))}' +
            ('' if acked else f' (not acknowledged by every reader within {STOP_ACK_WAIT_S} s)'))

    def _subscribe_for(self, params: AssistParams) -> None:
        if params.mode != 'scan' or self._scan_subscriptions:
            return
        if not params.observation_sources:
            self._scan_subscriptions = [self.own('subscription', self.create_subscription(
                LaserScan, topic('hazard_scan'), self._on_scan, 1))]   # the newest wins
            return
        kinds: dict[str, tuple[Any, Any]] = {
            'depth_image': (LaserScan, self._on_depth_source), 'scan': (LaserScan,
                                                                        self._on_laser_scan),
            'pointcloud': (PointCloud2, self._on_point_cloud), 'range': (Range,
                                                                         self._on_range_cone)}
        for name, source in params.source_list():
            kind, callback = kinds[source.type]
            # a driver's sensor data QoS (best effort) and depth_node's reliable both match
            qos: Any = 1 if source.type == 'depth_image' else qos_profile_sensor_data
            self._scan_subscriptions.append(self.own('subscription', self.create_subscription(
                kind, source.topic, partial(callback, name), qos)))
        self.get_logger().info('observation sources: ' + ', '.join(
            f'{name} ({source.type} on {self.resolve_topic_name(source.topic)})'
            for name, source in params.source_list()))

    def _warn_mode(self, params: AssistParams) -> None:
        if params.mode == 'scan':
            self.get_logger().warning(
                f'mode scan: {SCAN_MODE_LIMIT}; the corridor mode is the default')

    def _now(self) -> float:
        return self.clock.now()

    def _on_clock_jump(self, step: float) -> None:
        self.logic.on_clock_jump(self._now(), step)
        self.diagnostics.publish(2, f'clock jumped {step:+.3f} s: every input taken as stale')

    def _capture_age(self, stamp: Any) -> float:
        seconds = stamp_to_seconds(stamp)
        return self.clock.ros_now() - seconds if seconds > 0.0 else math.nan

    def own_process(self) -> None:
        """Apply thread_priority to this process (run as its own process: main()).

        Not in the constructor: a node created inside another process (a test, a composed
        bring-up) leaves that process's scheduling alone. Unconfigured (autostart false), it
        applies at configure.
        """
        self._owns_process = True
        if self.params.value is not None:
            self._set_priority(self.params.value.thread_priority)

    def _set_priority(self, priority: int) -> None:
        self.scheduling = set_thread_priority(priority)
        if self.scheduling.startswith('normal') and priority > 0:
            self.get_logger().warning(f'thread_priority: {self.scheduling}')
        else:
            self.get_logger().info(f'thread_priority: {self.scheduling}')

    def _apply(self, params: AssistParams) -> None:
        rate_changed = params.rate != self.logic.params.rate
        priority_changed = params.thread_priority != self.logic.params.thread_priority
        if params.mode != self.logic.params.mode:
            self._warn_mode(params)
        self.logic.set_params(params)
        self._subscribe_for(params)
        if rate_changed:
            self.destroy_timer(self.timer)
            self.timer = self.own('timer', self.create_timer(1.0 / params.rate,
                                                              self._watchdog))
        if priority_changed and self._owns_process:
            self._set_priority(params.thread_priority)

    def _on_joy(self, msg: Joy) -> None:
        now = self._now()
        reason = self.logic.on_joy(now, list(msg.axes), list(msg.buttons))
        if reason:
            self.diagnostics.publish(1, f'joy rejected: {reason}')
        if self.logic.joy_rate.hz > JOY_FLOOD_HZ and not self._joy_flood_said:
            self._joy_flood_said = True
            self.get_logger().warning(
                f'{self.resolve_topic_name(topic("joy"))} at {self.logic.joy_rate.hz:.0f} Hz: '
                f'stepping on it at most every {1e3 * JOY_STEP_MIN_S:g} ms, the newest message '
                'wins (a joystick is 50-100 Hz)')
        if self.logic.joy_step_due(now):
            self._step()

    def _on_twist(self, msg: Twist) -> None:
        reason = self.logic.on_twist(self._now(), float(msg.linear.x), float(msg.angular.z))
        if reason:
            self.diagnostics.publish(1, f'cmd_vel_in rejected: {reason}')

    def _on_range(self, msg: Range) -> None:
        if self._ranges_since is None:
            self._ranges_since = self._now()
        self.logic.on_range(self._now(), float(msg.range), float(msg.min_range),
                            self._capture_age(msg.header.stamp), float(msg.max_range),
                            stamp_to_seconds(msg.header.stamp))
        if self.logic.params.step_on_input:
            self._step()

    def _on_free(self, msg: Range) -> None:
        self.logic.on_free(self._now(), float(msg.range), float(msg.min_range),
                           self._capture_age(msg.header.stamp))

    def _on_scan(self, msg: LaserScan) -> None:
        """Take depth_node's hazard_scan: the one source without observation_sources."""
        self._on_depth_source(DEFAULT_SOURCE, msg)

    def _take_source(self, name: str, msg: Any, convert: Callable[[], SourceScan]) -> None:
        """Give a source's message, as a SourceScan, to the logic; step on it (step_on_input).

        A message that cannot be read (SourceFormatError) is refused with a diagnostic naming
        the source: the source then falls silent (its source_timeout).
        """
        if self.logic.params.mode != 'scan':
            return
        try:
            scan = convert()
        except SourceFormatError as error:
            self.diagnostics.publish(1, f'{name}: {error}: ignored')
            return
        reason = self.logic.on_source(self._now(), name, scan,
                                      self._capture_age(msg.header.stamp),
                                      stamp_to_seconds(msg.header.stamp))
        if reason:
            label = 'hazard_scan' if self.logic.health.implicit else name
            self.diagnostics.publish(1, f'{label}: {reason}')
        if self.logic.params.step_on_input:
            self._step()

    def _source(self, name: str) -> SourceParams:
        return self.logic.health.get(name).params

    def _on_depth_source(self, name: str, msg: LaserScan) -> None:
        # intensities: the nearest floor in view per bin (depth_node); without them, range_min
        count = len(msg.ranges)
        near: Any = np.asarray(msg.intensities, float) if len(msg.intensities) == count \
            else float(msg.range_min)
        self._take_source(name, msg, lambda: SourceScan(
            msg.angle_min + msg.angle_increment * np.arange(count),
            np.asarray(msg.ranges, float), float(msg.range_min), float(msg.range_max), near))

    def _on_laser_scan(self, name: str, msg: LaserScan) -> None:
        self._take_source(name, msg, lambda: laser_scan(
            self._source(name), float(msg.angle_min), float(msg.angle_increment),
            np.asarray(msg.ranges, float), float(msg.range_min), float(msg.range_max)))

    def _on_point_cloud(self, name: str, msg: PointCloud2) -> None:
        count = int(msg.width) * int(msg.height)
        if cloud_stride(count) > 1 and name not in self._strided:
            self._strided.add(name)
            self.get_logger().warning(
                f'{name}: a point cloud of {count} points is read at every '
                f'{cloud_stride(count)}th point (MAX_CLOUD_POINTS {MAX_CLOUD_POINTS}: the '
                'step must stay within its period); a voxel-filtered cloud keeps thin '
                'obstacles a stride may step over')
        self._take_source(name, msg, lambda: point_cloud(self._source(name), cloud_xyz(
            [f.name for f in msg.fields], [int(f.offset) for f in msg.fields],
            [int(f.datatype) for f in msg.fields], int(msg.point_step),
            int(msg.width) * int(msg.height), bytes(msg.data), bool(msg.is_bigendian))))

    def _on_range_cone(self, name: str, msg: Range) -> None:
        self._take_source(name, msg, lambda: range_cone(
            self._source(name), float(msg.field_of_view), float(msg.min_range),
            float(msg.max_range), float(msg.range)))

    def _on_odom(self, msg: Odometry) -> None:
        reason = self.logic.on_pose(self._now(), float(msg.pose.pose.position.x),
                                    float(msg.pose.pose.position.y),
                                    heading_of(msg.pose.pose.orientation),
                                    float(msg.twist.twist.linear.x),
                                    float(msg.twist.twist.angular.z))
        if reason:
            self.diagnostics.publish(1, f'odom: {reason}')

    def _on_estimate(self, msg: Odometry) -> None:
        self.logic.on_estimate(self._now(), float(msg.twist.twist.linear.x),
                               msg.twist.covariance[0] >= 0.0,
                               self._capture_age(msg.header.stamp))

    def _check_bypass(self) -> None:
        others = 0
        for publisher in (self.joy_pub, self.twist_pub):
            others += max(self.count_publishers(publisher.topic_name) - 1, 0)
        self.logic.bypass_publishers = others
        self._check_seen_free()

    def _check_seen_free(self) -> None:
        """Say once when ranges arrive but no seen-free floor does: the rule is then off."""
        if self.logic.free.received:
            self._seen_free = 'on'
            return
        if self._ranges_since is None or self._now() - self._ranges_since < FREE_WAIT_S:
            return
        if not self._seen_free.startswith('off'):
            self.get_logger().warning(
                f'obstacle_range received for {FREE_WAIT_S:g} s, obstacle_range/free never: '
                'the seen-free rule (unknown is not clear) is off; publish the floor seen free '
                '(depth_node does) or remap the topic')
        self._seen_free = 'off: obstacle_range/free not received'

    def _watchdog(self) -> None:
        if self.logic.due(self._now()):
            self._step()

    def _publish_command(self, total: float, turn: float) -> Any:
        """Publish total [%] and turn [-1, 1] on the output(s) chosen; return the stamp."""
        stamp = self.get_clock().now().to_msg()
        output = self.logic.params.output
        if output in ('joy', 'both'):
            joy = Joy()
            joy.header.stamp = stamp
            joy.header.frame_id = self.logic.params.base_frame
            joy.axes = [float(turn), float(total) / 100.0]
            joy.buttons = []
            self.joy_pub.publish(joy)
        if output in ('twist', 'both'):
            twist = Twist()
            twist.linear.x = float(total) / 80.0
            twist.angular.z = float(turn) * self.logic.params.turn_rate_full_scale   # rad/s
            self.twist_pub.publish(twist)
        return stamp

    def _step(self) -> None:
        if not self.active:             # inactive: inputs are kept, nothing is commanded
            return
        now = self._now()
        cmd = self.logic.step(now)
        stamp = self._publish_command(cmd.total, cmd.turn)
        state = Float64MultiArray()
        state.layout.dim = [MultiArrayDimension(label=','.join(STATE_LABELS),
                                                size=len(STATE_LABELS), stride=1)]
        state.data = cmd.vector()
        self.state_pub.publish(state)
        self._steps += 1
        if self._steps % max(1, round(self.logic.params.rate / 10.0)) == 0:   # 10 Hz
            frame = self.logic.params.base_frame
            markers = assist_markers(stamp, frame, cmd)
            pose = self.logic.pose_at(now) if self.logic.params.mode == 'scan' else None
            if self.logic.params.mode == 'scan':
                filtered = self.logic.scan.assist
                if self._outline[0] is not filtered:      # new parameters, a new filter
                    self._outline = (filtered, filtered.outline())
                outline = self._outline[1]
                footprint = PolygonStamped()
                footprint.header.stamp, footprint.header.frame_id = stamp, frame
                footprint.polygon.points = [Point32(x=float(x), y=float(y), z=0.0)
                                            for x, y in outline]
                self.footprint_pub.publish(footprint)
                if pose is not None:
                    body = None if filtered.footprint is None else filtered.footprint.corners
                    kept = self.logic.scan.memory.points(pose)
                    markers.markers += scan_markers(stamp, frame, kept, outline, body).markers
                    if not self.logic.health.implicit:
                        markers.markers += source_markers(
                            stamp, frame, [(s.name, s.params.mounting, s.params.fov,
                                            s.fresh(now)) for s in self.logic.health.states],
                            kept, self.logic.scan.memory.sources).markers
            self.marker_pub.publish(markers)
        if int(cmd.level) != self._last_level or now - self._last_diag >= 1.0:
            self.diagnostics.publish(int(cmd.level), cmd.reason, {
                'total_pct': f'{cmd.total:.2f}', 'u_h_pct': f'{cmd.u_h:.2f}',
                'u_pct': f'{cmd.u:.2f}', 'h': f'{cmd.h:.4f}', 'scheduling': self.scheduling,
                'seen_free': self._seen_free,
                'seen_free_m': f'{self.logic.free_distance:.3f}'})
            self._last_level = int(cmd.level)
            self._last_diag = now


def main(args: list[str] | None = None) -> int:
    """Run assist_node (its own process: thread_priority applies)."""
    return spin_node(AssistNode, args, lambda node: node.own_process())  # type: ignore[attr-defined]


if __name__ == '__main__':
    raise SystemExit(main())
