# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""observer_node: high-gain observer (4.69) of the obstacle position and velocity.

In: obstacle_range, odom (the chair's travel along its heading), obstacle_range/own_closing
(depth_node's still-world coordinate, optional: a turn's effect on the range) and the chair
command (cmd_vel Twist and command_joy, the WHILL Joy output, whichever the assist publishes)
for dead reckoning while odometry is silent.

Out: obstacle_estimate (nav_msgs/Odometry, frame odom, child obstacle): pose.position.x = z1
[m], twist.linear.x = z2 [m/s]; twist.covariance[0] = -1 while not converged (REP 145's
'no estimate' convention), 0 when converged.
"""

from __future__ import annotations

from functools import partial

from geometry_msgs.msg import PointStamped, Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Joy, Range

from zcbf_assist.core.observer_logic import ObserverLogic, ObserverParams
from zcbf_assist.core.unicycle import heading_of
from zcbf_assist.core.wheelchair import percent_to_velocity
from zcbf_assist.interfaces import node_topic
from zcbf_assist.nodes.common import (
    Diagnostics,
    NodeClock,
    ValidatedParameters,
    spin_node,
    stamp_to_seconds,
)
from zcbf_assist.nodes.lifecycle import ManagedNode

#: this node's topic names (zcbf_assist.interfaces.NODE_TOPICS), relative
topic = partial(node_topic, 'observer_node')


class ObserverNode(ManagedNode):
    """Subscribe to obstacle_range, odom and the command; publish obstacle_estimate."""

    NAME = 'observer_node'
    PARAMS = ObserverParams
    KEY_PARAMS = ('alpha1', 'alpha2', 'epsilon', 'settle_time')

    def __init__(self) -> None:
        """Declare the parameters; with autostart (default) configure and activate."""
        super().__init__(self.NAME)
        self.params = ValidatedParameters(self, ObserverParams, self._apply, load=False)
        self.start()

    def configure(self) -> None:
        """Validate the parameters; create the observer and the topics (on_configure)."""
        self.logic = ObserverLogic(self.params.load())
        self.diagnostics = Diagnostics(self, 'zcbf_assist: observer_node')
        self.publisher = self.create_publisher(Odometry, topic('obstacle_estimate'), 10)
        self.create_subscription(Range, topic('obstacle_range'), self._on_range, 10)
        self.create_subscription(PointStamped, topic('obstacle_range/own_closing'),
                                 self._on_own, 10)
        self.create_subscription(Odometry, topic('odom'), self._on_odom, 10)
        self.create_subscription(Twist, topic('cmd_vel'), self._on_cmd, 10)
        self.create_subscription(Joy, topic('command_joy'), self._on_command_joy, 10)
        self.clock = NodeClock(self, self._on_clock_jump)
        self._last_reason = ''

    def _apply(self, params: ObserverParams) -> None:
        self.logic.set_params(params)

    def _ros_now(self) -> float:
        self.clock.now()      # reports a wall-clock step first
        return self.clock.ros_now()

    def _on_clock_jump(self, step: float) -> None:
        self.logic.on_clock_jump()
        self.diagnostics.publish(2, f'clock jumped {step:+.3f} s: time re-based on the next '
                                 'range')

    def _on_odom(self, msg: Odometry) -> None:
        note = self.logic.on_odom(stamp_to_seconds(msg.header.stamp),
                                  float(msg.pose.pose.position.x),
                                  float(msg.twist.twist.linear.x),
                                  float(msg.pose.pose.position.y),
                                  heading_of(msg.pose.pose.orientation),
                                  float(msg.twist.twist.angular.z))
        if note:
            self.diagnostics.publish(1, note, {'odom_jumps': self.logic.odom_jumps,
                                               'odom_rejected': self.logic.odom_rejected})

    def _on_own(self, msg: PointStamped) -> None:
        self.logic.on_own(stamp_to_seconds(msg.header.stamp), float(msg.point.x))

    def _on_cmd(self, msg: Twist) -> None:
        self.logic.on_command(self._ros_now(), float(msg.linear.x))

    def _on_command_joy(self, msg: Joy) -> None:
        if len(msg.axes) >= 2:
            self.logic.on_command(self._ros_now(), float(percent_to_velocity(100.0 * msg.axes[1])))

    def _on_range(self, msg: Range) -> None:
        estimate = self.logic.on_range(stamp_to_seconds(msg.header.stamp), float(msg.range),
                                       self._ros_now())
        if estimate is None:
            self.diagnostics.publish(1, f'{self.logic.rejection}: ignored',
                                     {'rejected_stamps': self.logic.rejected_stamps,
                                      'future_stamps': self.logic.future_stamps})
            return
        out = Odometry()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = self.logic.params.odom_frame
        out.child_frame_id = self.logic.params.obstacle_frame
        out.pose.pose.position.x = float(estimate.position)
        out.pose.pose.orientation.w = 1.0
        out.twist.twist.linear.x = float(estimate.velocity)
        covariance = [0.0] * 36
        covariance[0] = 0.0 if estimate.converged else -1.0
        out.twist.covariance = covariance
        self.publisher.publish(out)
        if estimate.reason != self._last_reason:
            level = 0 if estimate.reason in ('ok', 'initialised from initial_state') else 1
            if 'clock' in estimate.reason:
                level = 2
            self.diagnostics.publish(level, estimate.reason,
                                     {'reinitialisations': self.logic.reinitialisations})
            self._last_reason = estimate.reason


def main(args: list[str] | None = None) -> int:
    """Run observer_node."""
    return spin_node(ObserverNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
