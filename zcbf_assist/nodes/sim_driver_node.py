# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""sim_driver_node: a simulated D435i and a scripted joystick playing a scenario.

Publishes depth (16UC1 mm) and depth_camera_info at the scenario's camera rate, rendered from
/whill/odom and the scenario's x_o(t); joy (sensor_msgs/Joy, axes[1] = u_h/100) at 50 Hz; and
the ground truth sim/obstacle (geometry_msgs/PointStamped: point.x = x_o [m], point.z =
scenario time [s]). The scenario clock starts once the graph is connected; the node exits
when the scenario ends.
"""

from __future__ import annotations

from functools import partial
import math

from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image, Joy

from zcbf_assist.interfaces import node_topic
from zcbf_assist.nodes.common import spin_node
from zcbf_assist.params import load_node_params
from zcbf_assist.sim.closed_loop import camera_for, capture_frame
from zcbf_assist.sim.scenario import load_scenario

JOYSTICK_RATE_HZ = 50.0


#: this node's topic names (zcbf_assist.interfaces.NODE_TOPICS), relative
topic = partial(node_topic, 'sim_driver_node')


class SimDriverNode(Node):
    """Play one scenario into the graph."""

    NAME = 'sim_driver_node'
    #: its parameters, for --help (name, default, meaning)
    HELP_PARAMETERS = (
        ('scenario', 'paper-4.3', 'shipped scenario name (config/scenarios) or YAML file'),
        ('truth_subscribers', 1, 'subscribers of the ground truth (sim/obstacle: a monitor, '
         'a recorder) and of the joystick to wait for before the scenario starts'),
    )
    #: waiting this long for them [s], it says what it waits for (a WARN, once)
    START_WAIT_WARN_S = 5.0

    def __init__(self) -> None:
        """Load the scenario and create the camera, publishers and timers."""
        super().__init__(self.NAME)
        defaults = {name: default for name, default, _ in self.HELP_PARAMETERS}
        name = self.declare_parameter('scenario', defaults['scenario']).value
        # the monitor (and a recorder, when recording) must see the ground truth from t = 0
        self.truth_subscribers = int(self.declare_parameter(
            'truth_subscribers', defaults['truth_subscribers']).value)
        self.scenario = load_scenario(str(name))
        spec = self.scenario.camera
        self.camera = camera_for(self.scenario)
        self.half_width = load_node_params('depth_node').corridor_half_width
        self.rng = np.random.default_rng(spec.seed + 1)
        self.image_pub = self.create_publisher(Image, topic('depth'), qos_profile_sensor_data)
        self.info_pub = self.create_publisher(CameraInfo, topic('depth_camera_info'),
                                              qos_profile_sensor_data)
        self.joy_pub = self.create_publisher(Joy, topic('joy'), 10)
        self.truth_pub = self.create_publisher(PointStamped, topic('sim/obstacle'), 10)
        self.create_subscription(Odometry, topic('whill/odom'), self._on_odom, 10)
        self.chair_x: float | None = None
        self.t0: float | None = None
        self.create_timer(1.0 / spec.rate_hz, self._camera)
        self.create_timer(1.0 / JOYSTICK_RATE_HZ, self._joy)
        self.create_timer(0.1, self._check_start)
        self._created = self._now()
        self._start_warned = False
        self.info = self._camera_info()
        self.finished = False

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _camera_info(self) -> CameraInfo:
        info = CameraInfo()
        fx, fy, cx, cy = self.camera.params.intrinsics
        info.header.frame_id = 'camera_depth_optical_frame'
        info.width, info.height = self.camera.params.width, self.camera.params.height
        info.distortion_model = 'plumb_bob'
        info.d = [0.0] * 5
        info.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
        info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
        return info

    def _on_odom(self, msg: Odometry) -> None:
        self.chair_x = float(msg.pose.pose.position.x)

    def _check_start(self) -> None:
        if self.t0 is not None or self.chair_x is None:
            return
        # the depth node, the assist node and the monitor; with a recorder (truth_subscribers
        # 2) it must have matched the joystick too, or it loses the joystick's start (the
        # depth stream is best effort: a recorder that loses frames must not hold the start)
        wanted = self.truth_subscribers
        connected = (self.image_pub.get_subscription_count() >= 1 and
                     self.joy_pub.get_subscription_count() >= wanted and
                     self.truth_pub.get_subscription_count() >= wanted)
        if connected:
            self.t0 = self._now()
            self.get_logger().info(f'scenario {self.scenario.name} started')
        elif not self._start_warned and self._now() - self._created > self.START_WAIT_WARN_S:
            self._start_warned = True
            self.get_logger().warning(
                f'waiting to start {self.scenario.name}: subscribers on '
                f'{self.image_pub.topic_name} {self.image_pub.get_subscription_count()} of 1, '
                f'{self.joy_pub.topic_name} {self.joy_pub.get_subscription_count()} of {wanted}, '
                f'{self.truth_pub.topic_name} {self.truth_pub.get_subscription_count()} of '
                f'{wanted} (the ground truth: a monitor such as `zcbf-assist sim --mode ros`; '
                'truth_subscribers:=0 starts without one)')

    def _scenario_time(self) -> float | None:
        if self.t0 is None:
            return None
        t = self._now() - self.t0
        if t > self.scenario.duration:
            if not self.finished:
                self.finished = True
                self.get_logger().info('scenario finished')
                raise SystemExit(0)
            return None
        return t

    def _camera(self) -> None:
        t = self._scenario_time()
        if t is None or self.chair_x is None:
            return
        x_o = float(self.scenario.nearest_hazard(t, self.half_width))
        stamp = self.get_clock().now().to_msg()
        truth = PointStamped()
        truth.header.stamp = stamp
        truth.header.frame_id = 'odom'
        truth.point.x = x_o if math.isfinite(x_o) else float('inf')
        truth.point.z = t
        self.truth_pub.publish(truth)
        frame = capture_frame(self.camera, self.scenario, t, self.chair_x, self.rng)
        if frame is None:
            return
        image = Image()
        image.header.stamp = stamp
        image.header.frame_id = 'camera_depth_optical_frame'
        image.height, image.width = frame.shape
        image.encoding = '16UC1'
        image.is_bigendian = 0
        image.step = 2 * frame.shape[1]
        image.data = frame.tobytes()
        self.image_pub.publish(image)
        self.info.header.stamp = stamp
        self.info_pub.publish(self.info)

    def _joy(self) -> None:
        t = self._scenario_time()
        if t is None:
            return
        joy = Joy()
        joy.header.stamp = self.get_clock().now().to_msg()
        joy.axes = [0.0, float(self.scenario.joystick(t)) / 100.0]
        joy.buttons = []
        self.joy_pub.publish(joy)


def main(args: list[str] | None = None) -> int:
    """Run sim_driver_node until its scenario ends."""
    try:
        return spin_node(SimDriverNode, args)
    except SystemExit as done:
        if rclpy.ok():
            rclpy.try_shutdown()
        return int(done.code or 0)


if __name__ == '__main__':
    raise SystemExit(main())
