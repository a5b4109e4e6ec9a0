# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""observer_node: high-gain observer (4.69) of the obstacle position and velocity.

Out: obstacle_estimate (nav_msgs/Odometry, frame odom, child obstacle): pose.position.x = z1
[m], twist.linear.x = z2 [m/s]; twist.covariance[0] = -1 while not converged (REP 145's
'no estimate' convention), 0 when converged.
"""

from __future__ import annotations

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import Range

from zcbf_assist.core.logic import ObserverLogic, ObserverParams
from zcbf_assist.nodes.common import Diagnostics, ValidatedParameters, spin_node, stamp_to_seconds


class ObserverNode(Node):
    """Subscribe to obstacle_range, odom and the command; publish obstacle_estimate."""

    def __init__(self) -> None:
        """Declare parameters and topics."""
        super().__init__('observer_node')
        self.params = ValidatedParameters(self, ObserverParams, self._apply)
        self.logic = ObserverLogic(self.params.value)
        self.diagnostics = Diagnostics(self, 'zcbf_assist: observer_node')
        self.publisher = self.create_publisher(Odometry, 'obstacle_estimate', 10)
        self.create_subscription(Range, 'obstacle_range', self._on_range, 10)
        self.create_subscription(Odometry, 'odom', self._on_odom, 10)
        self.create_subscription(Twist, 'cmd_vel', self._on_cmd, 10)
        self._last_reason = ''

    def _apply(self, params: ObserverParams) -> None:
        self.logic = ObserverLogic(params)

    def _on_odom(self, msg: Odometry) -> None:
        self.logic.on_odom(stamp_to_seconds(msg.header.stamp), float(msg.pose.pose.position.x),
                           float(msg.twist.twist.linear.x))

    def _on_cmd(self, msg: Twist) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        self.logic.on_command(now, float(msg.linear.x))

    def _on_range(self, msg: Range) -> None:
        estimate = self.logic.on_range(stamp_to_seconds(msg.header.stamp), float(msg.range))
        if estimate is None:
            self.diagnostics.publish(1, 'range stamp not newer than the last: ignored',
                                     {'rejected_stamps': self.logic.rejected_stamps})
            return
        out = Odometry()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = 'odom'
        out.child_frame_id = 'obstacle'
        out.pose.pose.position.x = float(estimate.position)
        out.pose.pose.orientation.w = 1.0
        out.twist.twist.linear.x = float(estimate.velocity)
        covariance = [0.0] * 36
        covariance[0] = 0.0 if estimate.converged else -1.0
        out.twist.covariance = covariance
        self.publisher.publish(out)
        if estimate.reason != self._last_reason:
            level = 0 if estimate.reason in ('ok', 'initialised from initial_state') else 1
            self.diagnostics.publish(level, estimate.reason,
                                     {'reinitialisations': self.logic.reinitialisations})
            self._last_reason = estimate.reason


def main(args: list[str] | None = None) -> int:
    """Run observer_node."""
    return spin_node(ObserverNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
