# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""whill_sim_node: a simulated WHILL Model CR (eq. 4.76) publishing /whill/odom."""

from __future__ import annotations

from functools import partial
import math

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Joy

from zcbf_assist.core.whill_sim import WhillSimLogic, WhillSimParams
from zcbf_assist.interfaces import node_topic
from zcbf_assist.nodes.common import Diagnostics, ValidatedParameters, spin_node

#: this node's topic names (zcbf_assist.interfaces.NODE_TOPICS), relative
topic = partial(node_topic, 'whill_sim_node')
#: no command for longer than this [s]: the diagnostics WARN
COMMAND_QUIET_WARN_S = 1.0


class WhillSimNode(Node):
    """Subscribe to the WHILL driver's command topics; integrate; publish odometry."""

    NAME = 'whill_sim_node'
    PARAMS = WhillSimParams
    KEY_PARAMS = ('rate', 'acceleration_limit', 'command_timeout')

    def __init__(self) -> None:
        """Declare parameters, topics and the integration timer."""
        super().__init__(self.NAME)
        self.params = ValidatedParameters(self, WhillSimParams)
        self.logic = WhillSimLogic(self.params.value)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(Joy, topic('whill/controller/joy'), self._on_joy, qos)
        self.create_subscription(Twist, topic('whill/controller/cmd_vel'), self._on_twist,
                                 qos)
        self.publisher = self.create_publisher(Odometry, topic('whill/odom'), 10)
        self._last = self._now()
        self.create_timer(1.0 / self.params.value.rate, self._step)
        self.diagnostics = Diagnostics(self, self.NAME)
        self.create_timer(1.0, self._diagnose)

    def _diagnose(self) -> None:
        """Publish the simulated chair's state on /diagnostics once a second."""
        age = self.logic.command_age(self._now())
        values = {'velocity_m_s': f'{self.logic.velocity:.3f}',
                  'command_pct': f'{self.logic.command_pct:.1f}',
                  'command_age_s': f'{age:.2f}' if math.isfinite(age) else 'none yet'}
        if not math.isfinite(age):
            self.diagnostics.publish(1, 'no command received yet on '
                                     f'{self.resolve_topic_name(topic("whill/controller/joy"))}',
                                     values)
        elif age > COMMAND_QUIET_WARN_S:
            held = self.params.value.command_timeout == 0.0
            what = 'holding the last one' if held else 'stopped'
            self.diagnostics.publish(1, f'no command for {age:.1f} s ({what})', values)
        else:
            self.diagnostics.publish(0, 'simulating the WHILL', values)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_joy(self, msg: Joy) -> None:
        self.logic.on_joy(self._now(), list(msg.axes))

    def _on_twist(self, msg: Twist) -> None:
        self.logic.on_cmd_vel(self._now(), float(msg.linear.x), float(msg.angular.z))

    def _step(self) -> None:
        now = self._now()
        self.logic.step(now, max(now - self._last, 0.0))
        self._last = now
        odom = Odometry()
        odom.header.stamp = self.get_clock().now().to_msg()
        odom.header.frame_id = 'odom'
        odom.child_frame_id = 'base_link'
        odom.pose.pose.position.x = float(self.logic.position)
        odom.pose.pose.orientation.w = 1.0
        odom.twist.twist.linear.x = float(self.logic.velocity)
        self.publisher.publish(odom)


def main(args: list[str] | None = None) -> int:
    """Run whill_sim_node."""
    return spin_node(WhillSimNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
