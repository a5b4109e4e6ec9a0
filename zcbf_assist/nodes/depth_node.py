# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""depth_node: D435i depth image -> sensor_msgs/Range of the nearest hazard ahead (REP 117).

obstacle_range is the nearer of obstacle_range/solid (an object in the corridor) and
obstacle_range/dropoff (where the floor ends); the diagnostics name the kind, the floor's
no-data fraction and the floor fit. obstacle_range/free is the floor seen free,
obstacle_range/own_closing the chair's still-world coordinate for the observer (with odom;
core/own_motion.py), hazard_scan the nearest hazard per bearing.
"""

from __future__ import annotations

from functools import partial
import math
import time
from typing import Any

from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
import rclpy.qos
from sensor_msgs.msg import CameraInfo, Image, LaserScan, Range
from visualization_msgs.msg import MarkerArray

from zcbf_assist.core.depth import (
    DepthFormatError,
    DepthParams,
    DepthProcessor,
    decode_depth_raw,
)
from zcbf_assist.core.scan import HazardScanner
from zcbf_assist.core.unicycle import heading_of
from zcbf_assist.interfaces import node_topic
from zcbf_assist.nodes.common import (
    Diagnostics,
    NodeClock,
    ValidatedParameters,
    spin_node,
    stamp_to_seconds,
)
from zcbf_assist.nodes.lifecycle import ManagedNode
from zcbf_assist.nodes.markers import depth_markers

#: Period of the RViz/Foxglove markers [s].
MARKER_PERIOD_S = 0.1


#: this node's topic names (zcbf_assist.interfaces.NODE_TOPICS), relative
topic = partial(node_topic, 'depth_node')


class DepthNode(ManagedNode):
    """Subscribe to depth (+ optional camera_info), publish obstacle_range."""

    NAME = 'depth_node'
    PARAMS = DepthParams
    KEY_PARAMS = ('camera_height', 'camera_pitch', 'camera_roll', 'floor_fit',
                  'corridor_half_width', 'min_range', 'max_range')

    def __init__(self, **options: Any) -> None:
        """Declare the parameters; with autostart (default) configure and activate.

        options: rclpy Node's (namespace: a second camera's depth_node, e.g. a rear one, an
        observation source of assist_node; parameter_overrides).
        """
        super().__init__(self.NAME, **options)
        self.params = ValidatedParameters(self, DepthParams, self._apply, load=False)
        self.start()

    def configure(self) -> None:
        """Validate the parameters; create the processor and the topics (on_configure)."""
        self.processor = DepthProcessor(self.params.load())
        self.diagnostics = Diagnostics(self, 'zcbf_assist: depth_node')
        self.clock = NodeClock(self, self._on_clock_jump)
        self.publisher = self.create_publisher(Range, topic('obstacle_range'), 10)
        self.kind_publishers = {
            kind: self.create_publisher(Range, topic(f'obstacle_range/{kind}'), 10)
            for kind in ('solid', 'dropoff')}
        self.free_pub = self.create_publisher(Range, topic('obstacle_range/free'), 10)
        self.own_pub = self.create_publisher(PointStamped, topic('obstacle_range/own_closing'), 10)
        self.scan_pub = self.create_publisher(LaserScan, topic('hazard_scan'), 10)
        self.scanner = HazardScanner()
        self.marker_pub = self.create_publisher(MarkerArray, 'depth/markers', 1)
        self._next_marker = 0.0
        qos = rclpy.qos.qos_profile_sensor_data
        self.create_subscription(Image, topic('depth'), self._on_image, qos)
        self.create_subscription(CameraInfo, topic('depth_camera_info'), self._on_info, qos)
        # the chair's motion: the close hold follows it (core/close_hold.py)
        self.create_subscription(Odometry, topic('odom'), self._on_odom, 10)
        self.frames = 0
        self._last_reason: tuple[str, str] = ('', '')
        self.bad_frames = 0

    def _on_clock_jump(self, step: float) -> None:
        self.processor.on_clock_jump()
        self.diagnostics.publish(1, f'clock jumped {step:+.3f} s (the close hold is timed on '
                                 'the monotonic clock; odometry forgotten)')

    def _on_odom(self, msg: Odometry) -> None:
        reason = self.processor.on_odom(
            stamp_to_seconds(msg.header.stamp), float(msg.pose.pose.position.x),
            float(msg.pose.pose.position.y), heading_of(msg.pose.pose.orientation),
            float(msg.twist.twist.linear.x), float(msg.twist.twist.angular.z))
        if reason:
            self.diagnostics.publish(1, f'odom: {reason}')

    def _apply(self, params: DepthParams) -> None:
        self.processor.set_params(params)

    def _on_info(self, msg: CameraInfo) -> None:
        problem = self.processor.set_camera_info(list(msg.k), int(msg.width), int(msg.height))
        if problem:
            self.diagnostics.publish(1, f'camera_info unusable ({problem}): central window')

    def _on_image(self, msg: Image) -> None:
        if not self.active:             # inactive: frames are not processed
            return
        stamp = stamp_to_seconds(msg.header.stamp)
        try:
            depth = decode_depth_raw(msg.encoding, int(msg.width), int(msg.height),
                                     int(msg.step), int(msg.is_bigendian), msg.data,
                                     self.processor.params.max_pixels)
        except DepthFormatError as error:
            self.bad_frames += 1
            self.diagnostics.publish(2, f'depth image rejected: {error}',
                                     {'bad_frames': self.bad_frames})
            return
        reading = self.processor.process_raw(depth, stamp, self.clock.now())
        out = Range()
        out.header.stamp = msg.header.stamp
        p = self.processor.params
        out.header.frame_id = p.frame_id
        out.radiation_type = Range.INFRARED
        out.field_of_view = math.radians(87.0)
        # REP 117 limits from the chair's front, as the range
        out.min_range = float(reading.min_range(p))
        out.max_range = float(p.max_range - p.camera_to_front)
        # the floor seen free first: the assist steps on obstacle_range with it in hand
        free = Range(header=out.header, radiation_type=Range.INFRARED,
                     field_of_view=out.field_of_view, min_range=float(reading.free_near),
                     max_range=float(p.clear_range), range=float(reading.free))
        self.free_pub.publish(free)
        own = PointStamped(header=out.header)
        own.point.x = float(reading.own)
        self.own_pub.publish(own)
        out.range = float(reading.value)
        self.publisher.publish(out)
        for kind, value in (('solid', reading.solid), ('dropoff', reading.dropoff)):
            out.range = float(value)
            self.kind_publishers[kind].publish(out)
        scan = self.scanner.scan(self.processor, depth, stamp, reading.background_beyond)
        if scan is not None:
            message = LaserScan()
            message.header.stamp = msg.header.stamp
            message.header.frame_id = p.scan_frame_id
            message.angle_min, message.angle_max = scan.angle_min, scan.angle_max
            message.angle_increment = scan.angle_increment
            message.range_min, message.range_max = scan.range_min, scan.range_max
            message.ranges = scan.ranges.tolist()
            message.intensities = scan.near.tolist()      # nearest floor in view [m]
            self.scan_pub.publish(message)
        now = time.monotonic()
        if now >= self._next_marker:                 # 10 Hz is plenty for a person
            self._next_marker = now + MARKER_PERIOD_S
            self.marker_pub.publish(depth_markers(msg.header.stamp, p, float(reading.value),
                                                  self.processor.mounting))
        self.frames += 1
        key = (reading.reason.split(':')[0], self.processor.floor.status)
        changed = key != self._last_reason
        self._last_reason = key
        if changed or self.frames % 90 == 0:
            level = 0 if reading.reason in ('ok', 'nothing within max_range') else 1
            if self.processor.mounting is None:
                level = 2          # no mounting yet (startup floor fit): no range
            self.diagnostics.publish(level, reading.reason, {
                'range_m': reading.value, 'kind': reading.kind, 'solid_m': reading.solid,
                'dropoff_m': reading.dropoff, 'floor_no_data': round(reading.floor_no_data, 3),
                'free_m': reading.free, 'free_near_m': reading.free_near,
                'floor': self.processor.floor.status, 'support': reading.support,
                'frames': self.frames})


def main(args: list[str] | None = None) -> int:
    """Run depth_node."""
    return spin_node(DepthNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
