# Copyright 2026 The zcbf_assist Authors
# SPDX-License-Identifier: Apache-2.0
"""An in-process rclpy node that records what a ros-mode run does, in scenario time."""

from __future__ import annotations

import math
from typing import Any

from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Range
from std_msgs.msg import Float64MultiArray

from zcbf_assist.interfaces import STATE_INDEX, STATE_LABELS, TOPICS
from zcbf_assist.sim.closed_loop import Record
from zcbf_assist.sim.scenario import Scenario

#: states kept (by reception time) while the first truth message is on its way: 2 s at 100 Hz
EARLY_STATES_KEPT = 200


class Monitor:
    """Subscribe to odometry, truth, range, estimate and assist state; record them."""

    def __init__(self, scenario: Scenario) -> None:
        """Create the node in its own context."""
        self.scenario = scenario
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=rclpy.SignalHandlerOptions.NO)
        self.node = rclpy.create_node('zcbf_monitor', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.t0: float | None = None
        self.truth, self.sensing, self.commands = Record(), Record(), Record()
        self._estimate = (math.nan, 0.0)
        n = self.node
        # The driver starts the scenario once the ground truth has a subscriber; subscribing to
        # it only after odometry and assist state arrive makes the record start at t = 0.
        self._seen: set[str] = set()
        self._truth_subscription: Any = None
        self._early_states: list[tuple[float, Float64MultiArray]] = []
        n.create_subscription(Odometry, TOPICS['odom'].name, self._on_odom, 50)
        n.create_subscription(Range, TOPICS['range'].name, self._on_range, 50)
        n.create_subscription(Odometry, TOPICS['estimate'].name, self._on_estimate, 50)
        n.create_subscription(Float64MultiArray, TOPICS['state'].name, self._on_state, 50)

    def _now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _t(self) -> float | None:
        if self.t0 is None:
            return None
        return self._now() - self.t0

    def _on_truth(self, msg: PointStamped) -> None:
        if self.t0 is None:
            stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            self.t0 = stamp - msg.point.z
            # the states received before the first truth arrived (its delivery can lag the
            # scenario's start on a loaded machine) are the run's first commands
            early, self._early_states = self._early_states, []
            for received, msg_state in early:
                self._record_state(received - self.t0, msg_state)

    def _saw(self, what: str) -> None:
        if self._truth_subscription is None:
            self._seen.add(what)
            if {'odom', 'state'} <= self._seen:
                self._truth_subscription = self.node.create_subscription(
                    PointStamped, TOPICS['truth'].name, self._on_truth, 10)

    def _on_odom(self, msg: Odometry) -> None:
        self._saw('odom')
        t = self._t()
        if t is None or t < 0 or t > self.scenario.duration:
            return
        self.truth.add(t=t, x=msg.pose.pose.position.x, x_o=float(self.scenario.nearest_hazard(t)),
                       v=msg.twist.twist.linear.x)

    def _on_estimate(self, msg: Odometry) -> None:
        self._estimate = (msg.twist.twist.linear.x, float(msg.twist.covariance[0] >= 0))

    def _on_range(self, msg: Range) -> None:
        t = self._t()
        if t is None or t < 0:
            return
        self.sensing.add(t=t, range=msg.range, z1=math.nan, z2=self._estimate[0],
                         converged=self._estimate[1])

    def _on_state(self, msg: Float64MultiArray) -> None:
        self._saw('state')
        t = self._t()
        if t is None:
            if self._truth_subscription is not None:
                self._early_states.append((self._now(), msg))
                del self._early_states[:-EARLY_STATES_KEPT]
            return
        self._record_state(t, msg)

    def _record_state(self, t: float, msg: Float64MultiArray) -> None:
        if t < 0 or t > self.scenario.duration or len(msg.data) < len(STATE_LABELS):
            return
        value = {label: msg.data[index] for label, index in STATE_INDEX.items()}
        self.commands.add(t=t, total=value['total_pct'], u_h=value['u_h_pct'], u=value['u_pct'],
                          h=value['h'], intervening=value['intervening'],
                          failsafe=value['failsafe'])

    def spin_once(self, timeout: float) -> None:
        """Process callbacks for up to timeout seconds."""
        self.executor.spin_once(timeout_sec=timeout)

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for the given wall time."""
        end = self._now() + seconds
        while self._now() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def record(self) -> dict[str, np.ndarray]:
        """Return the recorded signals, named as closed_loop.run_offline names them."""
        out = {f'truth_{k}': v for k, v in self.truth.arrays().items()}
        out.update({f'sensing_{k}': v for k, v in self.sensing.arrays().items()})
        out.update({f'cmd_{k}': v for k, v in self.commands.arrays().items()})
        for prefix, keys in (('truth', ('t', 'x', 'x_o', 'v')),
                             ('sensing', ('t', 'range', 'z1', 'z2', 'converged')),
                             ('cmd', ('t', 'total', 'u_h', 'u', 'h', 'intervening',
                                      'failsafe'))):
            for key in keys:
                out.setdefault(f'{prefix}_{key}', np.zeros(0))
        return out

    def close(self) -> None:
        """Destroy the node and its context."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
